set(CHORUS_BENCH_SOURCES main.cpp bench_learner.cpp)
if(CHORUS_WITH_DDS)
  # The distributed cases (transport, latency, record) start chorus-actor / chorus-learner / chorus-record
  # processes; task_scaling runs the learner service's loop core in process.
  list(APPEND CHORUS_BENCH_SOURCES bench_transport.cpp bench_latency.cpp bench_replay.cpp bench_tasks.cpp bench_record.cpp
       bench_fleet.cpp child_process.cpp)
endif()
add_executable(chorus-bench ${CHORUS_BENCH_SOURCES})
target_link_libraries(chorus-bench PRIVATE chorus_cli chorus_app chorus_core chorus_warnings nlohmann_json::nlohmann_json)
if(CHORUS_WITH_DDS)
  target_link_libraries(chorus-bench PRIVATE chorus_dds chorus_mcap chorus_learner_service)  # task_scaling: its loop core
  target_compile_definitions(chorus-bench PRIVATE CHORUS_BENCH_WITH_DDS=1)
  add_dependencies(chorus-bench chorus-actor chorus-learner chorus-record)
endif()
