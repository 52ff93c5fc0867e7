cmake_minimum_required(VERSION 3.20)
project(crater VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CRATER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CRATER_NATIVE "Tune for the build machine's CPU (-march=native)" OFF)

# -ffp-contract=off: results must not depend on whether the compiler fuses multiply-adds.
# -fno-math-errno: sqrt becomes the one instruction, without a test and a call kept for errno
# (nothing reads errno after maths; the results are the same bits).
add_compile_options(-Wall -Wextra -pedantic -ffp-contract=off -fno-math-errno)
set(CMAKE_C_FLAGS_RELEASE "-O2 -g")
if(CRATER_NATIVE)
  add_compile_options(-march=native)
endif()
option(CRATER_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang: CC=clang-14)" OFF)
if(CRATER_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CRATER_FUZZ needs clang (configure a separate build folder with CC=clang-14)")
  endif()
  # every library is instrumented for coverage and checked by ASan and UBSan; CRATER_FUZZING
  # turns off the scene loader's watchdog, so that libFuzzer reports a hang itself
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -DCRATER_FUZZING)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CRATER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
pkg_check_modules(FYAML REQUIRED IMPORTED_TARGET libfyaml)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(AV REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL IMPORTED_TARGET egl)
# crater view's HTTP server (package libmicrohttpd-dev)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
# plots of `crater study` (packages libplplot-dev and plplot-driver-cairo)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
# summary.json (written by sim, read by study) and the viewer's JSON: json-c (libjson-c-dev)
pkg_check_modules(JSONC REQUIRED IMPORTED_TARGET json-c)

# Studies over MPI (`mpirun -np N crater study ...`, src/study/ranks.c): OpenMPI from Debian
# (openmpi-bin, libopenmpi-dev). AUTO builds it when CMake finds MPI, ON requires it, OFF
# leaves it out; without it `crater study` runs on one host and refuses to start under mpirun.
set(CRATER_MPI AUTO CACHE STRING "Studies over MPI: AUTO (when MPI is found), ON (required) or OFF")
set_property(CACHE CRATER_MPI PROPERTY STRINGS AUTO ON OFF)
string(TOUPPER "${CRATER_MPI}" crater_mpi_choice)
if(crater_mpi_choice STREQUAL "AUTO")
  find_package(MPI COMPONENTS C)
elseif(crater_mpi_choice MATCHES "^(ON|YES|TRUE|Y|1)$")
  find_package(MPI REQUIRED COMPONENTS C)
elseif(NOT crater_mpi_choice MATCHES "^(OFF|NO|FALSE|N|0)$")
  message(FATAL_ERROR "CRATER_MPI=${CRATER_MPI}: give AUTO, ON or OFF")
endif()
if(MPI_C_FOUND AND NOT crater_mpi_choice MATCHES "^(OFF|NO|FALSE|N|0)$")
  set(CRATER_WITH_MPI ON)
  message(STATUS "crater: studies over MPI: on (CRATER_MPI=${CRATER_MPI}; MPI ${MPI_C_VERSION}, ${MPI_C_LIBRARIES}; "
                 "tests launch with ${MPIEXEC_EXECUTABLE})")
elseif(crater_mpi_choice STREQUAL "AUTO")
  set(CRATER_WITH_MPI OFF)
  message(STATUS "crater: studies over MPI: off (CRATER_MPI=AUTO found no MPI; install libopenmpi-dev, or say -DCRATER_MPI=OFF)")
else()
  set(CRATER_WITH_MPI OFF)
  set(CRATER_MPI_SWITCHED_OFF ON)
  message(STATUS "crater: studies over MPI: off (CRATER_MPI=${CRATER_MPI})")
endif()

# Where the shaders are found: the source tree for a build-tree binary, and the installed
# data directory for an installed one (src/render looks at both, plus $CRATER_SHADER_DIR).
include(GNUInstallDirs)
set(CRATER_SHADER_SOURCE_DIR "${CMAKE_SOURCE_DIR}/shaders")
set(CRATER_SHADER_INSTALL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/crater/shaders")

add_subdirectory(src)

enable_testing()
add_subdirectory(tests)
if(CRATER_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

install(DIRECTORY shaders/ DESTINATION ${CMAKE_INSTALL_DATADIR}/crater/shaders)
