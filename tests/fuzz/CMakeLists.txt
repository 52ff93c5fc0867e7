# libFuzzer targets (option CRATER_FUZZ, clang only; see docs/reliability.md): the scene
# loader and --set, the packing reader, the VTP reader, the state-file reader and the
# viewer's request parsing. Each takes a seed corpus from corpus/<name>/.
foreach(t scene set packing vtp state view)
  add_executable(fuzz_${t} fuzz_${t}.c)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_SOURCE_DIR}/src)
endforeach()
target_link_libraries(fuzz_scene PRIVATE crater_scene)
target_link_libraries(fuzz_set PRIVATE crater_scene)
target_link_libraries(fuzz_packing PRIVATE crater_scene)
target_link_libraries(fuzz_vtp PRIVATE crater_media)
target_link_libraries(fuzz_state PRIVATE crater_sim crater_engine)
if(TARGET crater_view)
  target_link_libraries(fuzz_view PRIVATE crater_view)
  target_include_directories(fuzz_view PRIVATE ${CMAKE_BINARY_DIR}/src)
endif()
