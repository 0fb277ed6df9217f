cmake_minimum_required(VERSION 3.20)
project(chorus VERSION 0.1.0 LANGUAGES CXX)

option(CHORUS_BUILD_TESTS "Build the Catch2 unit tests and the ctest integration tests" ON)
option(CHORUS_WITH_DDS "Build the DDS layer, the services and the DDS tools (Fast DDS)" ON)
option(CHORUS_WITH_BULLET "Build the Bullet crawler environment" ON)
set(CHORUS_GIT_REVISION "" CACHE STRING "git revision to record when building outside a git checkout (default: git describe)")
option(CHORUS_WITH_PYTHON "Build the Python module chorus (pybind11) into build/python" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# __FILE__ (CHORUS_DEMAND's messages) relative to the checkout: no absolute source path in a binary.
add_compile_options(-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=)

# Warnings for our own targets only (generated DDS code is compiled with its own flags).
add_library(chorus_warnings INTERFACE)
target_compile_options(chorus_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(muparser REQUIRED)  # reward expressions (libmuparser-dev)
find_package(Threads REQUIRED)

# The build tree's data directory: build/share/chorus/{envs,qos,launch} link into the checkout's
# deploy/, so build/bin/* find their data by the same rule as installed binaries
# (exe dir/../share/chorus, chorus/data_dir.hpp) and edits in the checkout take effect at once.
set(CHORUS_DATA_SUBDIRS envs qos launch)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/chorus)
foreach(subdir IN LISTS CHORUS_DATA_SUBDIRS)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy/${subdir} ${CMAKE_BINARY_DIR}/share/chorus/${subdir} SYMBOLIC)
endforeach()

add_subdirectory(common)
add_subdirectory(tools)
if(CHORUS_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(CHORUS_WITH_DDS)
  add_subdirectory(services)
endif()
if(CHORUS_WITH_PYTHON AND CHORUS_WITH_DDS)
  add_subdirectory(python/actor)  # needs the actor service
endif()

include(cmake/ChorusInstall.cmake)
include(cmake/ChorusPackage.cmake)

if(CHORUS_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
