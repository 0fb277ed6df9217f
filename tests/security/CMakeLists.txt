# DDS-Security tests: identities made by deploy/security/make-identities, secure profiles
# through --profiles, real processes on loopback (one domain id per test).
find_package(Python3 REQUIRED COMPONENTS Interpreter)

add_executable(chorus-rogue chorus_rogue.cpp)
target_link_libraries(chorus-rogue PRIVATE chorus_dds chorus_warnings)

set(CHORUS_SECURITY_TESTS learn encrypted no_identity wrong_role tampered foreign_task identities)
if(TARGET chorus-monitor)
  list(APPEND CHORUS_SECURITY_TESTS monitor)
endif()
function(chorus_security_test test domain)
  add_test(NAME security.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_security.py ${test}
            --bin $<TARGET_FILE_DIR:chorus-actor> --rogue $<TARGET_FILE:chorus-rogue>
            --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test} --domain ${domain} --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(security.${test} PROPERTIES LABELS integration TIMEOUT 240 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK chorus_dds_processes)
endfunction()
set(domain 212)
foreach(test IN LISTS CHORUS_SECURITY_TESTS)
  chorus_security_test(${test} ${domain})
  math(EXPR domain "${domain} + 2")
endforeach()

# Several tasks in one learner process under one identity (issue 17): domain 82.
chorus_security_test(multi_task 82)

# A secure learner with no actor joins again with a new participant: domain 126.
chorus_security_test(rediscover 126)

# chorus-monitor serve under DDS-Security with the monitor identity (domain 232: inside the
# default --domains of make-identities).
if(TARGET chorus-monitor)
  chorus_security_test(dashboard 232)
endif()
