# crater view tests. test_view_fixture writes a synthetic run directory (the demo bed of
# src/render at a few steps) so the tests do not depend on the engine.
add_executable(test_view_fixture ${CMAKE_CURRENT_SOURCE_DIR}/test_view_fixture.c)
target_link_libraries(test_view_fixture PRIVATE crater_render crater_media crater_util m)
target_include_directories(test_view_fixture PRIVATE ${CMAKE_SOURCE_DIR}/src)
