# The renderer module (included from src/CMakeLists.txt). No GL library is linked: the OSMesa
# and EGL backends open libOSMesa and libEGL at run time, and every GL entry point is resolved
# through the active backend into a function table (see gl_api.h), so libGL/libOpenGL never
# meet OSMesa in one binary, and a command that draws nothing does not load LLVM.
file(GLOB crater_render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.c)
add_library(crater_render STATIC ${crater_render_sources})
target_include_directories(crater_render PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(crater_render PUBLIC crater_media crater_util PkgConfig::CAIRO
                      ${CMAKE_DL_LIBS} m)
target_include_directories(crater_render PRIVATE ${OSMESA_INCLUDE_DIRS}) # headers only: libOSMesa is dlopen'ed
target_compile_definitions(crater_render PRIVATE
                           CRATER_SHADER_SOURCE_DIR="${CRATER_SHADER_SOURCE_DIR}"
                           CRATER_SHADER_INSTALL_DIR="${CRATER_SHADER_INSTALL_DIR}")
if(EGL_FOUND)
  # headers only: libEGL is dlopen'ed
  target_compile_definitions(crater_render PRIVATE CRATER_HAVE_EGL=1)
  target_include_directories(crater_render PRIVATE ${EGL_INCLUDE_DIRS})
endif()

# ms/frame of the renderer on a synthetic bed (not a test: timings are noisy on shared cores)
add_executable(crater_render_bench ${CMAKE_CURRENT_SOURCE_DIR}/render/tools/render_bench.c)
target_link_libraries(crater_render_bench PRIVATE crater_render)
