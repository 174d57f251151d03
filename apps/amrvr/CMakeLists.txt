find_package(CLI11 REQUIRED)
file(GLOB amrvr_app_sources CONFIGURE_DEPENDS *.cpp)
add_executable(amrvr ${amrvr_app_sources})
target_link_libraries(amrvr PRIVATE amrvr::engine amrvr::cluster amrvr::web CLI11::CLI11 amrvr::warnings)
# The version is written once, in project(); --version prints it.
target_compile_definitions(amrvr PRIVATE AMRVR_VERSION="${PROJECT_VERSION}")
if(AMRVR_WITH_VULKAN)
  target_link_libraries(amrvr PRIVATE amrvr::vk)
endif()
# The one binary of the project lives at build/amrvr.
set_target_properties(amrvr PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
