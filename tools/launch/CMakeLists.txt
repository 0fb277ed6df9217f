add_executable(chorus-launch main.cpp launcher.cpp)
target_link_libraries(chorus-launch PRIVATE chorus_dds chorus_cli chorus_core chorus_warnings yaml-cpp
                                            nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(chorus-launch PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
