# crater render: two tiny runs, then --step, --all, the errors and --help; needs
# the renderer (OSMesa) and ffprobe.
if(TARGET crater_render)
  find_program(PYTHON3 python3 REQUIRED)
  add_test(NAME test_render_cmd
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_render_cmd.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
  set_tests_properties(test_render_cmd PROPERTIES TIMEOUT 300 LABELS render
                       ENVIRONMENT "CRATER_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/render_cmd")
  add_test(NAME test_readme_render
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_readme_render.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
  set_tests_properties(test_readme_render PROPERTIES TIMEOUT 300 LABELS render
                       ENVIRONMENT "CRATER_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/readme_render")
endif()
