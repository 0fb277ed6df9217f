add_executable(chorus-fleet-sim main.cpp)
target_link_libraries(chorus-fleet-sim PRIVATE chorus_cli chorus_core chorus_warnings)
