# The model and page of `chorus-monitor serve` (no DDS, no HTTP here: unit-tested). cpp-httplib
# serves them from tools/monitor; Chart.js comes from Debian's libjs-chart.js.
add_library(chorus_dashboard_model STATIC dashboard_model.cpp page.cpp)
target_include_directories(chorus_dashboard_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_dashboard_model PUBLIC nlohmann_json::nlohmann_json PRIVATE chorus_warnings)
