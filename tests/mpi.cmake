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

# One bed split over ranks (src/split): a settling bed stepped by 1, 2 and 3 ranks, compared
# bit for bit with one process (tests/test_split_mpi.c).
if(CRATER_WITH_MPI)
  add_executable(test_split_mpi ${CMAKE_CURRENT_SOURCE_DIR}/test_split_mpi.c)
  target_link_libraries(test_split_mpi PRIVATE crater_split crater_sim crater_engine m)
  target_include_directories(test_split_mpi PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(ranks 1 2 3)
    add_test(NAME test_split_mpi_${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${ranks} $<TARGET_FILE:test_split_mpi>)
    set_tests_properties(test_split_mpi_${ranks} PROPERTIES TIMEOUT 300 LABELS "mpi"
                         ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1")
  endforeach()
endif()

# crater bench under mpirun: the bench bed split over 2 and 3 ranks, the same bits as one
# process (the JSON line's bed_hash), and the split's report (tests/test_bench_mpi.py).
if(CRATER_WITH_MPI)
  add_test(NAME test_bench_mpi
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_mpi.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR}
                   ${MPIEXEC_EXECUTABLE})
  set_tests_properties(test_bench_mpi PROPERTIES TIMEOUT 300 LABELS "mpi")
endif()

# crater run under mpirun: two short blows on 4,000 grains on 1 and 2 ranks, the same files as
# one process byte for byte; rank 1 killed, --resume on 3 ranks to the same bytes; a blow with breakage on 2
# ranks, and killed on 2 with fragments in the bed, resumed on 3; the same with multi-rate
# stepping (tests/test_run_mpi.py).
if(CRATER_WITH_MPI)
  add_test(NAME test_run_mpi
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_run_mpi.py $<TARGET_FILE:crater> ${CMAKE_SOURCE_DIR}
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_run_mpi PROPERTIES TIMEOUT 1800 LABELS "mpi")
endif()
