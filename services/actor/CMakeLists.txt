# The actor service as a library (unit tests use its parts), and its executable.
add_library(chorus_actor_service STATIC actor_service.cpp behavior_params.cpp batch_sender.cpp)
target_include_directories(chorus_actor_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_actor_service PUBLIC chorus_dds chorus_cli chorus_core chorus_app spdlog::spdlog
                                                  nlohmann_json::nlohmann_json PRIVATE chorus_warnings)
add_executable(chorus-actor main.cpp)
target_link_libraries(chorus-actor PRIVATE chorus_actor_service chorus_warnings)
