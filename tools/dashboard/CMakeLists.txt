# chorus-dashboard: a live web dashboard of a running system (read-only DDS participant through
# chorus_dds_observer; cpp-httplib serves the page, Chart.js from Debian draws the curves).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# What the dashboard shows, built from status samples (no DDS, no HTTP: unit-tested).
add_library(chorus_dashboard_model STATIC dashboard_model.cpp page.cpp)
target_include_directories(chorus_dashboard_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_dashboard_model PUBLIC nlohmann_json::nlohmann_json PRIVATE chorus_warnings)

add_executable(chorus-dashboard main.cpp)
target_link_libraries(chorus-dashboard PRIVATE chorus_dashboard_model chorus_dds_observer chorus_dds chorus_cli
                                               chorus_core chorus_warnings PkgConfig::CPP_HTTPLIB Threads::Threads)
target_compile_definitions(chorus-dashboard PRIVATE
  CHORUS_CHARTJS_DEFAULT="/usr/share/javascript/chart.js/chart.min.js")
