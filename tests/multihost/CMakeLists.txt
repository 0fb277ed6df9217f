# Multi-host tests on one machine: network namespaces joined by veth links (created and removed
# by each test; root needed, skipped otherwise). Own namespaces, so the domain id cannot collide.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# multihost.PREFIX<TEST> for each TEST of SCRIPT (skipped, code 77, without root or ip netns).
function(chorus_namespace_tests script prefix)
  foreach(test IN LISTS ARGN)
    add_test(NAME multihost.${prefix}${test}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${test}
              --bin $<TARGET_FILE_DIR:chorus-actor> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${prefix}${test}
              --domain 7 --source ${PROJECT_SOURCE_DIR})
    set_tests_properties(multihost.${prefix}${test} PROPERTIES LABELS integration TIMEOUT 240 SKIP_RETURN_CODE 77
                         RESOURCE_LOCK chorus_dds_processes)
  endforeach()
endfunction()
chorus_namespace_tests(test_multihost.py "" discovery_server secure_peers no_server)
# 10% random packet loss (nftables) between the actor's host and each learner's (issue 7); 40% of
# the discovery server's packets (no learner dropped at its lease).
chorus_namespace_tests(test_packet_loss.py packet_loss_ lossless realtime discovery)

# Deployment files: systemd units (systemd-analyze verify, skipped without it) and Kubernetes
# manifests (parsed and cross-checked by chorus-check-manifests).
add_executable(chorus-check-manifests check_manifests.cpp)
target_link_libraries(chorus-check-manifests PRIVATE yaml-cpp chorus_warnings)
foreach(test systemd k8s)
  add_test(NAME deploy.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_deploy.py ${test}
            --bin $<TARGET_FILE_DIR:chorus-actor> --checker $<TARGET_FILE:chorus-check-manifests>
            --work ${CMAKE_CURRENT_BINARY_DIR}/work/deploy-${test} --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(deploy.${test} PROPERTIES LABELS integration TIMEOUT 60 SKIP_RETURN_CODE 77)
endforeach()

# The fault-injection soak, short: 150 s of seeded faults (kills, stops, loss bursts, actor
# restarts) and every invariant of tools/chaos after them (issue 15; the hour is run by hand).
set(CHORUS_CHAOS_SHORT_OUT ${CMAKE_CURRENT_BINARY_DIR}/work/chaos-short)
add_test(NAME faults.chaos_short
  COMMAND sh -c "rm -rf '${CHORUS_CHAOS_SHORT_OUT}' && exec '${PROJECT_SOURCE_DIR}/tools/chaos' --duration 150 --seed 1 --domain 44 --bin '$<TARGET_FILE_DIR:chorus-actor>' --out '${CHORUS_CHAOS_SHORT_OUT}'")
set_tests_properties(faults.chaos_short PROPERTIES LABELS integration TIMEOUT 900 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK chorus_dds_processes)
