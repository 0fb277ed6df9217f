# chorus-monitor: a read-only DDS participant that lists, measures and shows a running chorus
# system, including the Fast DDS statistics topics (through chorus_dds_observer: no Fast DDS here).
add_executable(chorus-monitor
  main.cpp
  text.cpp
  list_command.cpp
  hz_command.cpp
  echo_command.cpp
  status_command.cpp
)
target_link_libraries(chorus-monitor PRIVATE chorus_dds_observer chorus_dds chorus_cli chorus_core chorus_warnings
                                             nlohmann_json::nlohmann_json Threads::Threads)
