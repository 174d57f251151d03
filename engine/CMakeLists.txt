# amrvr::engine — everything that needs no GPU: AMR model, I/O, generators, kd-tree, CPU renderer.
# amrvr::vk     — the Vulkan renderer on top of it (only with AMRVR_WITH_VULKAN).
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED) # libjpeg-turbo (Debian libjpeg62-turbo-dev): remote frames
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C) # the C API: Chombo files (io/chombo), through io/hdf5
find_package(glm REQUIRED) # header-only; amr::Vec3d and render::Mat4 are its dvec3 and dmat4

file(GLOB engine_sources CONFIGURE_DEPENDS
  core/*.cpp amr/*.cpp io/*.cpp io/*/*.cpp gen/*.cpp spatial/*.cpp render/*.cpp view/*.cpp)
add_library(amrvr_engine STATIC ${engine_sources})
add_library(amrvr::engine ALIAS amrvr_engine)
target_include_directories(amrvr_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(amrvr_engine
  PUBLIC nlohmann_json::nlohmann_json glm::glm Threads::Threads amrvr::sanitizers
  PRIVATE PNG::PNG JPEG::JPEG HDF5::HDF5 amrvr::warnings)

if(AMRVR_WITH_VULKAN)
  find_package(Vulkan REQUIRED)
  file(GLOB vk_sources CONFIGURE_DEPENDS vk/*.cpp)
  add_library(amrvr_vk STATIC ${vk_sources})
  add_library(amrvr::vk ALIAS amrvr_vk)
  target_include_directories(amrvr_vk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  # Headers only: Vulkan-Hpp's raii::Context dlopen()s libvulkan.so.1 at run time, so a machine
  # without a Vulkan loader still runs every non-GPU subcommand and gets a clear "no Vulkan device"
  # error from the GPU ones instead of a dynamic-linker failure at start-up.
  target_link_libraries(amrvr_vk PUBLIC amrvr::engine Vulkan::Headers ${CMAKE_DL_LIBS}
                                 PRIVATE amrvr::shaders amrvr::warnings)
  # The viewer's window and swapchain (vk/window.cpp) use GLFW (Debian libglfw3-dev).
  find_package(glfw3 3.3 REQUIRED)
  target_link_libraries(amrvr_vk PRIVATE glfw)
  # Plain (non-raii) Vulkan-Hpp calls such as ::vk::CommandBuffer::dispatch go through a dynamic
  # dispatcher that Context fills from the dlopen()ed loader; every TU must agree on it.
  target_compile_definitions(amrvr_vk PUBLIC VULKAN_HPP_DISPATCH_LOADER_DYNAMIC=1)
  target_compile_definitions(amrvr_engine PUBLIC AMRVR_WITH_VULKAN=1)
endif()
