cmake_minimum_required(VERSION 3.20)
project(chorus VERSION 0.1.0 LANGUAGES CXX)

option(CHORUS_BUILD_TESTS "Build the Catch2 unit tests and the ctest integration tests" ON)
option(CHORUS_WITH_DDS "Build the DDS layer, the services and the DDS tools (Fast DDS)" ON)
option(CHORUS_WITH_BULLET "Build the Bullet crawler environment" ON)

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

# Warnings for our own targets only (generated DDS code is compiled with its own flags).
add_library(chorus_warnings INTERFACE)
target_compile_options(chorus_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_subdirectory(common)
add_subdirectory(tools)
if(CHORUS_WITH_DDS)
  add_subdirectory(services)
endif()

if(CHORUS_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
