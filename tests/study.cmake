# Study module (src/study): the figures and fits on synthetic tables (C), and the reduced
# study of scenes/study-ci.yaml end to end through the crater binary (Python, ~1 min on 2
# cores): interrupted, resumed, gathered, checked, re-run without writing anything.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_study_plots.c)
  crater_c_test(test_study_plots LIBS crater_study TIMEOUT 120 LABELS study)
endif()
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME test_study
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_study.py $<TARGET_FILE:crater>
                   ${CMAKE_SOURCE_DIR}/scenes ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_study PROPERTIES TIMEOUT 300 LABELS study)
endif()
if(Python3_Interpreter_FOUND)
  # the table scripts behind docs/paper-study.md's tables, on run folders written by hand
  add_test(NAME test_tools_tables
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_tools_tables.py ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_tools_tables PROPERTIES TIMEOUT 60 LABELS study)
endif()
