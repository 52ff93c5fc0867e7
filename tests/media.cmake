# Tests of the media module (src/media): PNG, imgdiff (library and CLI), MP4 movies, VTK.
# (each guarded so that a half-written test never breaks another module's configure)
foreach(t png imgdiff movie vtk)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_media_${t}.c)
    crater_c_test(test_media_${t} LIBS crater_media TIMEOUT 120)
  endif()
endforeach()
if(TARGET test_media_movie)
  # 77: ffprobe is not installed, so the movie cannot be checked
  set_tests_properties(test_media_movie PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The .vtp files are checked a second time by a reader that shares no code with crater's:
# tests/vtk_check.py (Python standard library only) decodes the files test_media_vtk leaves
# behind and compares them with the expectations it writes beside them.
find_package(Python3 COMPONENTS Interpreter)
if(TARGET test_media_vtk AND Python3_Interpreter_FOUND)
  set_tests_properties(test_media_vtk PROPERTIES FIXTURES_SETUP media_vtk_files)
  add_test(NAME test_media_vtk_python
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vtk_check.py
                   --pvd vtk.pvd vtk_pvd.expected vtk_5000 vtk_4096 vtk_0
                   vtk_ovito_5000 vtk_ovito_1 vtk_ovito_0)
  set_tests_properties(test_media_vtk_python PROPERTIES
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       FIXTURES_REQUIRED media_vtk_files)
endif()

# Optional third reader: VTK itself (what ParaView is built on), when an interpreter here has
# the vtk module (Debian's python3-vtk9 installs it for /usr/bin/python3).
if(TARGET test_media_vtk)
  set(media_vtk_python "")
  foreach(py ${Python3_EXECUTABLE} /usr/bin/python3)
    if(NOT media_vtk_python AND EXISTS ${py})
      execute_process(COMMAND ${py} -c "import vtk" RESULT_VARIABLE no_vtk OUTPUT_QUIET ERROR_QUIET)
      if(no_vtk EQUAL 0)
        set(media_vtk_python ${py})
      endif()
    endif()
  endforeach()
  if(media_vtk_python)
    add_test(NAME test_media_vtk_reader
             COMMAND ${media_vtk_python} ${CMAKE_CURRENT_SOURCE_DIR}/vtk_reader_check.py
                     vtk_5000 vtk_4096 vtk_0 vtk_ovito_5000 vtk_ovito_1 vtk_ovito_0 geometry)
    set_tests_properties(test_media_vtk_reader PROPERTIES
                         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                         FIXTURES_REQUIRED media_vtk_files SKIP_RETURN_CODE 77)
  endif()
endif()
