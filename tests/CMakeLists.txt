find_package(doctest REQUIRED)
include(doctest)

# doctest's main and the temporary-directory helper, compiled once for every test binary.
add_library(amrvr_test_support OBJECT main.cpp support/temp_dir.cpp)
target_link_libraries(amrvr_test_support PRIVATE amrvr::engine doctest::doctest amrvr::warnings)
target_include_directories(amrvr_test_support PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# amrvr_add_test(<name> LABEL <label> SOURCES ...): one executable with doctest's main, one CTest
# entry per test case, labelled so `ctest -L unit` runs what needs no GPU.
function(amrvr_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  # doctest_discover_tests splits test names at ';' (CMake's list separator): such a case turns
  # into CTest entries that run nothing and pass. Refuse it here.
  foreach(src IN LISTS T_SOURCES)
    file(STRINGS ${src} bad REGEX "TEST_CASE[A-Z_]*\\([^\"]*\"[^\"]*;")
    if(bad)
      message(FATAL_ERROR "${src}: a TEST_CASE name contains ';', which CTest cannot run: ${bad}")
    endif()
  endforeach()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE amrvr_test_support amrvr::engine doctest::doctest
                                        amrvr::warnings ${T_LIBS})
  target_compile_definitions(${name} PRIVATE
    AMRVR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    AMRVR_BINARY="$<TARGET_FILE:amrvr>"
    AMRVR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AMRVR_VERSION="${PROJECT_VERSION}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${name} amrvr)
  doctest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT 600)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS unit/*.cpp)
amrvr_add_test(amrvr_unit_tests LABEL unit SOURCES ${unit_sources})

if(AMRVR_WITH_VULKAN)
  file(GLOB gpu_sources CONFIGURE_DEPENDS gpu/*.cpp)
  amrvr_add_test(amrvr_gpu_tests LABEL gpu SOURCES ${gpu_sources}
                 LIBS amrvr::vk amrvr::shaders)
endif()

file(GLOB cluster_sources CONFIGURE_DEPENDS cluster/*.cpp)
amrvr_add_test(amrvr_cluster_tests LABEL cluster SOURCES ${cluster_sources}
               LIBS amrvr::cluster)

# The browser client (issue 19): its rules without sockets, then the page in headless Chromium
# (tests/web/browser_test.py through python3-selenium) against `amrvr serve` and a coordinator.
file(GLOB web_sources CONFIGURE_DEPENDS web/*.cpp)
amrvr_add_test(amrvr_web_tests LABEL unit SOURCES ${web_sources} LIBS amrvr::web)
# Each case starts its own server and headless Chromium (a few seconds each on 2 cores).
find_program(AMRVR_CHROMEDRIVER chromedriver PATHS /usr/bin)
if(AMRVR_CHROMEDRIVER)
  set(browser_cases orbit two_browsers token reconnect bad_messages tls)
  if(AMRVR_WITH_VULKAN)
    list(APPEND browser_cases coordinator) # the nodes draw with the Vulkan slicer (lavapipe)
  endif()
  foreach(c IN LISTS browser_cases)
    add_test(NAME "web browser: ${c}"
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/web/browser_test.py
                     $<TARGET_FILE:amrvr> ${c})
    set_tests_properties("web browser: ${c}" PROPERTIES LABELS browser TIMEOUT 300)
  endforeach()
endif()
