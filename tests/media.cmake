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
