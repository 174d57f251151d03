# amrvr::engine — everything that needs no GPU: AMR model, I/O, generators, kd-tree, CPU renderer.
# amrvr::vk     — the Vulkan renderer on top of it (only with AMRVR_WITH_VULKAN).
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB engine_sources CONFIGURE_DEPENDS
  core/*.cpp amr/*.cpp io/*.cpp gen/*.cpp spatial/*.cpp render/*.cpp)
add_library(amrvr_engine STATIC ${engine_sources})
add_library(amrvr::engine ALIAS amrvr_engine)
target_include_directories(amrvr_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(amrvr_engine
  PUBLIC nlohmann_json::nlohmann_json Threads::Threads amrvr::sanitizers
  PRIVATE PNG::PNG amrvr::warnings)

if(AMRVR_WITH_VULKAN)
  find_package(Vulkan REQUIRED)
  file(GLOB vk_sources CONFIGURE_DEPENDS vk/*.cpp)
  add_library(amrvr_vk STATIC ${vk_sources})
  add_library(amrvr::vk ALIAS amrvr_vk)
  target_include_directories(amrvr_vk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(amrvr_vk PUBLIC amrvr::engine Vulkan::Vulkan PRIVATE amrvr::shaders amrvr::warnings)
  target_compile_definitions(amrvr_engine PUBLIC AMRVR_WITH_VULKAN=1)
endif()
