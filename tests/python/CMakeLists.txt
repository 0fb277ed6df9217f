# The Python module through pytest (Debian's python3-pytest and python3-numpy): the Gymnasium-
# style environments, the feedable learner against a dense reference, chorus.experiment equal
# to chorus-experiment bit for bit, help(), and bad input.
add_test(NAME python.module
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_chorus.py)
set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CHORUS_BIN=${CMAKE_BINARY_DIR}/bin;CHORUS_TEST_WORK=${CMAKE_CURRENT_BINARY_DIR}/work;CHORUS_WITH_BULLET=$<BOOL:${CHORUS_WITH_BULLET}>")
