# libwingbeat: one source file per module in src/LAYER/, public headers in
# include/wingbeat/, shipped data files from ../data compiled in. The layers,
# bottom to top (a file includes only its own layer's private headers and
# those of the layers below; tests/layering.sh checks it):
set(WB_LIB_LAYERS base numerics io morphology kinematics data qsm reference fit discover)
set(WB_LIB_LAYERS ${WB_LIB_LAYERS} PARENT_SCOPE)
set(WB_LIB_SOURCES)
foreach(layer IN LISTS WB_LIB_LAYERS)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${layer}/*.c)
  list(APPEND WB_LIB_SOURCES ${layer_sources})
endforeach()
file(GLOB WB_LIB_STRAY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
if(WB_LIB_STRAY)
  message(FATAL_ERROR "lib/src/ holds sources outside a layer folder: ${WB_LIB_STRAY}")
endif()

# Embed data/**/*.ini and *.csv ("hawkmoth/insect.ini") as C strings
# (wb_embedded_file). The problems library, optimize's data, is embedded
# into libwingbeat_optimize (optimize/CMakeLists.txt).
file(GLOB_RECURSE WB_DATA_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/data/*.ini ${PROJECT_SOURCE_DIR}/data/*.csv)
set(WB_EMBED_C ${CMAKE_CURRENT_BINARY_DIR}/embedded_data.c)
add_custom_command(
  OUTPUT ${WB_EMBED_C}
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/data -DPATTERNS=*.ini,*.csv
          -DFUNCTION=wb_embedded -DHEADER=wingbeat/io.h
          -DOUTPUT=${WB_EMBED_C} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedData.cmake
  DEPENDS ${WB_DATA_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedData.cmake
  COMMENT "Embedding shipped data files")

# wingbeat/version.h from project(VERSION), the one place the version is set.
set(WB_GENERATED_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/include)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in
               ${WB_GENERATED_INCLUDE}/wingbeat/version.h @ONLY)

# The sources are compiled once, into an OBJECT library with hidden
# visibility: libwingbeat exports only what the public headers mark WB_EXPORT
# (tests/exported_symbols.sh checks it). The same objects make
# wingbeat_internal, a static library for the white-box tests only
# (tests/CMakeLists.txt), which call functions the shared library hides;
# it is never installed.
add_library(wingbeat_objects OBJECT ${WB_LIB_SOURCES} ${WB_EMBED_C})
target_include_directories(wingbeat_objects
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${WB_GENERATED_INCLUDE}
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(wingbeat_objects
  PRIVATE wb_build_flags PkgConfig::INIH PkgConfig::CJSON PkgConfig::LAPACKE
          PkgConfig::OPENBLAS Threads::Threads)
set_target_properties(wingbeat_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
                      C_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
if(BUILD_SHARED_LIBS)
  target_compile_definitions(wingbeat_objects PRIVATE wingbeat_EXPORTS)
else()
  target_compile_definitions(wingbeat_objects PRIVATE WB_STATIC_DEFINE)
endif()

add_library(wingbeat $<TARGET_OBJECTS:wingbeat_objects>)
add_library(wingbeat::wingbeat ALIAS wingbeat)
target_include_directories(wingbeat
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${WB_GENERATED_INCLUDE}>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(wingbeat
  PRIVATE $<BUILD_INTERFACE:wb_build_flags>
          PkgConfig::INIH PkgConfig::CJSON PkgConfig::LAPACKE PkgConfig::OPENBLAS Threads::Threads
  PUBLIC ${WB_LIBM})
set_target_properties(wingbeat PROPERTIES VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR} LINKER_LANGUAGE C
                      C_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# wingbeat/export.h: WB_EXPORT (empty with WB_STATIC_DEFINE in a static build)
wb_export_header(wingbeat WB ${WB_GENERATED_INCLUDE} export.h WB_PC_CFLAGS)
wb_set_install_rpath(wingbeat ${CMAKE_INSTALL_LIBDIR})

if(WB_BUILD_TESTS)
  # qsm_deriv.c once more with the test hooks (qsm_impl.h WB_QSM_TEST_HOOKS),
  # in place of its release object: the release library carries none
  add_library(wingbeat_test_hooks OBJECT src/qsm/qsm_deriv.c)
  target_include_directories(wingbeat_test_hooks
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${WB_GENERATED_INCLUDE}
            ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(wingbeat_test_hooks PRIVATE wb_build_flags)
  target_compile_definitions(wingbeat_test_hooks PRIVATE WB_QSM_TEST_HOOKS=1
    $<IF:$<BOOL:${BUILD_SHARED_LIBS}>,wingbeat_EXPORTS,WB_STATIC_DEFINE>)
  set_target_properties(wingbeat_test_hooks PROPERTIES POSITION_INDEPENDENT_CODE ON
                        C_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  add_library(wingbeat_internal STATIC
    "$<FILTER:$<TARGET_OBJECTS:wingbeat_objects>,EXCLUDE,/qsm_deriv[.]c[.]o>"
    $<TARGET_OBJECTS:wingbeat_test_hooks>)
  target_compile_definitions(wingbeat_internal INTERFACE WB_QSM_TEST_HOOKS=1)
  target_include_directories(wingbeat_internal
    PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${WB_GENERATED_INCLUDE})
  target_link_libraries(wingbeat_internal
    PUBLIC PkgConfig::INIH PkgConfig::CJSON PkgConfig::LAPACKE PkgConfig::OPENBLAS
           Threads::Threads ${WB_LIBM})
  set_target_properties(wingbeat_internal PROPERTIES LINKER_LANGUAGE C)
endif()

# Install: library, headers, pkg-config file, CMake package, and the shipped
# data as plain files under share/wingbeat/, laid out as the embedded names
# ("hawkmoth/insect.ini"; optimize/ adds "problems/robot-stroke.ini").
install(TARGETS wingbeat EXPORT wingbeatTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/wingbeat ${WB_GENERATED_INCLUDE}/wingbeat
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/wingbeat
        FILES_MATCHING PATTERN "*.ini" PATTERN "*.csv")
wb_install_pkg_config(wingbeat)
include(CMakePackageConfigHelpers)
install(EXPORT wingbeatTargets NAMESPACE wingbeat::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wingbeat)
if(WB_BUILD_OPTIMIZE)
  set(WB_HAS_OPTIMIZE 1)
else()
  set(WB_HAS_OPTIMIZE 0)
endif()
if(BUILD_SHARED_LIBS)
  set(WB_STATIC 0)
else()
  set(WB_STATIC 1)
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/wingbeatConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/wingbeatConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wingbeat)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/wingbeatConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wingbeatConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/wingbeatConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wingbeat)
