# Every dependency is found as an installed Debian package. A missing one stops
# configuration with the name of the package that provides it.
find_package(PkgConfig QUIET)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "pkg-config not found: install the Debian package 'pkg-config'")
endif()

macro(wb_require_pkg var module debian)
  pkg_check_modules(${var} QUIET IMPORTED_TARGET ${module})
  if(NOT ${var}_FOUND)
    message(FATAL_ERROR "${module} not found: install the Debian package '${debian}'")
  endif()
endmacro()

# NLopt and Ipopt only for libwingbeat_optimize (WB_BUILD_OPTIMIZE).
if(WB_BUILD_OPTIMIZE)
  find_package(NLopt CONFIG QUIET)
  if(NOT NLopt_FOUND)
    message(FATAL_ERROR "NLopt not found: install the Debian package 'libnlopt-dev', "
                        "or configure with -DWB_BUILD_OPTIMIZE=OFF (no `wingbeat optimize`)")
  endif()
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
  if(NOT IPOPT_FOUND)
    message(FATAL_ERROR "ipopt not found: install the Debian package 'coinor-libipopt-dev', "
                        "or configure with -DWB_BUILD_OPTIMIZE=OFF (no `wingbeat optimize`)")
  endif()
endif()
wb_require_pkg(LAPACKE lapacke liblapacke-dev)
wb_require_pkg(OPENBLAS openblas libopenblas-dev)
wb_require_pkg(INIH inih libinih-dev)
wb_require_pkg(CJSON libcjson libcjson-dev)
if(WB_BUILD_TESTS)
  wb_require_pkg(CMOCKA cmocka libcmocka-dev)
endif()
find_library(WB_LIBM m)
# POSIX threads for the discovery's gathers and halves (discover.c)
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)

# MPI (optional) for the CLI's distributed sweep, multistart, discovery and
# reference forces.
set(WB_HAVE_MPI OFF)
if(WB_WITH_MPI)
  find_package(MPI COMPONENTS C QUIET)
  if(MPI_C_FOUND)
    set(WB_HAVE_MPI ON)
  endif()
endif()
