# amrvr::web — the browser thin client (issue 19): the page (web/page/, plain HTML/CSS/JS embedded
# at build time), the rules of a client's view (client_view, access: pure, unit-tested) and the
# HTTP/WebSocket server on Boost.Beast (Debian libboost-dev, header-only) with OpenSSL for TLS.
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)

set(page_files index.html viewer.js viewer.css)
set(page_deps "")
foreach(f IN LISTS page_files)
  list(APPEND page_deps ${CMAKE_CURRENT_SOURCE_DIR}/page/${f})
endforeach()
set(page_cpp ${CMAKE_CURRENT_BINARY_DIR}/page_data.cpp)
# The list travels comma-separated: a ';' would split the command line.
string(REPLACE ";" "," page_list "${page_files}")
add_custom_command(
  OUTPUT ${page_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${page_cpp} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/page
          -DFILES=${page_list} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${page_deps} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "Embedding the web page" VERBATIM)

file(GLOB web_sources CONFIGURE_DEPENDS *.cpp)
add_library(amrvr_web STATIC ${web_sources} ${page_cpp})
add_library(amrvr::web ALIAS amrvr_web)
target_include_directories(amrvr_web PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(amrvr_web PUBLIC amrvr::engine amrvr::cluster
                      PRIVATE Boost::headers OpenSSL::SSL OpenSSL::Crypto amrvr::warnings)
