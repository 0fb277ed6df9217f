# chorus_dds: the only library that includes Fast DDS. The wire types are generated from
# idl/chorus.idl by fastddsgen into the build tree at build time (nothing generated is committed).
include(${PROJECT_SOURCE_DIR}/cmake/ChorusIdl.cmake)
# The Fast DDS version chorus is built against, for build_version() (chorus/version.hpp);
# dds::fastdds_version() is the same from the headers (tests/unit checks they agree).
set(CHORUS_FASTDDS_VERSION ${fastrtps_VERSION} PARENT_SCOPE)
chorus_idl_library(chorus_wire ${PROJECT_SOURCE_DIR}/idl/chorus.idl "generating the chorus wire types from idl/chorus.idl")

# The data-sharing variant of TransitionBatch (docs/performance.md, "Data sharing"): the struct of
# idl/chorus.idl with every sequence bounded by CHORUS_TRANSITION_SEQUENCE_BOUND elements, derived
# here so that a field added to the IDL is bounded too. chorus uses only its maximum serialized
# size: bounded and unbounded sequences have the same CDR, so samples are (de)serialized by the
# chorus_wire code and keep the type name chorus::wire::TransitionBatch.
set(CHORUS_TRANSITION_SEQUENCE_BOUND 4096 CACHE STRING
    "elements of each TransitionBatch sequence in the data-sharing (bounded) type")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/chorus.idl)
file(READ ${PROJECT_SOURCE_DIR}/idl/chorus.idl chorus_idl_text)
string(REGEX MATCH "struct TransitionBatch {[^}]*};" transition_struct "${chorus_idl_text}")
if(NOT transition_struct)
  message(FATAL_ERROR "idl/chorus.idl: no 'struct TransitionBatch { ... };' to derive the bounded type from")
endif()
string(REGEX REPLACE "sequence<([^>]+)>" "sequence<\\1, ${CHORUS_TRANSITION_SEQUENCE_BOUND}>" transition_struct
       "${transition_struct}")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/bounded/chorus_bounded.idl
     CONTENT "// Derived from idl/chorus.idl by common/dds/CMakeLists.txt: do not edit.\nmodule chorus {\nmodule wire {\nmodule bounded {\n@transition_struct@\n};\n};\n};\n"
     @ONLY)
chorus_idl_library(chorus_wire_bounded ${CMAKE_CURRENT_BINARY_DIR}/bounded/chorus_bounded.idl
                   "deriving the bounded TransitionBatch (data sharing) from idl/chorus.idl")

set(CHORUS_DDS_SOURCES
  src/bus.cpp
  src/convert.cpp
  src/wire_codec.cpp
  src/message_json.cpp
  src/raw_capture.cpp
  src/recorded_stream.cpp
)
add_library(chorus_dds STATIC ${CHORUS_DDS_SOURCES})
target_include_directories(chorus_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_dds PUBLIC chorus_core PRIVATE chorus_mcap chorus_wire chorus_wire_bounded chorus_warnings)
target_compile_definitions(chorus_dds PRIVATE CHORUS_TRANSITION_SEQUENCE_BOUND=${CHORUS_TRANSITION_SEQUENCE_BOUND})

# chorus_dds_observer: chorus-monitor's read-only view of a domain (discovery, the chorus
# topics as JSON, the Fast DDS statistics topics). The statistics struct types are generated
# from fastdds_statistics.idl (libfastrtps-dev ships their IDL but not their generated C++).
chorus_idl_library(chorus_monitor_statistics_types ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_statistics.idl
                   "generating the Fast DDS statistics types for chorus-monitor")
add_library(chorus_dds_observer STATIC src/observer.cpp src/wire_json.cpp)
target_include_directories(chorus_dds_observer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(chorus_dds_observer PUBLIC chorus_dds nlohmann_json::nlohmann_json
                                          PRIVATE chorus_monitor_statistics_types chorus_wire chorus_warnings
                                                  Threads::Threads)
