find_package(benchmark REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Interval, the peer of interval_bench

add_executable(interval_bench interval_bench.cpp)
target_link_libraries(interval_bench PRIVATE cedar benchmark::benchmark Boost::headers cedar_warnings cedar_fp)

# to_cdr on the test ball of SPEC §8: time, interval evaluations, memory, file size.
add_executable(convert_bench convert_bench.cpp)
target_link_libraries(convert_bench PRIVATE cedar benchmark::benchmark cedar_warnings cedar_fp)

# bench/peers: OpenVDB, the peer of the conversions (cmake/OpenVDB.cmake); optional.
if(CEDAR_HAVE_OPENVDB)
  message(STATUS "bench/peers: OpenVDB ${OpenVDB_VERSION} found (${OpenVDB_LIBRARY}): building openvdb_bench")
  add_executable(openvdb_bench peers/openvdb_bench.cpp)
  # No cedar_fp: createLevelSetSphere is a template compiled in this file, and OpenVDB is measured
  # as its users build it (-O2, default floating-point flags). cedar's kernels are in libcedar.
  target_link_libraries(openvdb_bench PRIVATE cedar benchmark::benchmark cedar_openvdb cedar_warnings)
  target_include_directories(openvdb_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Issue 15: CSG union and offsets against csgUnionCopy and LevelSetFilter::offset.
  add_executable(operations_bench peers/operations_bench.cpp)
  target_link_libraries(operations_bench PRIVATE cedar benchmark::benchmark cedar_openvdb cedar_warnings)
  target_include_directories(operations_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # issue 13: to_cdr(mesh) vs meshToLevelSet on icospheres of the test ball (the icosphere comes
  # from the tests' mesh fixtures, header only).
  add_executable(mesh_to_cdr_bench peers/mesh_to_cdr_bench.cpp)
  target_link_libraries(mesh_to_cdr_bench PRIVATE cedar benchmark::benchmark cedar_openvdb cedar_warnings)
  target_include_directories(mesh_to_cdr_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  # Issue 14: certified adaptive meshes vs the plain mesh and volumeToMesh (adaptivity 0 and
  # matched), counts, angles, vertex errors and times.
  add_executable(adaptive_bench peers/adaptive_bench.cpp)
  target_link_libraries(adaptive_bench PRIVATE cedar cedar_openvdb cedar_warnings)
else()
  message(STATUS "bench/peers: OpenVDB not found: openvdb_bench not built")
endif()

# SPEC §5: check_consistent and check_maximal on the test ball at 1/sigma = 32 and 64 (cost
# follows the band).
add_executable(check_consistent_bench check_consistent_bench.cpp)
target_link_libraries(check_consistent_bench PRIVATE cedar TBB::tbb benchmark::benchmark cedar_warnings cedar_fp)

# SPEC §6.1: the cell-set distance kernel (an internal header of src/) on the test ball as a TIR.
add_executable(cell_set_distance_bench cell_set_distance_bench.cpp)
target_include_directories(cell_set_distance_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cell_set_distance_bench PRIVATE cedar benchmark::benchmark cedar_warnings cedar_fp)

# SPEC §7: to_mesh(Cdr<3>) on the test ball at 1/sigma = 32 and 64; with OpenVDB, volumeToMesh on
# the same ball in the same process. No cedar_fp (as openvdb_bench: OpenVDB's templates are
# compiled here and measured as their users build them; cedar's kernels are in libcedar).
add_executable(mesh_bench mesh_bench.cpp)
target_link_libraries(mesh_bench PRIVATE cedar cedar_experiments benchmark::benchmark cedar_warnings)
if(CEDAR_HAVE_OPENVDB)
  target_link_libraries(mesh_bench PRIVATE cedar_openvdb)
  target_compile_definitions(mesh_bench PRIVATE CEDAR_MESH_BENCH_OPENVDB)
endif()

# Issue 16: slice_layers on the test ball at 1/sigma = 64 every 0.05 mm against to_mesh + a plain
# plane-triangle cut in the same process (ratio time includes the meshing; memory ratio).
add_executable(slice_bench slice_bench.cpp)
target_link_libraries(slice_bench PRIVATE cedar TBB::tbb benchmark::benchmark cedar_warnings cedar_fp)
