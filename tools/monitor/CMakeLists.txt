# chorus-monitor: a read-only DDS participant that lists, measures and shows a running chorus
# system, including the Fast DDS statistics topics. The statistics struct types are generated
# from fastdds_statistics.idl (libfastrtps-dev ships their IDL but not their generated C++).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(CHORUS_FASTDDSGEN fastddsgen REQUIRED)

set(CHORUS_MONITOR_IDL ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_statistics.idl)
set(CHORUS_MONITOR_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(CHORUS_MONITOR_GENERATED_SOURCES
  ${CHORUS_MONITOR_GENERATED_DIR}/fastdds_statistics.cxx
  ${CHORUS_MONITOR_GENERATED_DIR}/fastdds_statistics.h
  ${CHORUS_MONITOR_GENERATED_DIR}/fastdds_statisticsPubSubTypes.cxx
  ${CHORUS_MONITOR_GENERATED_DIR}/fastdds_statisticsPubSubTypes.h
)
add_custom_command(
  OUTPUT ${CHORUS_MONITOR_GENERATED_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CHORUS_MONITOR_GENERATED_DIR}
  COMMAND ${CHORUS_FASTDDSGEN} -replace -d ${CHORUS_MONITOR_GENERATED_DIR} ${CHORUS_MONITOR_IDL}
  DEPENDS ${CHORUS_MONITOR_IDL}
  COMMENT "fastddsgen: generating the Fast DDS statistics types for chorus-monitor"
  VERBATIM
)
# Generated code, built without our warning flags.
add_library(chorus_monitor_statistics_types STATIC ${CHORUS_MONITOR_GENERATED_SOURCES})
target_include_directories(chorus_monitor_statistics_types SYSTEM PUBLIC ${CHORUS_MONITOR_GENERATED_DIR})
target_link_libraries(chorus_monitor_statistics_types PUBLIC fastcdr fastrtps)

add_executable(chorus-monitor
  main.cpp
  observer.cpp
  wire_json.cpp
  text.cpp
  list_command.cpp
  hz_command.cpp
  echo_command.cpp
  status_command.cpp
)
target_link_libraries(chorus-monitor PRIVATE chorus_monitor_statistics_types chorus_wire chorus_dds chorus_cli chorus_core
                                             chorus_warnings fastrtps fastcdr nlohmann_json::nlohmann_json
                                             Threads::Threads)
