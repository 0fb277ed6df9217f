# chorus_dds: the only library that includes Fast DDS. The wire types are generated from
# idl/chorus.idl by fastddsgen into the build tree at build time (nothing generated is committed).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(CHORUS_FASTDDSGEN fastddsgen REQUIRED)

set(CHORUS_IDL ${PROJECT_SOURCE_DIR}/idl/chorus.idl)
set(CHORUS_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(CHORUS_GENERATED_SOURCES
  ${CHORUS_GENERATED_DIR}/chorus.cxx
  ${CHORUS_GENERATED_DIR}/chorus.h
  ${CHORUS_GENERATED_DIR}/chorusPubSubTypes.cxx
  ${CHORUS_GENERATED_DIR}/chorusPubSubTypes.h
)
add_custom_command(
  OUTPUT ${CHORUS_GENERATED_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CHORUS_GENERATED_DIR}
  COMMAND ${CHORUS_FASTDDSGEN} -replace -d ${CHORUS_GENERATED_DIR} ${CHORUS_IDL}
  DEPENDS ${CHORUS_IDL}
  COMMENT "fastddsgen: generating the chorus wire types from idl/chorus.idl"
  VERBATIM
)

# Generated code, built without our warning flags.
add_library(chorus_wire STATIC ${CHORUS_GENERATED_SOURCES})
target_include_directories(chorus_wire SYSTEM PUBLIC ${CHORUS_GENERATED_DIR})
target_link_libraries(chorus_wire PUBLIC fastcdr fastrtps)
set_target_properties(chorus_wire PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(CHORUS_DDS_SOURCES
  src/bus.cpp
  src/convert.cpp
)
add_library(chorus_dds STATIC ${CHORUS_DDS_SOURCES})
target_include_directories(chorus_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_dds PUBLIC chorus_core PRIVATE chorus_wire chorus_warnings)
target_compile_definitions(chorus_dds PRIVATE CHORUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
