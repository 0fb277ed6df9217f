# chorus-record (DDS -> MCAP) and chorus-mcap-info (reads recordings; DDS-free).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/chorus.idl)
file(READ ${PROJECT_SOURCE_DIR}/idl/chorus.idl CHORUS_WIRE_IDL_TEXT)
configure_file(wire_idl.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/wire_idl.cpp @ONLY)

add_library(chorus_recording STATIC recording.cpp ${CMAKE_CURRENT_BINARY_DIR}/wire_idl.cpp)
target_include_directories(chorus_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/common/dds/include)  # cdr_peek.hpp: no Fast DDS
target_link_libraries(chorus_recording PUBLIC chorus_mcap PRIVATE chorus_warnings)

add_executable(chorus-mcap-info mcap_info.cpp)
target_link_libraries(chorus-mcap-info PRIVATE chorus_recording chorus_cli nlohmann_json::nlohmann_json chorus_warnings)

if(CHORUS_WITH_DDS)
  add_executable(chorus-record main.cpp recorder.cpp)
  target_link_libraries(chorus-record PRIVATE chorus_recording chorus_dds chorus_cli chorus_app spdlog::spdlog
                                              chorus_warnings)
endif()
