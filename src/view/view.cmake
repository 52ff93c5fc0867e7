# crater view (included from src/CMakeLists.txt): the HTTP server and its page. The page's
# files (page/) are embedded into the library as C arrays at build time, so an installed
# binary serves them without any file of its own.
find_package(Threads REQUIRED)
crater_module(view)
set(crater_view_page_files
    ${CMAKE_CURRENT_SOURCE_DIR}/view/page/index.html
    ${CMAKE_CURRENT_SOURCE_DIR}/view/page/app.js
    ${CMAKE_CURRENT_SOURCE_DIR}/view/page/style.css)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/view_page.c
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/view_page.c
          -DPAGE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/view/page -P ${CMAKE_CURRENT_SOURCE_DIR}/view/embed.cmake
  DEPENDS ${crater_view_page_files} ${CMAKE_CURRENT_SOURCE_DIR}/view/embed.cmake
  COMMENT "Embedding the crater view page" VERBATIM)
target_sources(crater_view PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/view_page.c)
target_link_libraries(crater_view PUBLIC crater_render crater_media crater_util PkgConfig::MHD PkgConfig::PNG PkgConfig::JSONC
                      Threads::Threads m)
