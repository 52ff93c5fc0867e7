# Every module keeps its tests in tests/<module>.cmake; crater_c_test() builds one C test
# program (tests/NAME.c) and registers it with ctest.
set(CRATER_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR})
find_program(PYTHON3 python3 REQUIRED)
function(crater_c_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.c)
  target_link_libraries(${name} PRIVATE ${T_LIBS} m)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CRATER_TEST_DATA="${CRATER_TEST_DATA}"
                             CRATER_BINARY="$<TARGET_FILE:crater>")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
  add_dependencies(${name} crater)
endfunction()

file(GLOB module_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${module_tests})
  include(${f})
endforeach()

# The registered tests are exactly those of tests/expected_tests.txt, but for the MPI test
# when MPI was switched off on purpose (CRATER_MPI=OFF; AUTO finding none is a missing
# dependency, which the list reports).
set(excused "")
if(CRATER_MPI_SWITCHED_OFF)
  set(excused test_study_mpi test_split_mpi_1 test_split_mpi_2 test_split_mpi_3 test_bench_mpi test_run_mpi)
endif()
add_test(NAME test_expected_list
         COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND} -DBUILD=${CMAKE_BINARY_DIR}
                 -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/expected_tests.txt "-DEXCUSED=${excused}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expected_tests.cmake)
