# Process-level smoke tests of the command-line tools (no DDS).
# (A plain list, not a generator expression: an empty one would pass "" as an argument.)
set(with_crawler_flag "")
if(CHORUS_WITH_BULLET)
  set(with_crawler_flag --with-crawler)
endif()
add_test(NAME cli.experiment
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_experiment_cli.py
                 --bin $<TARGET_FILE_DIR:chorus-experiment> --source ${PROJECT_SOURCE_DIR}
                 --work ${CMAKE_CURRENT_BINARY_DIR}/experiment_cli ${with_crawler_flag})
set_tests_properties(cli.experiment PROPERTIES LABELS cli TIMEOUT 300)

# chorus-bench's distributed cases with tiny sizes (real DDS processes, domains 200..203):
# JSON keys and sane values, bad flags; no timing checks.
if(CHORUS_WITH_DDS)
  add_test(NAME cli.bench_smoke
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_cli.py
                   --bench $<TARGET_FILE:chorus-bench> --work ${CMAKE_CURRENT_BINARY_DIR}/bench_cli --domain-base 200
                   ${with_crawler_flag})
  set_tests_properties(cli.bench_smoke PROPERTIES LABELS cli TIMEOUT 300 RESOURCE_LOCK chorus_dds_processes)
endif()

# Learner presets: recorded settings, overrides, bad input (exit 2), recommended ahead of paper.
add_test(NAME cli.presets
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_presets_cli.py
                 --bin $<TARGET_FILE_DIR:chorus-experiment> --work ${CMAKE_CURRENT_BINARY_DIR}/presets_cli)
set_tests_properties(cli.presets PROPERTIES LABELS cli TIMEOUT 120)

# chorus-fleet-sim (issue 19): bad input (exit 2), the T90 table's form, --mixed.
add_test(NAME cli.fleet_sim
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_fleet_sim_cli.py
                 --bin $<TARGET_FILE_DIR:chorus-fleet-sim>)
set_tests_properties(cli.fleet_sim PROPERTIES LABELS cli TIMEOUT 120)

# tools/compare-runs: pooled means and bootstrap intervals against hand computations, coverage, bad input.
add_test(NAME cli.compare_runs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_compare_runs_cli.py
                 --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/compare_runs_cli)
set_tests_properties(cli.compare_runs PROPERTIES LABELS cli TIMEOUT 120)
