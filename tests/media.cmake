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

# Third reader: VTK itself (what ParaView is built on), through Debian's python3-vtk9 (which
# installs the vtk module for /usr/bin/python3; .ci/install-deps installs it). Always
# registered: without the module the check exits 77, which ctest shows as skipped and
# .ci/run counts as a failure.
if(TARGET test_media_vtk)
  set(media_vtk_python ${Python3_EXECUTABLE})
  if(EXISTS /usr/bin/python3)
    set(media_vtk_python /usr/bin/python3)
  endif()
  add_test(NAME test_media_vtk_reader
           COMMAND ${media_vtk_python} ${CMAKE_CURRENT_SOURCE_DIR}/vtk_reader_check.py
                   vtk_5000 vtk_4096 vtk_0 vtk_ovito_5000 vtk_ovito_1 vtk_ovito_0 vtk_pieces geometry
                   contact_pieces)
  set_tests_properties(test_media_vtk_reader PROPERTIES
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       FIXTURES_REQUIRED media_vtk_files SKIP_RETURN_CODE 77)
endif()

# The contact network files of a run, read by VTK, on a column of grains whose contact forces
# are the weights above them (python3-vtk9; exits 77, skipped, without it).
set(contacts_vtk_python ${PYTHON3})
if(EXISTS /usr/bin/python3)
  set(contacts_vtk_python /usr/bin/python3)
endif()
add_test(NAME test_contacts_vtk
         COMMAND ${contacts_vtk_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_contacts_vtk.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_contacts_vtk PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
