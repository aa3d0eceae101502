cmake_minimum_required(VERSION 3.25)
project(wingbeat VERSION 0.1.0 LANGUAGES C
        DESCRIPTION "Quasi-steady flapping-wing aerodynamics with analytic derivatives")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Off for users (a newer compiler's new warning must not break their build);
# on in CI (.ci/run) and for developers.
option(WB_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(WB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WB_BUILD_TESTS "Build the cmocka test suite" ON)
option(BUILD_SHARED_LIBS "Build libwingbeat as a shared library" ON)
option(WB_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(WB_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
# libwingbeat_optimize (optimize/) and everything on it: `wingbeat optimize`,
# the problems library, their tests and bench_optimize. OFF builds the core
# library, the CLI without `optimize`, and the tests and benchmarks that do
# not need it, and needs neither NLopt nor Ipopt.
option(WB_BUILD_OPTIMIZE "Build libwingbeat_optimize (needs NLopt and Ipopt)" ON)
# Optional dependencies: each is used when found and its switch is ON; with the
# switch OFF the build behaves as on a machine without the package (CI builds
# once that way, .ci/run).
option(WB_WITH_GSL "Use GSL (libgsl-dev) when found: bench_fit's peer" ON)
# The Python package (python/): built when Python 3's development files and
# NumPy are found (Debian python3-dev, python3-numpy).
option(WB_WITH_PYTHON "Build the Python package when Python 3 and NumPy are found" ON)
# Open MPI (libopenmpi-dev, openmpi-bin) for `wingbeat sweep` and
# `wingbeat optimize --starts` across processes under mpirun, and their tests.
option(WB_WITH_MPI "Use MPI (libopenmpi-dev) when found: sweeps and multistarts under mpirun" ON)

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)
include(cmake/Install.cmake)

set(WB_C_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes
    -Wmissing-prototypes -Wwrite-strings)
if(WB_WARNINGS_AS_ERRORS)
  list(APPEND WB_C_WARNINGS -Werror)
endif()
add_library(wb_build_flags INTERFACE)
target_compile_options(wb_build_flags INTERFACE ${WB_C_WARNINGS})
# No code reads errno after a math function (base/, io/ read it after I/O and
# strtod only): without it sqrt is the one instruction, with no call on the
# negative branch, and the results are the same bits (IEEE sqrt is exact)
target_compile_options(wb_build_flags INTERFACE -fno-math-errno)
# the library's headers use POSIX functions (fdopen, mkstemp, strdup, getrusage)
target_compile_definitions(wb_build_flags INTERFACE _XOPEN_SOURCE=700)
if(WB_SANITIZE)
  # float-cast-overflow (a double out of an integer type's range, converted)
  # is part of clang's `undefined`, not of gcc's
  target_compile_options(wb_build_flags INTERFACE
    -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(wb_build_flags INTERFACE -fsanitize=address,undefined,float-cast-overflow)
endif()
if(WB_BUILD_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "WB_BUILD_FUZZ=ON needs clang (libFuzzer); this compiler is "
            "${CMAKE_C_COMPILER_ID}. Configure a separate build directory with "
            "-DCMAKE_C_COMPILER=clang (Debian packages clang and libclang-rt-14-dev), "
            "as .ci/fuzz does.")
  endif()
  # Everything built here carries libFuzzer's coverage instrumentation and
  # the sanitizers the fuzz targets link with, so that a finding inside the
  # library is caught where it happens.
  target_compile_options(wb_build_flags INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(wb_build_flags INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(lib)
add_subdirectory(cli)
if(WB_BUILD_OPTIMIZE)
  add_subdirectory(optimize)
endif()

if(WB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(WB_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(WB_BUILD_TESTS)
  add_subdirectory(examples)
endif()
if(WB_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(WB_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()
