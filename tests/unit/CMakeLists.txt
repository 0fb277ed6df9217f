# Catch2 v2 unit tests of the core math. One executable; each TEST_CASE is registered in ctest.
set(CHORUS_UNIT_TEST_SOURCES
  main.cpp
  test_random.cpp
  test_policy.cpp
  test_learner.cpp
  test_tabular.cpp
  test_maze.cpp
  test_schedule.cpp
  test_actor.cpp
  test_experiment.cpp
  test_optimal.cpp
  test_checkpoint.cpp
  test_learner_paths.cpp
)
if(CHORUS_WITH_BULLET)
  list(APPEND CHORUS_UNIT_TEST_SOURCES
    test_crawler.cpp
    test_gaussian_policy.cpp
  )
endif()

add_executable(chorus_unit_tests ${CHORUS_UNIT_TEST_SOURCES})
target_link_libraries(chorus_unit_tests PRIVATE chorus_core chorus_warnings Catch2::Catch2)
target_compile_definitions(chorus_unit_tests PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(Catch)
catch_discover_tests(chorus_unit_tests PROPERTIES LABELS unit)
