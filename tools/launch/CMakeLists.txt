# chorus-launch: the launch-file parser, the process supervisor and the progress table (which
# uses the monitor's table and number formats).
add_executable(chorus-launch main.cpp launch_file.cpp supervisor.cpp progress.cpp)
target_link_libraries(chorus-launch PRIVATE chorus_monitor_text chorus_dds chorus_cli chorus_app chorus_core
                                            chorus_warnings yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
