# The layering rule (docs/design.md §3): Fast DDS only in common/dds, no CLI11 or DDS
# in the core. The second test plants breaches to show the check can fail.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering.rule COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py
                                    ${PROJECT_SOURCE_DIR})
add_test(NAME layering.check_finds_breaches
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py --self-test)
set_tests_properties(layering.rule layering.check_finds_breaches PROPERTIES LABELS unit TIMEOUT 30)
