# The Debian package (CPack DEB): `cmake --build build --target package` or tools/package writes
# build/chorus_VERSION_ARCH.deb from the install rules (cmake/ChorusInstall.cmake) with prefix
# /usr. Depends: dpkg-shlibdeps for the libraries, plus the programs and data chorus calls.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME chorus)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "chorus maintainers <maintainers@users.noreply.chorus.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "distributed off-policy actor/learner reinforcement learning over DDS")
set(CPACK_PACKAGE_DESCRIPTION "One behavior actor, many task learners, one stream of experience.
The importance-sampling policy gradient of Kimura and Kobayashi as a C++
library, an in-process experiment runner and a distributed actor/learner
service over Fast DDS, with a monitor, a recorder, systemd units and the
Python module chorus.")
set(CPACK_SET_DESTDIR ON)  # absolute install paths (/etc/chorus) land in the package root
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)  # the prefix the install runs with under CPACK_SET_DESTDIR
set(CPACK_STRIP_FILES ON)
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# fastdds-tools: the discovery server (chorus-discovery.service); libjs-chart.js: chorus-monitor
# serve; adduser: postinst; python3 and numpy: the Python module, built for this minor version.
set(chorus_python_depends)
if(CHORUS_WITH_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(chorus_python_depends ", python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}~), python3 (<< ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}.999), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, fastdds-tools, libjs-chart.js${chorus_python_depends}")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openssl, python3-matplotlib")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/postrm
    ${PROJECT_SOURCE_DIR}/deploy/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
