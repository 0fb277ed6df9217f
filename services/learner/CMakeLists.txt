add_executable(chorus-learner main.cpp learner_service.cpp)
target_link_libraries(chorus-learner PRIVATE chorus_dds chorus_cli chorus_core chorus_warnings spdlog::spdlog
                                             nlohmann_json::nlohmann_json)
target_include_directories(chorus-learner PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../common)
