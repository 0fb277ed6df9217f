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
# 10% random packet loss (nftables) between the actor's host and each learner's (issue 7).
chorus_namespace_tests(test_packet_loss.py packet_loss_ lossless realtime)
# tools/chaos for 150 s (issue 15): seeded kills, stops, packet loss and actor restarts, then its
# invariants (exit 1 when one fails; 77 without root, ip netns or nft). The hour is run by hand.
add_test(NAME chaos.short
  COMMAND /bin/sh -c "rm -rf \"$1\" && exec \"$0\" --duration 150 --seed 1 --out \"$1\" --bin \"$2\""
          ${PROJECT_SOURCE_DIR}/tools/chaos ${CMAKE_CURRENT_BINARY_DIR}/work/chaos $<TARGET_FILE_DIR:chorus-actor>)
set_tests_properties(chaos.short PROPERTIES LABELS integration TIMEOUT 600 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK chorus_dds_processes)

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
