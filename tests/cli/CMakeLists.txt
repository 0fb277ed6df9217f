# Process-level smoke tests of the command-line tools (no DDS).
add_test(NAME cli.experiment
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_experiment_cli.py
                 --bin $<TARGET_FILE_DIR:chorus-experiment> --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/experiment_cli
                 $<$<BOOL:${CHORUS_WITH_BULLET}>:--with-crawler>)
set_tests_properties(cli.experiment PROPERTIES LABELS cli TIMEOUT 300)
