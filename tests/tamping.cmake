# Timeouts allow for a shared, loaded 2-core machine (alone these take 1-4 min).
foreach(t test_tamping_physics test_tamping_determinism)
  add_test(NAME ${t} COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/${t}.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
  set_tests_properties(${t} PROPERTIES TIMEOUT 1500)
endforeach()
crater_c_test(test_sim_profiles LIBS crater_sim crater_engine)
add_test(NAME test_run_guard COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_run_guard.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_run_guard PROPERTIES TIMEOUT 300)
# the strike's slow-motion output steps: more snapshots during each impact, the same physics
add_test(NAME test_impact_outputs COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_impact_outputs.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_impact_outputs PROPERTIES TIMEOUT 900)
