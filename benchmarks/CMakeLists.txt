# Benchmark programs (never run by ctest). Each prints CSV lines
# "figure,value,unit,repeats,spread" on standard output.
file(GLOB WB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
foreach(src IN LISTS WB_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE wingbeat wb_build_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
# bench_optimize times the optimizer: libwingbeat_optimize (../optimize,
# added before this directory).
target_link_libraries(bench_optimize PRIVATE wingbeat_optimize)
# fit_record: our side of a peer's coefficient-fit comparison, run by
# peers/qsm_insects.py (a helper, not a benchmark of its own).
add_executable(fit_record fit_record.c)
target_link_libraries(fit_record PRIVATE wingbeat wb_build_flags)
target_include_directories(fit_record PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
