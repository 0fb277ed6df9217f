# libchorus: the core. No DDS here (DESIGN.md §3); the DDS layer is common/dds.
set(CHORUS_CORE_SOURCES
  src/actor.cpp
  src/experiment.cpp
  src/learner.cpp
  src/maze.cpp
  src/policy.cpp
  src/registry.cpp
  src/schedule.cpp
  src/tabular.cpp
  src/transition.cpp
)
set(CHORUS_CRAWLER_SOURCES
  src/crawler.cpp
)

add_library(chorus_core STATIC ${CHORUS_CORE_SOURCES})
target_include_directories(chorus_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_core PUBLIC Eigen3::Eigen PRIVATE chorus_warnings nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(chorus_core PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(chorus_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(CHORUS_WITH_BULLET)
  find_package(Bullet REQUIRED)
  target_sources(chorus_core PRIVATE ${CHORUS_CRAWLER_SOURCES})
  target_compile_definitions(chorus_core PUBLIC CHORUS_HAVE_BULLET=1)
  target_include_directories(chorus_core SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
  target_compile_definitions(chorus_core PRIVATE ${BULLET_DEFINITIONS})
  target_link_libraries(chorus_core PRIVATE ${BULLET_LIBRARIES})
endif()

if(CHORUS_WITH_DDS)
  add_subdirectory(dds)
endif()

# Shared command-line flags of the executables (CLI11), kept out of the core.
add_library(chorus_cli STATIC cli/cli_options.cpp)
target_link_libraries(chorus_cli PUBLIC chorus_core CLI11::CLI11 PRIVATE chorus_warnings)
