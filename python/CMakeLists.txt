# The Python module `chorus` (pybind11): the compiled part chorus._core plus the pure-Python
# package python/chorus/, assembled in build/python/chorus (PYTHONPATH=build/python).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)

pybind11_add_module(chorus_python_core MODULE core_module.cpp)
target_link_libraries(chorus_python_core PRIVATE chorus_core chorus_warnings)
set(CHORUS_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/chorus)
set_target_properties(chorus_python_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CHORUS_PYTHON_DIR})

file(GLOB CHORUS_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/chorus/*.py)
foreach(source IN LISTS CHORUS_PYTHON_SOURCES)
  get_filename_component(name ${source} NAME)
  configure_file(${source} ${CHORUS_PYTHON_DIR}/${name} COPYONLY)
endforeach()
