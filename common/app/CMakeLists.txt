# chorus_app: the application layer of the services and tools: timing and periodic deadlines,
# process ids and the executable's directory, logging set-up, output checks, stop signals and
# child processes. Neither DDS nor CLI11 here.
add_library(chorus_app STATIC src/child_process.cpp)
target_include_directories(chorus_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_app PUBLIC chorus_core spdlog::spdlog Threads::Threads PRIVATE chorus_warnings)
