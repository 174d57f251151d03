cmake_minimum_required(VERSION 3.25)
project(amrvr VERSION 0.1.0 LANGUAGES C CXX) # C: CMake's FindHDF5 probes the C API with it

option(AMRVR_BUILD_TESTS "Build the doctest suite" ON)
option(AMRVR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AMRVR_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(AMRVR_WITH_VULKAN "Build the Vulkan renderer and GPU tests" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AmrvrOptions)
include(AmrvrShaders)

add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(cluster)
add_subdirectory(web)
add_subdirectory(apps)
if(AMRVR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AMRVR_FUZZ)
  add_subdirectory(fuzz)
endif()
