# chorus_idl_library(TARGET IDL COMMENT): runs fastddsgen on IDL at build time into the build
# tree (nothing generated is committed) and builds the generated types as static library
# TARGET, without our warning flags, linked to Fast DDS.
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(CHORUS_FASTDDSGEN fastddsgen REQUIRED)

function(chorus_idl_library target idl comment)
  get_filename_component(stem ${idl} NAME_WE)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(sources ${dir}/${stem}.cxx ${dir}/${stem}.h ${dir}/${stem}PubSubTypes.cxx ${dir}/${stem}PubSubTypes.h)
  add_custom_command(
    OUTPUT ${sources}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}
    COMMAND ${CHORUS_FASTDDSGEN} -replace -d ${dir} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen: ${comment}"
    VERBATIM
  )
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} SYSTEM PUBLIC ${dir})
  target_link_libraries(${target} PUBLIC fastcdr fastrtps)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
