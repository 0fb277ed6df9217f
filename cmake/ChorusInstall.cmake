# Install rules (GNUInstallDirs): `cmake --install build --prefix P` lays out P/bin, P/libexec/chorus,
# P/share/chorus/{envs,qos,launch}, P/lib/systemd/system, P/share/doc/chorus and the Python module;
# the installed binaries find their data at <their dir>/../share/chorus (chorus/data_dir.hpp),
# so the prefix can be copied anywhere. The .deb (cmake/ChorusPackage.cmake) is this install with
# prefix /usr.
include(GNUInstallDirs)

set(CHORUS_PROGRAMS chorus-experiment chorus-bench chorus-mcap-info chorus-record)
if(CHORUS_WITH_DDS)
  list(APPEND CHORUS_PROGRAMS chorus-actor chorus-learner chorus-launch chorus-monitor)
endif()
foreach(program IN LISTS CHORUS_PROGRAMS)
  if(TARGET ${program})
    install(TARGETS ${program} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

install(PROGRAMS deploy/security/check-identity deploy/security/make-identities
        DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/chorus)
install(DIRECTORY deploy/envs deploy/qos deploy/launch DESTINATION ${CMAKE_INSTALL_DATADIR}/chorus)
install(FILES deploy/systemd/chorus-actor.service deploy/systemd/chorus-discovery.service
              deploy/systemd/chorus-learner@.service
        DESTINATION lib/systemd/system)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES deploy/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
# Debian's changelog.gz of a native package (gzip -n: no time stamp, the same bytes every build).
execute_process(COMMAND gzip -9n -c ${PROJECT_SOURCE_DIR}/deploy/debian/changelog
                OUTPUT_FILE ${CMAKE_BINARY_DIR}/changelog.gz)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/debian/changelog)
install(FILES ${CMAKE_BINARY_DIR}/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

# /etc/chorus/chorus.env: GNUInstallDirs' rule for the prefix /usr (its configuration lives in
# /etc), taken at install time so that the package (prefix /usr) and a private prefix P
# (P/etc/chorus) each get theirs; in the .deb it is a conffile (deploy/debian/conffiles).
install(CODE [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(chorus_confdir /etc/chorus)
  else()
    set(chorus_confdir "${CMAKE_INSTALL_PREFIX}/etc/chorus")
  endif()
]])
install(CODE "file(INSTALL \"${PROJECT_SOURCE_DIR}/deploy/systemd/chorus.env\" DESTINATION \"\${chorus_confdir}\")")

if(CHORUS_WITH_PYTHON)
  # Debian's path for Python 3 modules of every minor version (sys.path of /usr/bin/python3).
  set(CHORUS_INSTALL_PYTHONDIR lib/python3/dist-packages CACHE STRING "where the Python module chorus is installed")
  install(TARGETS chorus_python_core LIBRARY DESTINATION ${CHORUS_INSTALL_PYTHONDIR}/chorus)
  if(TARGET chorus_python_actor)  # chorus.serve_actor (with the services)
    install(TARGETS chorus_python_actor LIBRARY DESTINATION ${CHORUS_INSTALL_PYTHONDIR}/chorus)
  endif()
  install(DIRECTORY ${CMAKE_BINARY_DIR}/python/chorus/ DESTINATION ${CHORUS_INSTALL_PYTHONDIR}/chorus
          FILES_MATCHING PATTERN "*.py")
endif()
