# chorus-monitor serve: the model against hand-built status samples (Catch2), and process-level tests
# with a live actor and two learners over real DDS (domains 190 and 191), driven by Python.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_executable(chorus_dashboard_tests test_dashboard_model.cpp ${PROJECT_SOURCE_DIR}/tests/unit/main.cpp)
target_link_libraries(chorus_dashboard_tests PRIVATE chorus_dashboard_model chorus_warnings Catch2::Catch2)
add_test(NAME dashboard.model COMMAND chorus_dashboard_tests)
set_tests_properties(dashboard.model PROPERTIES LABELS unit)

set(domain 190)
foreach(test IN ITEMS live browser)
  add_test(NAME dashboard.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_dashboard.py ${test}
            --bin $<TARGET_FILE_DIR:chorus-monitor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test} --domain ${domain})
  set_tests_properties(dashboard.${test} PROPERTIES LABELS integration TIMEOUT 180 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK chorus_dds_processes)
  math(EXPR domain "${domain} + 1")
endforeach()
# Over a discovery server (domain 232, port 24232).
add_test(NAME dashboard.discovery
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_dashboard.py discovery
          --bin $<TARGET_FILE_DIR:chorus-monitor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/discovery --domain 232)
set_tests_properties(dashboard.discovery PROPERTIES LABELS integration TIMEOUT 180 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK chorus_dds_processes)
