# Language level, warnings and sanitizers as INTERFACE targets every amrvr target links.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Unity builds (batches of 8 sources per compiler run): the heavy header-only libraries (CLI11 2.1,
# whose App members every subcommand's source compiles again, Vulkan-Hpp, nlohmann/json, doctest)
# are then compiled once a batch, not once a file: a clean build takes less than half the time (the
# README's Tests section has the figures). OFF for one compiler run per source
# (faster rebuilds of one file; shows a source that leans on another's includes).
option(AMRVR_UNITY_BUILD "Compile sources in batches (unity build)" ON)
set(CMAKE_UNITY_BUILD ${AMRVR_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

add_library(amrvr_warnings INTERFACE)
add_library(amrvr::warnings ALIAS amrvr_warnings)
target_compile_options(amrvr_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wdouble-promotion -Wimplicit-fallthrough)

add_library(amrvr_sanitizers INTERFACE)
add_library(amrvr::sanitizers ALIAS amrvr_sanitizers)
if(AMRVR_SANITIZE)
  target_compile_options(amrvr_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(amrvr_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

# One helper for every test source: links the engine and doctest's main.
function(amrvr_add_test_sources)
  target_sources(amrvr_tests PRIVATE ${ARGN})
endfunction()
