# crater view tests. test_view_fixture writes a synthetic run directory (the demo bed of
# src/render at a few steps) so the tests do not depend on the engine.
if(NOT TARGET crater_view)
  return()
endif()
add_executable(test_view_fixture ${CMAKE_CURRENT_SOURCE_DIR}/test_view_fixture.c)
target_link_libraries(test_view_fixture PRIVATE crater_render crater_media crater_util m)
target_include_directories(test_view_fixture PRIVATE ${CMAKE_SOURCE_DIR}/src)

# the HTTP API against malformed, oversized and hostile requests (Python standard library)
find_program(CRATER_PYTHON3 python3)
if(CRATER_PYTHON3)
  add_test(NAME test_view_api
           COMMAND ${CRATER_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_api.py $<TARGET_FILE:crater>
                   $<TARGET_FILE:test_view_fixture> ${CMAKE_CURRENT_BINARY_DIR}/view_api)
  set_tests_properties(test_view_api PROPERTIES TIMEOUT 180 LABELS view)
endif()

# the page in a real browser: Node + playwright-core (tests/view/node_modules, `npm ci` there)
# driving /usr/bin/chromium; skipped (77) when either is missing. The golden screenshot is
# tests/view/golden.png: see tests/view/README.md to regenerate it.
# The run it shows is written at build time (a fixture, not a test of its own), again whenever
# the fixture tool changes.
set(view_browser_stamp ${CMAKE_CURRENT_BINARY_DIR}/view_browser/run.stamp)
add_custom_command(OUTPUT ${view_browser_stamp}
                   COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/view_browser/run
                   COMMAND test_view_fixture ${CMAKE_CURRENT_BINARY_DIR}/view_browser/run --steps 3 --count 1500
                   COMMAND ${CMAKE_COMMAND} -E touch ${view_browser_stamp}
                   DEPENDS test_view_fixture
                   COMMENT "Writing the viewer's browser-test run")
add_custom_target(view_browser_run ALL DEPENDS ${view_browser_stamp})
find_program(CRATER_NODE node)
if(CRATER_NODE)
  add_test(NAME test_view_browser
           COMMAND ${CRATER_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.js $<TARGET_FILE:crater>
                   ${CMAKE_CURRENT_BINARY_DIR}/view_browser/run ${CMAKE_CURRENT_SOURCE_DIR}/view/golden.png
                   ${CMAKE_CURRENT_BINARY_DIR}/view_browser/out $<TARGET_FILE:test_view_fixture>)
else()
  add_test(NAME test_view_browser COMMAND sh -c "echo 'SKIP: node not found'; exit 77")
endif()
# RUN_SERIAL: alone it takes ~11 s; beside the simulation tests on 2 cores the page once waited
# over 60 s for the frame after a drag (an open problem of the viewer under load, reported)
set_tests_properties(test_view_browser PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT 240 LABELS view RUN_SERIAL TRUE)
add_dependencies(test_view_fixture crater)

# picking on a hand-made snapshot (no GL context)
crater_c_test(test_view_pick LIBS crater_view LABELS view)
