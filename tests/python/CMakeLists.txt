# The Python module through pytest (Debian's python3-pytest and python3-numpy): the Gymnasium-
# style environments, the feedable learner against a dense reference, chorus.experiment equal
# to chorus-experiment bit for bit, help(), and bad input.
add_test(NAME python.module
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_chorus.py)
set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHORUS_BIN=${CMAKE_BINARY_DIR}/bin;CHORUS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work;CHORUS_WITH_BULLET=$<BOOL:${CHORUS_WITH_BULLET}>")

# chorus.serve_actor over real DDS with C++ chorus-learner processes (domain 232, one test after the other: the only valid id of the four given to it).
add_test(NAME python.serve_actor
         COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_serve_actor.py)
set_tests_properties(python.serve_actor PROPERTIES LABELS "python;integration" TIMEOUT 600 SKIP_RETURN_CODE 77
  RESOURCE_LOCK chorus_dds_processes
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHORUS_BIN=${CMAKE_BINARY_DIR}/bin;CHORUS_SOURCE_DIR=${PROJECT_SOURCE_DIR};CHORUS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work-serve;CHORUS_TEST_DOMAIN=232")

# Box (continuous) actions: examples/push_env.py learned over real DDS by two chorus-learner
# processes with the linear-Gaussian policy (domain 83, its own).
# Box actions (issue 16): the clipping, bounds and feedable-learner checks.
add_test(NAME python.box_actions
         COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider -k "not is_learned"
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_box_actions.py)
set_tests_properties(python.box_actions PROPERTIES LABELS "python;integration" TIMEOUT 600 SKIP_RETURN_CODE 77
  RESOURCE_LOCK chorus_dds_processes
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHORUS_BIN=${CMAKE_BINARY_DIR}/bin;CHORUS_SOURCE_DIR=${PROJECT_SOURCE_DIR};CHORUS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work-box;CHORUS_TEST_DOMAIN=83")
# push_env learned over DDS by two C++ learners with --preset recommended; each task must end at
# 60 % of a hand-written controller's average reward (its own entry: it is the long one).
add_test(NAME python.box_actions_learned
         COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider -k "is_learned"
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_box_actions.py)
set_tests_properties(python.box_actions_learned PROPERTIES LABELS "python;integration" TIMEOUT 600
  SKIP_RETURN_CODE 77 RESOURCE_LOCK chorus_dds_processes
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHORUS_BIN=${CMAKE_BINARY_DIR}/bin;CHORUS_SOURCE_DIR=${PROJECT_SOURCE_DIR};CHORUS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work-box;CHORUS_TEST_DOMAIN=83")
