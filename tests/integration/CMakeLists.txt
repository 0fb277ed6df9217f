# Process-level tests: real chorus-actor / chorus-learner / chorus-launch processes over real
# DDS, one domain id per test, driven by Python (stdlib only). Serialized with a resource lock:
# their timing checks assume the processes are not competing with another DDS test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# A faulty peer: publishes malformed parameters and batches (test helper, not installed).
add_executable(chorus_wire_injector wire_injector.cpp)
target_link_libraries(chorus_wire_injector PRIVATE chorus_dds chorus_core chorus_warnings)
set_target_properties(chorus_wire_injector PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The in-process reference of a fleet's learners (integration.fleet_equivalence; not installed).
add_executable(chorus_fleet_reference fleet_reference.cpp)
target_link_libraries(chorus_fleet_reference PRIVATE chorus_cli chorus_core nlohmann_json::nlohmann_json chorus_warnings)
set_target_properties(chorus_fleet_reference PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Core <-> wire conversion through the generated CDR serialization (no DDS traffic).
add_executable(chorus_wire_roundtrip wire_roundtrip.cpp)
target_link_libraries(chorus_wire_roundtrip PRIVATE chorus_dds chorus_core chorus_warnings)
add_test(NAME integration.wire_roundtrip COMMAND chorus_wire_roundtrip)
set_tests_properties(integration.wire_roundtrip PROPERTIES LABELS integration TIMEOUT 30)

set(CHORUS_INTEGRATION_TESTS
  learn
  equivalence
  equivalence_recommended
  switching_statistics
  join_at_runtime
  learner_killed
  realtime_pause
  actor_replaced
  bad_arguments
  malformed_samples
  launch
  launch_interrupt
  launch_respawn
  checkpoint_restart
  launch_discovery_server
)
set(CHORUS_INTEGRATION_DOMAIN_BASE 150 CACHE STRING
    "First DDS domain id of the integration tests (each test uses base + 2k and base + 2k + 1)")

# integration.TEST for each TEST of SCRIPT, on domains FIRST_DOMAIN + 2k (and + 2k + 1).
function(chorus_process_tests script first_domain)
  set(domain ${first_domain})
  foreach(test IN LISTS ARGN)
    add_test(NAME integration.${test}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${test}
              --bin $<TARGET_FILE_DIR:chorus-actor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test}
              --domain ${domain} --source ${PROJECT_SOURCE_DIR})
    set_tests_properties(integration.${test} PROPERTIES LABELS integration TIMEOUT 180
                         RESOURCE_LOCK chorus_dds_processes)
    math(EXPR domain "${domain} + 2")
  endforeach()
endfunction()
chorus_process_tests(test_distributed.py ${CHORUS_INTEGRATION_DOMAIN_BASE} ${CHORUS_INTEGRATION_TESTS})
# Systems on one domain and hot-standby learners (issue 15): fixed domains 224..229.
chorus_process_tests(test_distributed.py 224 two_systems_unnamed two_systems_named hot_standby)

# The actor taking parameters inside a batch (--params-every, issue 17): fixed domains 86..87.
chorus_process_tests(test_distributed.py 86 params_every)

# Many tasks in one learner process (issue 17): fixed domains 80..81.
chorus_process_tests(test_distributed.py 80 multi_task)

# A fleet of actors feeding the learners of one named system (issue 19): fixed domains 130..135.
chorus_process_tests(test_fleet.py 130 fleet_equivalence fleet_faults crawler_fleet)

# Claims that had no test (issue 15's gap list): fixed domains 30..43.
chorus_process_tests(test_gaps.py 30 lease_rejoin max_lag_bound onpolicy_over_dds crawler_equivalence
  checkpoint_refusals monitor_read_only silent_actor_rejoin)

# chorus-actor's behavior spread against chorus-experiment's, and through the crawler's launch
# file (issue 12): fixed domains 46..49.
chorus_process_tests(test_gaps.py 46 crawler_spread_equivalence crawler_launch_spread)

# Fault injection and bad input (issue 7), domains base + 30 ... (180 ... 193 by default).
math(EXPR fault_domain_base "${CHORUS_INTEGRATION_DOMAIN_BASE} + 30")
chorus_process_tests(test_faults.py ${fault_domain_base}
  actor_restart
  lossless_pause
  lossless_stop_stalled
  shm_leftovers
  bad_output_dir
  bad_launch_files
  bad_values
)
