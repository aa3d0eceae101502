# Benchmark programs (never run by ctest). Each prints CSV lines
# "figure,value,unit,repeats,spread" on standard output.
file(GLOB WB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
if(NOT TARGET wingbeat_optimize) # WB_BUILD_OPTIMIZE=OFF: no bench_optimize, bench_sweep
  list(FILTER WB_BENCH_SOURCES EXCLUDE REGEX "/bench_(optimize|sweep)\\.c$")
endif()
foreach(src IN LISTS WB_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE wingbeat wb_build_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
# bench_optimize times the optimizer: libwingbeat_optimize (../optimize,
# added before this directory).
if(TARGET bench_optimize)
  target_link_libraries(bench_optimize PRIVATE wingbeat_optimize)
endif()
# bench_sweep: the sweep engine, and the command under mpirun when built with MPI
if(TARGET bench_sweep)
  find_package(Threads REQUIRED)
  target_link_libraries(bench_sweep PRIVATE wingbeat_optimize Threads::Threads)
  if(WB_HAVE_MPI)
    target_compile_definitions(bench_sweep PRIVATE
      WB_BENCH_CLI="$<TARGET_FILE:wingbeat_cli>" WB_BENCH_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    add_dependencies(bench_sweep wingbeat_cli)
  endif()
endif()
# bench_discover_mpi: the discover command serially and under mpirun
if(WB_HAVE_MPI)
  target_compile_definitions(bench_discover_mpi PRIVATE
    WB_BENCH_CLI="$<TARGET_FILE:wingbeat_cli>" WB_BENCH_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(bench_discover_mpi wingbeat_cli)
  # mpi_allreduce: Open MPI's in-place sum timed under mpirun, for the
  # cluster projection (a helper bench_discover_mpi runs)
  add_executable(mpi_allreduce mpi_allreduce.c)
  target_link_libraries(mpi_allreduce PRIVATE MPI::MPI_C wb_build_flags)
  target_include_directories(mpi_allreduce PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(bench_discover_mpi PRIVATE
    WB_BENCH_ALLREDUCE="$<TARGET_FILE:mpi_allreduce>")
  add_dependencies(bench_discover_mpi mpi_allreduce)
endif()
# fit_record: our side of a peer's coefficient-fit comparison, run by
# peers/qsm_insects.py (a helper, not a benchmark of its own).
add_executable(fit_record fit_record.c)
target_link_libraries(fit_record PRIVATE wingbeat wb_build_flags)
target_include_directories(fit_record PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# bench_fit's peer: GSL's gsl_multifit_nlinear, optional (libgsl-dev; never a
# dependency of the library or the tests). OpenBLAS comes before gslcblas in
# the link (and in the loader's search order, through libwingbeat), so GSL's
# CBLAS calls run on the same BLAS as ours (checked with LD_DEBUG=bindings).
if(WB_WITH_GSL)
  pkg_check_modules(GSL QUIET gsl)
  find_library(WB_GSL_LIBRARY gsl HINTS ${GSL_LIBRARY_DIRS})
endif()
if(WB_WITH_GSL AND GSL_FOUND AND WB_GSL_LIBRARY)
  target_compile_definitions(bench_fit PRIVATE WB_HAVE_GSL=1)
  target_include_directories(bench_fit PRIVATE ${GSL_INCLUDE_DIRS})
  target_link_libraries(bench_fit PRIVATE ${WB_GSL_LIBRARY} PkgConfig::OPENBLAS)
else()
  message(STATUS "GSL not used (libgsl-dev absent or WB_WITH_GSL=OFF): "
                 "bench_fit reports its GSL peer as skipped")
endif()
