crater_c_test(test_util LIBS crater_util)
