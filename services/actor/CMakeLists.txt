add_executable(chorus-actor main.cpp actor_service.cpp)
target_link_libraries(chorus-actor PRIVATE chorus_dds chorus_cli chorus_core chorus_warnings spdlog::spdlog
                                           nlohmann_json::nlohmann_json)
target_include_directories(chorus-actor PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../common)
