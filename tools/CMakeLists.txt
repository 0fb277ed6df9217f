add_subdirectory(experiment)
if(CHORUS_WITH_DDS)
  add_subdirectory(launch)
endif()
