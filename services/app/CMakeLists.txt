# The services' application layer (header-only): ids, logging, output checks, signals and
# timing. No DDS here.
add_library(chorus_app INTERFACE)
target_include_directories(chorus_app INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_app INTERFACE chorus_core spdlog::spdlog)
