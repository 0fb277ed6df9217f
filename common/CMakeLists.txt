# libchorus: the core. No DDS here (docs/design.md §3); the DDS layer is common/dds.
set(CHORUS_CORE_SOURCES
  src/actor.cpp
  src/cadence.cpp
  src/checkpoint.cpp
  src/config_fields.cpp
  src/experiment.cpp
  src/fleet.cpp
  src/critic.cpp
  src/data_dir.cpp
  src/learner.cpp
  src/learner_settings.cpp
  src/maze.cpp
  src/policy.cpp
  src/linear_policy.cpp
  src/linear_gaussian_policy.cpp
  src/registry.cpp
  src/reward_expression.cpp
  src/schedule.cpp
  src/tabular.cpp
  src/transition.cpp
  src/version.cpp
)
set(CHORUS_CRAWLER_SOURCES
  src/crawler.cpp
  src/env_crawler.cpp
  src/gaussian_policy.cpp
)

# The environment families (one file each, common/src/env_NAME.cpp; a Bullet one is listed
# with the crawler sources instead).
file(GLOB CHORUS_ENV_FAMILIES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/env_*.cpp)
list(REMOVE_ITEM CHORUS_ENV_FAMILIES ${CMAKE_CURRENT_SOURCE_DIR}/src/env_crawler.cpp)
add_library(chorus_core STATIC ${CHORUS_CORE_SOURCES} ${CHORUS_ENV_FAMILIES})
target_include_directories(chorus_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE chorus_warnings yaml-cpp muparser::muparser ${CMAKE_DL_LIBS})
set_target_properties(chorus_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# `#pragma omp simd` in the learner's hot loop (vector reductions; no OpenMP runtime).
target_compile_options(chorus_core PRIVATE -fopenmp-simd)

if(CHORUS_WITH_BULLET)
  # Debian's libbullet-dev ships a single- (BulletConfig.cmake) and a double-precision build
  # (BulletConfig-float64.cmake, libraries *-float64). We use the double one: its
  # BULLET_DEFINITIONS carry BT_USE_DOUBLE_PRECISION, so headers and libraries agree. Its
  # include and library paths are relative to BULLET_ROOT_DIR.
  find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
  set(CHORUS_BULLET_LIBRARIES)
  foreach(bullet_lib IN LISTS BULLET_LIBRARIES)
    if(bullet_lib MATCHES "^(BulletDynamics|BulletCollision|LinearMath)")
      find_library(CHORUS_BULLET_${bullet_lib} NAMES ${bullet_lib}
                   HINTS ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} REQUIRED)
      list(APPEND CHORUS_BULLET_LIBRARIES ${CHORUS_BULLET_${bullet_lib}})
    endif()
  endforeach()
  target_sources(chorus_core PRIVATE ${CHORUS_CRAWLER_SOURCES})
  target_compile_definitions(chorus_core PUBLIC CHORUS_HAVE_BULLET=1)
  target_include_directories(chorus_core SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_compile_definitions(chorus_core PRIVATE ${BULLET_DEFINITIONS})
  target_link_libraries(chorus_core PRIVATE ${CHORUS_BULLET_LIBRARIES})
endif()

# chorus_mcap: MCAP files (writer, reader; libzstd, liblz4; libdeflate for the CRC-32). DDS-free, beside the core.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CHORUS_ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(CHORUS_LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(CHORUS_DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
add_library(chorus_mcap STATIC src/mcap_records.cpp src/mcap_writer.cpp src/mcap_reader.cpp)
target_include_directories(chorus_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_mcap PRIVATE chorus_warnings PkgConfig::CHORUS_ZSTD PkgConfig::CHORUS_LZ4
                                          PkgConfig::CHORUS_DEFLATE)

set(CHORUS_FASTDDS_VERSION none)  # common/dds sets the version it is built against
if(CHORUS_WITH_DDS)
  add_subdirectory(dds)
endif()
set(CHORUS_FASTDDS_VERSION ${CHORUS_FASTDDS_VERSION} PARENT_SCOPE)  # for the packaging tests

# build_version() (chorus/version.hpp): generated at every build from the git revision of the
# checkout, rewritten only when it changes (cmake/ChorusVersion.cmake).
set(CHORUS_VERSION_SOURCE ${CMAKE_BINARY_DIR}/generated/build_version.cpp)
set(CHORUS_VERSION_COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -DOUT=${CHORUS_VERSION_SOURCE}
    -DCHORUS_VERSION=${PROJECT_VERSION} -DFASTDDS_VERSION=${CHORUS_FASTDDS_VERSION}
    -DCHORUS_GIT_REVISION=${CHORUS_GIT_REVISION} -P ${PROJECT_SOURCE_DIR}/cmake/ChorusVersion.cmake)
execute_process(COMMAND ${CHORUS_VERSION_COMMAND})
add_custom_target(chorus_build_version COMMAND ${CHORUS_VERSION_COMMAND} BYPRODUCTS ${CHORUS_VERSION_SOURCE}
                  COMMENT "chorus version and git revision")
target_sources(chorus_core PRIVATE ${CHORUS_VERSION_SOURCE})
add_dependencies(chorus_core chorus_build_version)

add_subdirectory(app)

# Shared command-line flags of the executables (CLI11), kept out of the core.
add_library(chorus_cli STATIC cli/cli_options.cpp)
target_include_directories(chorus_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli/include)
target_link_libraries(chorus_cli PUBLIC chorus_core chorus_app CLI11::CLI11 PRIVATE chorus_warnings)
