# Studies over MPI (src/study/ranks.c), in a build with MPI only (CRATER_MPI; with
# CRATER_MPI=OFF test_expected_list excuses the test's absence). The tiny study of
# tests/scenes/study-mpi.yaml under mpirun -np 2 and -np 3, compared byte for byte with the
# same study on one host, then a rank killed mid-study and the same command again
# (about 30 s of CPU, five studies of three runs).
if(CRATER_WITH_MPI)
  add_test(NAME test_study_mpi
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_study_mpi.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR}
                   ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_study_mpi PROPERTIES TIMEOUT 600 LABELS "study;mpi")
endif()
