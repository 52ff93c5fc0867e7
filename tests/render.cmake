# Renderer tests. The draw-list test needs no GL context; the others render with llvmpipe.
# Regenerate the golden images with: CRATER_UPDATE_GOLDEN=1 ctest -R render
crater_c_test(test_render_draw_list LIBS crater_render crater_scene)
crater_c_test(test_render_golden LIBS crater_render TIMEOUT 300 LABELS render)
crater_c_test(test_render_egl LIBS crater_render TIMEOUT 300 LABELS render)
set_tests_properties(test_render_egl PROPERTIES SKIP_RETURN_CODE 77)
