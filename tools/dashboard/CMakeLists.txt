# The model and page of `chorus-monitor serve` (no DDS, no HTTP here: unit-tested). cpp-httplib
# serves them from tools/monitor; Chart.js comes from Debian's libjs-chart.js. The page is
# page.html, compiled in as a string.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/page.html CHORUS_DASHBOARD_PAGE)
configure_file(page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/page.cpp @ONLY)

add_library(chorus_dashboard_model STATIC dashboard_model.cpp ${CMAKE_CURRENT_BINARY_DIR}/page.cpp)
target_include_directories(chorus_dashboard_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(chorus_dashboard_model PUBLIC nlohmann_json::nlohmann_json PRIVATE chorus_warnings)
