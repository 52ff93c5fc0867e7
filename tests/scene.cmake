# Scene module: key table, YAML loading, overrides, validation, writers, CSV packings and
# the `crater check` command.
crater_c_test(test_scene LIBS crater_scene)
crater_c_test(test_scene_errors LIBS crater_scene)
crater_c_test(test_scene_packing LIBS crater_scene)
crater_c_test(test_scene_check_cli LIBS crater_scene)
