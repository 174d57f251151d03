# libFuzzer targets for the plotfile text parsers (configure with -DAMRVR_FUZZ=ON and clang++).
# The parser sources are compiled into each target with coverage instrumentation, rather than
# linked from amrvr::engine, so the fuzzer sees their branches.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AMRVR_FUZZ needs clang++ (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}")
endif()

set(amrvr_fuzz_parser_sources
  ${PROJECT_SOURCE_DIR}/engine/core/error.cpp
  ${PROJECT_SOURCE_DIR}/engine/amr/box.cpp
  ${PROJECT_SOURCE_DIR}/engine/io/text_reader.cpp
  ${PROJECT_SOURCE_DIR}/engine/io/fab.cpp
  ${PROJECT_SOURCE_DIR}/engine/io/plotfile_header.cpp
  ${PROJECT_SOURCE_DIR}/engine/io/plotfile_cell_h.cpp
  ${PROJECT_SOURCE_DIR}/engine/io/enzo/enzo_hierarchy.cpp)

foreach(name fuzz_header fuzz_cell_h fuzz_fab fuzz_protocol fuzz_remote_protocol
        fuzz_enzo_hierarchy)
  add_executable(${name} ${name}.cpp ${amrvr_fuzz_parser_sources})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/engine)
  target_compile_options(${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE amrvr::warnings)
endforeach()
# fuzz_protocol: the cluster wire codec (issue 6), on top of the common flags above.
target_sources(fuzz_protocol PRIVATE ${PROJECT_SOURCE_DIR}/cluster/protocol.cpp
               ${PROJECT_SOURCE_DIR}/cluster/partial_image.cpp)
target_include_directories(fuzz_protocol PRIVATE ${PROJECT_SOURCE_DIR})
# fuzz_remote_protocol: the remote viewer codec (issue 6, remote frames).
target_sources(fuzz_remote_protocol PRIVATE ${PROJECT_SOURCE_DIR}/cluster/remote_protocol.cpp
               ${PROJECT_SOURCE_DIR}/cluster/protocol.cpp)
target_include_directories(fuzz_remote_protocol PRIVATE ${PROJECT_SOURCE_DIR})
