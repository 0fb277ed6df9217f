# chorus-monitor: a read-only DDS participant that lists, measures and shows a running chorus
# system, including the Fast DDS statistics topics (through chorus_dds_observer: no Fast DDS here).
# The monitor's text formats (tables, numbers, JSON summaries), shared with chorus-launch.
add_library(chorus_monitor_text STATIC text.cpp)
target_include_directories(chorus_monitor_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_monitor_text PUBLIC nlohmann_json::nlohmann_json PRIVATE chorus_warnings)

add_executable(chorus-monitor
  main.cpp
  list_command.cpp
  hz_command.cpp
  echo_command.cpp
  status_command.cpp
  serve_command.cpp
)
target_link_libraries(chorus-monitor PRIVATE chorus_monitor_text chorus_app chorus_dds_observer chorus_dds chorus_cli chorus_core chorus_warnings
                                             nlohmann_json::nlohmann_json Threads::Threads)
# `serve`: cpp-httplib (Debian libcpp-httplib-dev) and Debian's Chart.js, served from its installed path.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(chorus-monitor PRIVATE chorus_dashboard_model PkgConfig::CPP_HTTPLIB)
target_compile_definitions(chorus-monitor PRIVATE CHORUS_CHARTJS_DEFAULT="/usr/share/javascript/chart.js/chart.min.js")
