crater_c_test(test_breakage LIBS crater_sim crater_engine TIMEOUT 300)
add_test(NAME test_breakage_determinism
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_tamping_determinism.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR} breakage)
set_tests_properties(test_breakage_determinism PROPERTIES TIMEOUT 1500)
add_test(NAME test_breakage_local
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_breakage_local.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_breakage_local PROPERTIES TIMEOUT 1500)
add_test(NAME test_breakage_local_multirate
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_breakage_local.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR} 3)
set_tests_properties(test_breakage_local_multirate PROPERTIES TIMEOUT 1500)
add_test(NAME test_multirate_determinism
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_tamping_determinism.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR} multirate)
set_tests_properties(test_multirate_determinism PROPERTIES TIMEOUT 1500)
