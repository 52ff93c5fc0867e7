crater_c_test(test_engine_contacts LIBS crater_engine TIMEOUT 300)
crater_c_test(test_engine_bed LIBS crater_engine TIMEOUT 300)
crater_c_test(test_hammer LIBS crater_engine TIMEOUT 300)
crater_c_test(test_engine_rolling LIBS crater_engine TIMEOUT 120)
crater_c_test(test_engine_conservation LIBS crater_engine TIMEOUT 300)
crater_c_test(test_engine_guard LIBS crater_engine TIMEOUT 120)
# crater bench: the shipped bed is current and settled, memory is reported
add_test(NAME test_bench_cli COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_cli.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_bench_cli PROPERTIES TIMEOUT 300)
