add_subdirectory(unit)
add_subdirectory(cli)
if(CHORUS_WITH_DDS)
  # Process-level suites over real DDS.
  add_subdirectory(integration)
  add_subdirectory(monitor)
  add_subdirectory(multihost)
  add_subdirectory(security)
endif()
