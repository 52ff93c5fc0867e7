# Each folder of src/ is one module and one static library, so a module builds and tests on
# its own; the crater executable (app/) links them all.
function(crater_module name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.c)
  add_library(crater_${name} STATIC ${sources})
  target_include_directories(crater_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
endfunction()

crater_module(util)
target_link_libraries(crater_util PUBLIC ${CMAKE_DL_LIBS} m)

crater_module(scene)
target_link_libraries(crater_scene PUBLIC crater_util PkgConfig::FYAML Threads::Threads)

crater_module(engine)
target_link_libraries(crater_engine PUBLIC crater_util OpenMP::OpenMP_C m)
# the vector loops' branches as selections of values both sides computed, which the compiler
# makes only when floating-point exceptions need not trap (no value changes; engine/simd.h)
set_source_files_properties(engine/contact_batch.c engine/integrate.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

crater_module(media)
target_link_libraries(crater_media PUBLIC crater_util PkgConfig::PNG PkgConfig::ZLIB PkgConfig::CAIRO)
# headers only: FFmpeg's libraries are dlopen'ed by the first movie (movie.c)
target_include_directories(crater_media PRIVATE ${AV_INCLUDE_DIRS})
target_compile_options(crater_media PRIVATE ${AV_CFLAGS_OTHER})

if(CRATER_WITH_MPI)
  # one bed split over MPI ranks (docs/design/one-bed-over-ranks.md)
  crater_module(split)
  target_link_libraries(crater_split PUBLIC crater_engine MPI::MPI_C)
endif()

crater_module(sim)
target_link_libraries(crater_sim PUBLIC crater_engine crater_media crater_scene crater_util PkgConfig::JSONC)
target_compile_definitions(crater_sim PRIVATE CRATER_VERSION_STRING="${PROJECT_VERSION}")
if(CRATER_WITH_MPI)
  # a run's bed split over the ranks under mpirun (sim/ranks.c is the only file that calls MPI)
  target_link_libraries(crater_sim PUBLIC crater_split)
  target_compile_definitions(crater_sim PRIVATE CRATER_HAVE_SPLIT=1)
endif()

crater_module(study)
target_link_libraries(crater_study PUBLIC crater_sim crater_scene crater_util PkgConfig::PLPLOT PkgConfig::JSONC m)
if(CRATER_WITH_MPI)
  # ranks.c is the only file that includes mpi.h; without MPI it says the study has one rank
  target_link_libraries(crater_study PUBLIC MPI::MPI_C)
  target_compile_definitions(crater_study PRIVATE CRATER_HAVE_MPI=1)
endif()

include(render/render.cmake OPTIONAL)
if(TARGET crater_render)
  include(view/view.cmake)
endif()

file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.c)
# the benchmark's settled bed, shipped inside the binary (app/bench_bed.c)
set(bench_bed_c ${CMAKE_CURRENT_BINARY_DIR}/bench_bed_data.c)
add_custom_command(OUTPUT ${bench_bed_c}
                   COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/app/bench_bed.bin -DOUT=${bench_bed_c}
                           -DNAME=crater_bench_bed -P ${CMAKE_CURRENT_SOURCE_DIR}/app/embed.cmake
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/bench_bed.bin ${CMAKE_CURRENT_SOURCE_DIR}/app/embed.cmake
                   COMMENT "Embedding the benchmark bed")
add_executable(crater ${app_sources} ${bench_bed_c})
target_link_libraries(crater PRIVATE crater_study crater_sim crater_engine crater_media crater_scene crater_util)
if(TARGET crater_render)
  target_link_libraries(crater PRIVATE crater_render)
  target_compile_definitions(crater PRIVATE CRATER_HAVE_RENDER=1)
endif()
if(TARGET crater_view)
  target_link_libraries(crater PRIVATE crater_view)
  target_compile_definitions(crater PRIVATE CRATER_HAVE_VIEW=1)
endif()
if(TARGET crater_split)
  # crater bench under mpirun steps one bed split over the ranks
  target_link_libraries(crater PRIVATE crater_split)
  target_compile_definitions(crater PRIVATE CRATER_HAVE_SPLIT=1)
endif()
target_compile_definitions(crater PRIVATE CRATER_VERSION="${PROJECT_VERSION}")
install(TARGETS crater)
