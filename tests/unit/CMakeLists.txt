# Catch2 v2 unit tests of the core math. One executable; each TEST_CASE is registered in ctest.
set(CHORUS_UNIT_TEST_SOURCES
  main.cpp
  test_random.cpp
  test_policy.cpp
  test_learner.cpp
  test_tabular.cpp
  test_maze.cpp
  test_schedule.cpp
  test_schedule_lag.cpp
  test_actor.cpp
  test_experiment.cpp
  test_cadence.cpp
  test_optimal.cpp
  test_checkpoint.cpp
  test_learner_paths.cpp
  test_fleet.cpp
  test_critic.cpp
  test_mcap.cpp
  test_data_dir.cpp
  test_reward_expression.cpp
  test_python_env.cpp
  test_linear_policy.cpp
  test_linear_gaussian_policy.cpp
  test_behavior_widen.cpp
  test_expected.cpp
)
if(CHORUS_WITH_BULLET)
  list(APPEND CHORUS_UNIT_TEST_SOURCES
    test_crawler.cpp
    test_gaussian_policy.cpp
  )
endif()

add_executable(chorus_unit_tests ${CHORUS_UNIT_TEST_SOURCES})
if(CHORUS_WITH_BULLET)
  target_compile_definitions(chorus_unit_tests PRIVATE CHORUS_TEST_GAUSSIAN)
endif()
target_link_libraries(chorus_unit_tests PRIVATE chorus_core chorus_mcap chorus_warnings Catch2::Catch2)
target_compile_definitions(chorus_unit_tests PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(Catch)
# -w NoTests: a discovered name that no longer selects its case fails instead of running nothing.
catch_discover_tests(chorus_unit_tests EXTRA_ARGS -w NoTests PROPERTIES LABELS unit)

# catch_discover_tests mangles names containing '[' or ';' (it once merged ~60 cases into one
# entry that ran nothing): refuse such names.
add_test(NAME unit.test_names_are_ctest_safe
         COMMAND sh -c "names=$(\"$0\" --list-test-names-only; true) && [ -n \"$names\" ] && ! printf '%s\\n' \"$names\" | grep -n '[[;]'"
                 $<TARGET_FILE:chorus_unit_tests>)
set_tests_properties(unit.test_names_are_ctest_safe PROPERTIES LABELS unit)

# Unit tests of the services' parts (fed plain structs; no DDS traffic, no processes).
if(CHORUS_WITH_DDS)
  add_executable(chorus_service_unit_tests main.cpp test_actor_follower.cpp test_fleet_members.cpp test_behavior_params.cpp test_task_feed.cpp
                                           test_check_range.cpp test_recording.cpp
                                           test_fastdds_version.cpp)
  target_compile_definitions(chorus_service_unit_tests PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(chorus_service_unit_tests PRIVATE chorus_learner_service chorus_actor_service chorus_recording chorus_warnings
                                                  Catch2::Catch2)
  catch_discover_tests(chorus_service_unit_tests EXTRA_ARGS -w NoTests PROPERTIES LABELS unit)
  add_test(NAME unit.service_test_names_are_ctest_safe
           COMMAND sh -c "names=$(\"$0\" --list-test-names-only; true) && [ -n \"$names\" ] && ! printf '%s\\n' \"$names\" | grep -n '[[;]'"
                   $<TARGET_FILE:chorus_service_unit_tests>)
  set_tests_properties(unit.service_test_names_are_ctest_safe PROPERTIES LABELS unit)
endif()
