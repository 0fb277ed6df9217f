# chorus-record over real DDS, checked with chorus's reader and npm's @mcap/core (exit 77 =
# skipped when node/@mcap/core are missing). Domains 204 + k (204..208: free between the bench cases, 200..203, and security, 212..; 209..211 the history tests below).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(CHORUS_RECORD_DOMAIN_BASE 204 CACHE STRING "First DDS domain id of the recording tests")
set(CHORUS_HISTORY_DOMAIN_BASE 209 CACHE STRING "First DDS domain id of the history tests")

# integration.TEST for each TEST of SCRIPT, on domains FIRST_DOMAIN + k.
function(chorus_recording_tests script first_domain)
  set(domain ${first_domain})
  foreach(test IN LISTS ARGN)
    add_test(NAME integration.${test}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${test}
              --bin $<TARGET_FILE_DIR:chorus-record> --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test}
              --domain ${domain} --source ${PROJECT_SOURCE_DIR})
    set_tests_properties(integration.${test} PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                         RESOURCE_LOCK chorus_dds_processes)
    math(EXPR domain "${domain} + 1")
  endforeach()
endfunction()

chorus_recording_tests(test_record.py ${CHORUS_RECORD_DOMAIN_BASE}
                       record_lossless record_realtime record_signals record_bad_flags record_disk_full)
# chorus-learner --history / --offline on real recordings. Domains 209..211, and 194 (free below
# the dashboard's 190..191 and the monitor's 195..) for the launch file with the recorder.
chorus_recording_tests(test_history.py ${CHORUS_HISTORY_DOMAIN_BASE} history_offline history_join history_faults)
chorus_recording_tests(test_history.py 194 history_launch)
# chorus-learner --reward (tasks the actor never had) on recordings and live. Domains 146..147
# (free between the integration tests' 150.. and anything below; DDS domain ids end at 232).
set(CHORUS_REWARD_DOMAIN_BASE 146 CACHE STRING "First DDS domain id of the reward expression tests")
chorus_recording_tests(test_reward.py ${CHORUS_REWARD_DOMAIN_BASE} reward_offline reward_live)
# Several --reward tasks in one learner process (issue 17). Domain 20 (of the integration tests'
# range, unused there).
set(CHORUS_REWARD_MULTI_DOMAIN 20 CACHE STRING "DDS domain id of the multi-task reward expression test")
chorus_recording_tests(test_reward.py ${CHORUS_REWARD_MULTI_DOMAIN} reward_multi)
