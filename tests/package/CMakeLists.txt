# Packaging: the installed prefix moved elsewhere (install), the .deb unpacked and checked by
# lintian (deb, which reuses this build tree), --version everywhere (version). Domains 230, 231.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
list(JOIN CHORUS_PROGRAMS "," chorus_programs)
set(domain 230)
foreach(test IN ITEMS install deb version)
  add_test(NAME package.${test}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_package.py ${test}
            --build ${CMAKE_BINARY_DIR} --bin $<TARGET_FILE_DIR:chorus-actor> --source ${PROJECT_SOURCE_DIR}
            --work ${CMAKE_CURRENT_BINARY_DIR}/work/${test} --domain ${domain} --version ${PROJECT_VERSION}
            --fastdds ${CHORUS_FASTDDS_VERSION} --programs ${chorus_programs})
  set_tests_properties(package.${test} PROPERTIES LABELS package TIMEOUT 900 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK chorus_dds_processes)
  math(EXPR domain "${domain} + 1")
endforeach()
