# One cmocka executable per module: tests/test_<module>.c, registered with
# ctest. Shared helpers (assert_close, finite differences) in test_util.h.
file(GLOB WB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
# White-box tests: they test private internals of lib/ (test_vmath the SIMD
# array functions of numerics/vmath.h, test_frames the 3x3
# helpers of base/wb_math.h, test_kept_factor the triangular solve of
# discovery's preconditioner (discover/kept_factor.h), test_stretch_sum the
# order of the discovery gathers' sums (discover/stretch_sum.h), test_qsm the step
# kernels and point search of
# qsm/qsm_impl.h, test_record_memo what a record keeps (data/record_impl.h,
# qsm/wst_record.c), test_status the INI entries' fields of io/ini_file.h), so
# they alone see lib/src and link wingbeat_internal, the static library of the
# same objects (hidden visibility hides those functions in libwingbeat.so).
# Every other test uses the installed API only: the public headers and the
# sealed library.
set(WB_WHITE_BOX_TESTS test_frames test_kept_factor test_qsm test_record_memo test_status
    test_stretch_sum test_vmath)
foreach(src IN LISTS WB_TEST_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  # test_optimize and test_threads need the optimize/ library (skipped until it is built)
  if((name MATCHES "^test_(optimize|power|threads)$") AND NOT TARGET wingbeat_optimize)
    continue()
  endif()
  add_executable(${name} ${src})
  if(name IN_LIST WB_WHITE_BOX_TESTS)
    target_link_libraries(${name} PRIVATE wingbeat_internal)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
  else()
    target_link_libraries(${name} PRIVATE wingbeat)
  endif()
  target_link_libraries(${name} PRIVATE wb_build_flags PkgConfig::CMOCKA)
  if(name MATCHES "^test_(optimize|power)$")
    target_link_libraries(${name} PRIVATE wingbeat_optimize)
  endif()
  if(name STREQUAL "test_threads") # threads, and the seam on openblas_set_num_threads
    find_package(Threads REQUIRED)
    target_link_libraries(${name} PRIVATE wingbeat_optimize Threads::Threads
                          PkgConfig::OPENBLAS ${CMAKE_DL_LIBS})
  endif()
  if(name STREQUAL "test_fit") # the block path's ranks simulated by threads
    find_package(Threads REQUIRED)
    target_link_libraries(${name} PRIVATE Threads::Threads)
  endif()
  if(name STREQUAL "test_discover") # the direct LAPACKE solve of the ridge check
    target_link_libraries(${name} PRIVATE PkgConfig::LAPACKE)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    WB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WB_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
  # One OpenBLAS thread, the count `wingbeat fit` and `discover` choose (the
  # library leaves it to its caller: fit.h, discover.h blas_threads); for
  # test_threads also results independent of the load, and no reports from
  # OpenBLAS's uninstrumented pool under ThreadSanitizer (.ci/tsan).
  if(name MATCHES "^test_(fit|discover|threads)$")
    set_property(TEST ${name} APPEND PROPERTY ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  endif()
endforeach()

# The batch evaluator with the portable path forced from the environment.
add_test(NAME test_batch_portable COMMAND test_batch)
set_tests_properties(test_batch_portable PROPERTIES
                     ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout;WB_SIMD=off")

# The command line, end to end (usage errors, defaults, atomic output).
add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh
         $<TARGET_FILE:wingbeat_cli>)

# Without WB_BUILD_OPTIMIZE the tests of optimize (test_optimize,
# test_power, test_threads above, cli_optimize_test, cli_outputs_test) are not built,
# readme_examples skips the optimize examples, golden_hash the problems.
if(WB_BUILD_OPTIMIZE)
  set(WB_OPT_SCOPE "")
else()
  set(WB_OPT_SCOPE no-optimize)
endif()

if(WB_BUILD_OPTIMIZE)
# wingbeat optimize end to end: shipped problems by name, problem files,
# every output, usage errors and failures.
add_test(NAME cli_optimize_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_optimize_test.sh
         $<TARGET_FILE:wingbeat_cli> ${PROJECT_SOURCE_DIR})
# benchmarks/validation_table (the README's validation against observed
# hovering) on a small run: the hawkmoth, two laws, two power models.
add_test(NAME validation_table_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validation_table_test.sh
         $<TARGET_FILE:wingbeat_cli> ${PROJECT_SOURCE_DIR})
# benchmarks/e2e_table (the README's end-to-end evaluation on the synthetic
# truth) at its smallest size: discovery, export, fits and test scores.
add_test(NAME e2e_table_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e_table_test.sh
         $<TARGET_FILE:wingbeat_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_table_test PROPERTIES TIMEOUT 300) # about 25 s idle
# wingbeat sweep end to end: threads, kill and resume, failing points, bad
# sweep files.
add_test(NAME cli_sweep_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_sweep_test.sh
         $<TARGET_FILE:wingbeat_cli>)
endif()
# The sweep, the multistart (with the optimize library), discovery and
# reference forces under mpirun with 2 and 3 ranks, when built with MPI.
# Not under the sanitizers: Open MPI's own allocations would be reported as
# leaks.
if(WB_HAVE_MPI AND NOT WB_SANITIZE)
  add_test(NAME cli_mpi_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mpi_test.sh
           $<TARGET_FILE:wingbeat_cli> ${MPIEXEC_EXECUTABLE})
  # mpirun refuses root unless told (CI containers run as root), and its
  # shared-memory transport's single copy needs ptrace, which containers
  # often forbid (plain copies are as correct)
  set_tests_properties(cli_mpi_test PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")
endif()

# wingbeat discover end to end: outputs, usage errors, bad data files.
add_test(NAME cli_discover_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_discover_test.sh
         $<TARGET_FILE:wingbeat_cli>)

# All-or-nothing outputs, outputs only onto regular files, plausibility
# warnings, eval of optimize's kinematics, progress lines.
if(WB_BUILD_OPTIMIZE)
  add_test(NAME cli_outputs_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_outputs_test.sh
           $<TARGET_FILE:wingbeat_cli>)
else()
  # the CLI without optimize: absent from --help, "not built"
  add_test(NAME cli_no_optimize_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_no_optimize_test.sh
           $<TARGET_FILE:wingbeat_cli>)
endif()

# wingbeat dataset import-wabbit end to end on the shared housefly run
# (its part skipped when the data is absent), options and usage errors.
add_test(NAME cli_wabbit_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_wabbit_test.sh
         $<TARGET_FILE:wingbeat_cli>)

# wingbeat fit --plot's global force plot: layouts, its data (the terms'
# parts sum to the QSM force, the reference is the record's), rendering;
# on synthetic records and the shared WABBIT runs (skipped when absent).
add_test(NAME cli_fit_plot_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_fit_plot_test.sh
         $<TARGET_FILE:wingbeat_cli>)

# The library's layer folders: includes point down (tests/layering.sh).
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering.sh
         ${PROJECT_SOURCE_DIR}/lib "${WB_LIB_LAYERS}")

# The sealed libraries: each .so exports exactly the wb_ functions its public
# headers declare (tests/exported_symbols.sh; nothing to check in a static
# build).
if(BUILD_SHARED_LIBS)
  file(GLOB WB_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/include/wingbeat/*.h)
  add_test(NAME exported_symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exported_symbols.sh
           $<TARGET_FILE:wingbeat> ${WB_PUBLIC_HEADERS})
  set_tests_properties(exported_symbols PROPERTIES SKIP_RETURN_CODE 77)
  if(TARGET wingbeat_optimize)
    file(GLOB WB_OPTIMIZE_HEADERS CONFIGURE_DEPENDS
         ${PROJECT_SOURCE_DIR}/optimize/include/wingbeat/*.h)
    add_test(NAME exported_symbols_optimize
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exported_symbols.sh
             $<TARGET_FILE:wingbeat_optimize> ${WB_OPTIMIZE_HEADERS})
    set_tests_properties(exported_symbols_optimize PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endif()

# The files REFERENCES.md names as where each literature value is used.
add_test(NAME doc_paths COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/doc_paths.sh ${PROJECT_SOURCE_DIR})

# README.md's examples are tests (STYLE.md rule 10).
add_test(NAME readme_examples COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_examples.sh
         $<TARGET_FILE:wingbeat_cli> ${PROJECT_SOURCE_DIR}/README.md ${WB_OPT_SCOPE})

# Install rules, the pkg-config files and the exported CMake package, shared
# and static (a static build is configured inside the test; not in
# the sanitizer build, whose library needs the sanitizer runtime linked first).
if(NOT WB_SANITIZE)
  add_test(NAME install_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh
           ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
           ${PROJECT_SOURCE_DIR} $<IF:$<BOOL:${WB_BUILD_OPTIMIZE}>,1,0>)
endif()

# benchmarks/run --compare: the comparison of two benchmark reports
# (benchmarks/report_compare.py) on hand-made reports (tests/data/bench_compare).
find_program(WB_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(WB_PYTHON3 NAMES python3)
if(WB_PYTHON3)
  add_test(NAME bench_compare_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_compare_test.sh
           ${PROJECT_SOURCE_DIR} ${WB_PYTHON3})
endif()

# benchmarks/fit_record, our side of the QSM-insects fit comparison, fits as
# `wingbeat fit` does (only when the benchmarks are built).
if(WB_BUILD_BENCHMARKS)
  add_test(NAME fit_record_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fit_record_test.sh
           $<TARGET_FILE:wingbeat_cli> $<TARGET_FILE:fit_record>)
endif()

# Behaviour hashes of the QSM core (tests/golden_hash.c): every per-step,
# per-term and derivative output of the shipped insects and problems, equal
# to the hashes recorded for this compiler (tests/golden_hash.<id>.expected).
add_executable(golden_hash golden_hash.c)
target_link_libraries(golden_hash PRIVATE wingbeat wb_build_flags)
target_compile_definitions(golden_hash PRIVATE WB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET wingbeat_optimize)
  target_link_libraries(golden_hash PRIVATE wingbeat_optimize)
  target_compile_definitions(golden_hash PRIVATE WB_GOLDEN_OPTIMIZE=1)
endif()
string(TOLOWER "${CMAKE_C_COMPILER_ID}" wb_golden_cc)
add_test(NAME golden_hash COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden_hash.sh
         $<TARGET_FILE:golden_hash>
         ${CMAKE_CURRENT_SOURCE_DIR}/golden_hash.${wb_golden_cc}.expected
         "${CMAKE_C_COMPILER_ID} ${CMAKE_C_COMPILER_VERSION}" ${WB_OPT_SCOPE})
set_tests_properties(golden_hash PROPERTIES SKIP_RETURN_CODE 77)
