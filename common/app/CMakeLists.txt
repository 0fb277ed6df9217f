# chorus_app: the application layer of the services and tools (header-only): timing and
# periodic deadlines, process ids and the executable's directory, logging set-up, output
# checks and stop signals. Neither DDS nor CLI11 here.
add_library(chorus_app INTERFACE)
target_include_directories(chorus_app INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_app INTERFACE chorus_core spdlog::spdlog Threads::Threads)
