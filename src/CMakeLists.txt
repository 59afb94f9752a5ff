set(CEDAR_LIBRARY_SOURCES
  convert/bir_to_cdr.cpp
  convert/cdr_to_tir.cpp
  convert/cell_set_distance.cpp
  convert/frames.cpp
  convert/resample.cpp
  convert/surround.cpp
  convert/to_bir.cpp
  convert/to_cdr.cpp
  convert/to_tir.cpp
  convert/tir_to_bir.cpp
  convert/tir_to_cdr.cpp
  core/exact_predicates.cpp
  dense.cpp
  frame.cpp
  grid.cpp
  image.cpp
  interval.cpp
  picture.cpp
  properties/check_consistent.cpp
  properties/check_maximal.cpp
  properties/claims.cpp
  verify/check_correct.cpp
  verify/check_tight.cpp
  verify/tree_shape.cpp
  render/render_image.cpp
  io/native.cpp
  io/metaimage.cpp
  io/nrrd.cpp
  io/volume.cpp
  io/files.cpp
  io/image_io.cpp
  io/mesh_io.cpp
  io/obj.cpp
  io/ply.cpp
  io/stl.cpp
  io/svg.cpp
  io/layer_svg.cpp
  io/cli_layers.cpp
  io/layer_masks.cpp
  io/png.cpp
  mesh/adaptive_mesh.cpp
  mesh/coarse_start.cpp
  mesh/bir_to_mesh.cpp
  mesh/cdr_to_mesh.cpp
  mesh/check_mesh.cpp
  mesh/kuhn.cpp
  mesh/mesh_bound.cpp
  mesh/mesh_bound_reverse.cpp
  mesh/mesh_measures.cpp
  mesh/polylines.cpp
  mesh/self_intersections.cpp
  mesh/triangle_intersection.cpp
  mesh/tir_to_mesh.cpp
  mesh_import/bvh.cpp
  mesh_import/mesh_input.cpp
  mesh_import/mesh_to_image.cpp
  mesh_import/scan_convert.cpp
  mesh_import/winding_number.cpp
  verify/check_mesh_correct.cpp
  verify/check_mesh_tight.cpp
  operations/complement.cpp
  operations/csg.cpp
  operations/intersect.cpp
  operations/offset.cpp
  operations/shell.cpp
  operations/subtract.cpp
  operations/unite.cpp
  shape.cpp
  slice/contours.cpp
  slice/disc_gaps.cpp
  slice/layer_mask.cpp
  slice/slice.cpp
  slice/slice_layers.cpp
  scene.cpp
  tape.cpp
)
list(TRANSFORM CEDAR_LIBRARY_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(CEDAR_LIBRARY_SOURCES ${CEDAR_LIBRARY_SOURCES} PARENT_SCOPE)  # tests/ builds a sabotaged copy
# CEDAR_LIBRARY_PART=readers (the fuzz preset): the library holds only the sources the readers'
# fuzz targets link (found with -Wl,-Map on the whole libcedar.a: 20 of 77 objects), since the
# clang build with fuzzer instrumentation is a large part of CI's time (docs/testing.md). A reader
# that comes to need another source fails to link its fuzz target: add the source here.
set(CEDAR_LIBRARY_PART all CACHE STRING "all, or readers (only what the fuzz targets need)")
set_property(CACHE CEDAR_LIBRARY_PART PROPERTY STRINGS all readers)
set(CEDAR_BUILT_SOURCES ${CEDAR_LIBRARY_SOURCES})
if(CEDAR_LIBRARY_PART STREQUAL "readers")
  if(CEDAR_BUILD_TESTS OR CEDAR_BUILD_CLI OR CEDAR_BUILD_BENCH)
    message(FATAL_ERROR "CEDAR_LIBRARY_PART=readers builds no tests, CLI or benchmarks")
  endif()
  set(CEDAR_BUILT_SOURCES core/exact_predicates.cpp frame.cpp grid.cpp image.cpp interval.cpp
      io/metaimage.cpp io/native.cpp io/nrrd.cpp io/obj.cpp io/ply.cpp io/stl.cpp io/volume.cpp
      mesh/check_mesh.cpp mesh/mesh_measures.cpp mesh/self_intersections.cpp
      mesh/triangle_intersection.cpp scene.cpp shape.cpp tape.cpp)
  list(TRANSFORM CEDAR_BUILT_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
elseif(NOT CEDAR_LIBRARY_PART STREQUAL "all")
  message(FATAL_ERROR "CEDAR_LIBRARY_PART must be all or readers, not '${CEDAR_LIBRARY_PART}'")
endif()

# The native file format (io/native.cpp): zstd compression and the XXH64 checksum. An interface
# target, so that tests/ can link the same into the sabotaged copy of the library.
find_package(zstd REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
add_library(cedar_native_deps INTERFACE)
target_include_directories(cedar_native_deps INTERFACE ${XXHASH_INCLUDE_DIR})
target_link_libraries(cedar_native_deps INTERFACE zstd::libzstd_shared ${XXHASH_LIBRARY})

add_library(cedar ${CEDAR_BUILT_SOURCES})
add_library(cedar::cedar ALIAS cedar)
target_include_directories(cedar PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # src/: internal headers as "core/…", "mesh/…"
# Warnings and rounding flags are for building cedar only: not part of the installed link
# interface (cmake/Install.cmake exports cedar_native_deps, which a static library still needs).
target_link_libraries(cedar PUBLIC nlohmann_json::nlohmann_json TBB::tbb PRIVATE cedar_native_deps
                      $<BUILD_INTERFACE:cedar_warnings> $<BUILD_INTERFACE:cedar_fp>)
# Position-independent, so that the Python module (python/, a shared object) and a consumer's
# shared libraries can link the static library.
set_target_properties(cedar PROPERTIES POSITION_INDEPENDENT_CODE ON)
# PNG pictures (io/png.cpp, SPEC §9): libpng. The sabotaged copy in tests/ compiles png.cpp too;
# it finds png.h on the system include path and no sabotaged test links its symbols.
find_package(PNG REQUIRED)
target_link_libraries(cedar PRIVATE PNG::PNG)
# Interchange volumes (io/nrrd.cpp, io/metaimage.cpp, io/volume.cpp, SPEC §9): zlib for gzip NRRD
# and compressed MetaImage. OpenVDB level sets (io/vdb.cpp) only when OpenVDB is found; not in
# CEDAR_LIBRARY_SOURCES, so the sabotaged copy in tests/ needs no OpenVDB. CEDAR_HAVE_OPENVDB=1
# is PUBLIC so that the CLI and the tests know that include/cedar/io/vdb.hpp is implemented.
find_package(ZLIB REQUIRED)
target_link_libraries(cedar PRIVATE ZLIB::ZLIB)
# 3MF meshes (io/threemf.cpp, issue 13): lib3mf 1.8 (lib3mf-dev, its v1 C interface), optional
# like OpenVDB; CEDAR_HAVE_LIB3MF=1 is PUBLIC so that the CLI and tests know .3mf works.
option(CEDAR_WITH_LIB3MF "Read and write .3mf meshes with lib3mf when it is found" ON)
if(CEDAR_WITH_LIB3MF)
  find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf)
  find_library(LIB3MF_LIBRARY NAMES 3MF lib3MF)
endif()
# Not linked (docs/decisions.md "OpenVDB as a plugin"): io/threemf.cpp dlopens lib3mf by its
# soname on the first .3mf (io/plugin_loader.cpp), so that other commands do not load it.
if(CEDAR_WITH_LIB3MF AND LIB3MF_INCLUDE_DIR AND LIB3MF_LIBRARY)
  message(STATUS "lib3mf found (${LIB3MF_LIBRARY}): .3mf meshes")
  get_filename_component(_lib3mf_file ${LIB3MF_LIBRARY} REALPATH)
  get_filename_component(CEDAR_LIB3MF_SONAME ${_lib3mf_file} NAME)
  if(CMAKE_OBJDUMP)
    execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${_lib3mf_file} OUTPUT_VARIABLE _lib3mf_headers
                    ERROR_QUIET)
    if(_lib3mf_headers MATCHES "SONAME +([^\n ]+)")
      set(CEDAR_LIB3MF_SONAME ${CMAKE_MATCH_1})
    endif()
  endif()
  target_sources(cedar PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/io/threemf.cpp)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/threemf.cpp PROPERTIES
                              COMPILE_DEFINITIONS "CEDAR_LIB3MF_SONAME=\"${CEDAR_LIB3MF_SONAME}\"")
  target_include_directories(cedar SYSTEM PRIVATE ${LIB3MF_INCLUDE_DIR})
  target_compile_definitions(cedar PUBLIC CEDAR_HAVE_LIB3MF=1)
  set(_cedar_plugin_loader ON)
else()
  message(STATUS "lib3mf not found (lib3mf-dev): no .3mf meshes")
endif()
# OpenVDB is a plugin (docs/decisions.md "OpenVDB as a plugin"): libopenvdb and its ten libraries
# cost ~40 ms of loading at every start of a program linking them, so libcedar links none of
# them. io/vdb.cpp (in libcedar) dlopens libcedar_vdb.so (io/vdb_plugin.cpp and the accuracy
# study's OpenVDB rows, experiments/openvdb_ball_plugin.cpp) through io/plugin_loader.cpp on the
# first .vdb, from build/<preset>/lib/cedar in the build tree and <prefix>/lib/cedar installed.
include(GNUInstallDirs)
set(CEDAR_PLUGIN_BUILD_DIR ${PROJECT_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cedar)
set(CEDAR_PLUGIN_BUILD_DIR ${CEDAR_PLUGIN_BUILD_DIR} PARENT_SCOPE)  # tests/
file(RELATIVE_PATH CEDAR_PLUGIN_RELATIVE_DIR ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_LIBDIR}/cedar)
set(CEDAR_PLUGIN_RELATIVE_DIR ${CEDAR_PLUGIN_RELATIVE_DIR} PARENT_SCOPE)
if(CEDAR_HAVE_OPENVDB AND CEDAR_LIBRARY_PART STREQUAL "all")
  target_sources(cedar PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/io/vdb.cpp)
  target_compile_definitions(cedar PUBLIC CEDAR_HAVE_OPENVDB=1)
  set(_cedar_plugin_loader ON)
  # The accuracy study's rows: without cedar_fp (OpenVDB measured as its users build it).
  add_library(cedar_vdb_ball OBJECT ${PROJECT_SOURCE_DIR}/experiments/openvdb_ball_plugin.cpp)
  target_include_directories(cedar_vdb_ball PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(cedar_vdb_ball PRIVATE cedar_openvdb cedar_warnings)
  add_library(cedar_vdb MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/vdb_plugin.cpp
                               $<TARGET_OBJECTS:cedar_vdb_ball>)
  target_link_libraries(cedar_vdb PRIVATE cedar_openvdb cedar_warnings cedar_fp)
  # Default visibility, as the library's own users build with OpenVDB: hidden template statics
  # (Grid<FloatTree>'s type names) crash openvdb::initialize(). libopenvdb's location is kept in
  # the installed RPATH.
  set_target_properties(cedar_vdb_ball PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set_target_properties(cedar_vdb PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CEDAR_PLUGIN_BUILD_DIR}
                        INSTALL_RPATH_USE_LINK_PATH ON)
  add_dependencies(cedar cedar_vdb)  # whatever links libcedar has its plugin built
endif()
if(_cedar_plugin_loader)
  target_sources(cedar PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/io/plugin_loader.cpp)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/plugin_loader.cpp PROPERTIES
    COMPILE_DEFINITIONS "CEDAR_PLUGIN_RELATIVE_DIR=\"${CEDAR_PLUGIN_RELATIVE_DIR}\";CEDAR_PLUGIN_BUILD_DIR=\"${CEDAR_PLUGIN_BUILD_DIR}\";CEDAR_PLUGIN_INSTALL_DIR=\"${CMAKE_INSTALL_FULL_LIBDIR}/cedar\"")
  target_link_libraries(cedar PRIVATE ${CMAKE_DL_LIBS})
endif()
