# Multi-host tests on one machine: network namespaces joined by veth links (created and removed
# by each test; root needed, skipped otherwise). Own namespaces, so the domain id cannot collide.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

foreach(test discovery_server secure_peers no_server)
  add_test(NAME multihost.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_multihost.py ${test}
            --bin $<TARGET_FILE_DIR:chorus-actor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test}
            --domain 7 --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(multihost.${test} PROPERTIES LABELS integration TIMEOUT 240 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK chorus_dds_processes)
endforeach()
