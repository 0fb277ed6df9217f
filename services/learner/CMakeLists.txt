# The learner service as a library (unit tests use its parts), and its executable.
add_library(chorus_learner_service STATIC learner_service.cpp task_learner.cpp actor_follower.cpp fleet_members.cpp)
target_include_directories(chorus_learner_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_learner_service PUBLIC chorus_dds chorus_mcap chorus_cli chorus_core chorus_app spdlog::spdlog
                                                    nlohmann_json::nlohmann_json PRIVATE chorus_warnings)
add_executable(chorus-learner main.cpp)
target_link_libraries(chorus-learner PRIVATE chorus_learner_service chorus_warnings)
