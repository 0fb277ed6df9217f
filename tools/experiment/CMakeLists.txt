add_executable(chorus-experiment main.cpp)
target_link_libraries(chorus-experiment PRIVATE chorus_cli chorus_core chorus_warnings Threads::Threads)
