# Process-level tests of chorus-monitor: real chorus-actor / chorus-learner processes over real
# DDS, one domain id per test (195..199), driven by Python (stdlib only). They share the resource
# lock of tests/integration: their timing checks assume no other DDS test competes for the CPU.
# monitor.tshark skips (exit 77) where tshark is missing or may not capture on loopback.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(CHORUS_MONITOR_TESTS
  status_json
  learner_gone
  statistics
  tshark
  bad_arguments
)
set(domain 195)
foreach(test IN LISTS CHORUS_MONITOR_TESTS)
  add_test(NAME monitor.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_monitor.py ${test}
            --bin $<TARGET_FILE_DIR:chorus-monitor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test}
            --domain ${domain} --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(monitor.${test} PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK chorus_dds_processes)
  math(EXPR domain "${domain} + 1")
endforeach()

# A fleet of three actors (issue 19), on a domain of this build's integration range
# (base + 44: after the fault tests' base + 30 ... base + 43).
math(EXPR fleet_domain "${CHORUS_INTEGRATION_DOMAIN_BASE} + 44")
add_test(NAME monitor.fleet
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_monitor.py fleet
          --bin $<TARGET_FILE_DIR:chorus-monitor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/fleet
          --domain ${fleet_domain} --source ${PROJECT_SOURCE_DIR})
set_tests_properties(monitor.fleet PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK chorus_dds_processes)
