crater_c_test(test_engine_contacts LIBS crater_engine TIMEOUT 300)
crater_c_test(test_engine_bed LIBS crater_engine TIMEOUT 300)
crater_c_test(test_hammer LIBS crater_engine TIMEOUT 300)
crater_c_test(test_engine_rolling LIBS crater_engine TIMEOUT 120)
