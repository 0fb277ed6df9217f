# chorus-monitor: a read-only DDS participant that lists, measures and shows a running chorus
# system, including the Fast DDS statistics topics. The statistics struct types are generated
# from fastdds_statistics.idl (libfastrtps-dev ships their IDL but not their generated C++).
include(${PROJECT_SOURCE_DIR}/cmake/ChorusIdl.cmake)
chorus_idl_library(chorus_monitor_statistics_types ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_statistics.idl
                   "generating the Fast DDS statistics types for chorus-monitor")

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
