add_executable(chorus-bench main.cpp bench_learner.cpp)
target_link_libraries(chorus-bench PRIVATE chorus_cli chorus_core chorus_warnings nlohmann_json::nlohmann_json)
