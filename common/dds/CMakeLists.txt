# chorus_dds: the only library that includes Fast DDS. The wire types are generated from
# idl/chorus.idl by fastddsgen into the build tree at build time (nothing generated is committed).
include(${PROJECT_SOURCE_DIR}/cmake/ChorusIdl.cmake)
chorus_idl_library(chorus_wire ${PROJECT_SOURCE_DIR}/idl/chorus.idl "generating the chorus wire types from idl/chorus.idl")

set(CHORUS_DDS_SOURCES
  src/bus.cpp
  src/convert.cpp
  src/wire_codec.cpp
  src/message_json.cpp
  src/raw_capture.cpp
  src/recorded_stream.cpp
)
add_library(chorus_dds STATIC ${CHORUS_DDS_SOURCES})
target_include_directories(chorus_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_dds PUBLIC chorus_core PRIVATE chorus_mcap chorus_wire chorus_warnings)
target_compile_definitions(chorus_dds PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# chorus_dds_observer: chorus-monitor's read-only view of a domain (discovery, the chorus
# topics as JSON, the Fast DDS statistics topics). The statistics struct types are generated
# from fastdds_statistics.idl (libfastrtps-dev ships their IDL but not their generated C++).
chorus_idl_library(chorus_monitor_statistics_types ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_statistics.idl
                   "generating the Fast DDS statistics types for chorus-monitor")
add_library(chorus_dds_observer STATIC src/observer.cpp src/wire_json.cpp)
target_include_directories(chorus_dds_observer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_dds_observer PUBLIC chorus_dds nlohmann_json::nlohmann_json
                                          PRIVATE chorus_monitor_statistics_types chorus_wire chorus_warnings
                                                  Threads::Threads)
