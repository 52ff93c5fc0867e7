crater_c_test(test_engine_contacts LIBS crater_engine TIMEOUT 300)
