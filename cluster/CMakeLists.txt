# amrvr::cluster — the cluster mode's protocol codec, compositor and ZeroMQ transport (issue 6).
# The codec and compositor are pure (no sockets) so they are unit-tested and fuzzed on their own.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_path(CPPZMQ_INCLUDE_DIR zmq.hpp REQUIRED)

file(GLOB cluster_sources CONFIGURE_DEPENDS *.cpp)
add_library(amrvr_cluster STATIC ${cluster_sources})
add_library(amrvr::cluster ALIAS amrvr_cluster)
target_include_directories(amrvr_cluster PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_include_directories(amrvr_cluster SYSTEM PUBLIC ${CPPZMQ_INCLUDE_DIR})
target_link_libraries(amrvr_cluster PUBLIC amrvr::engine PkgConfig::ZMQ PRIVATE amrvr::warnings)
if(AMRVR_WITH_VULKAN)
  # The render node's PartialRenderer (scene_renderer.cpp) draws with the Vulkan slicer.
  target_link_libraries(amrvr_cluster PUBLIC amrvr::vk)
endif()
