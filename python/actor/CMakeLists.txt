# chorus._actor: the actor service (DDS) in the Python process, stepping a Python environment
# (chorus.serve_actor). A module of its own, so `import chorus` loads no DDS library.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)
set_target_properties(chorus_actor_service chorus_dds chorus_wire chorus_mcap chorus_app chorus_cli
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)
pybind11_add_module(chorus_python_actor MODULE actor_module.cpp)
target_link_libraries(chorus_python_actor PRIVATE chorus_actor_service chorus_warnings)
set_target_properties(chorus_python_actor PROPERTIES OUTPUT_NAME _actor LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/chorus)
