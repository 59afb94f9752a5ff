find_package(benchmark REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only Boost.Interval, the peer of interval_bench

add_executable(interval_bench interval_bench.cpp)
target_link_libraries(interval_bench PRIVATE cedar benchmark::benchmark Boost::headers cedar_warnings cedar_fp)

# to_cdr on the test ball of SPEC §8: time, interval evaluations, memory, file size.
add_executable(convert_bench convert_bench.cpp)
target_link_libraries(convert_bench PRIVATE cedar benchmark::benchmark cedar_warnings cedar_fp)

# bench/peers: OpenVDB (Debian: libopenvdb-dev, installed by scripts/install-deps.sh), the peer of
# the conversions; optional. OpenVDB's own FindOpenVDB.cmake (Debian puts it in
# /usr/lib/x86_64-linux-gnu/cmake/OpenVDB) ends with find_package(Boost REQUIRED COMPONENTS
# iostreams), a hard configure error without libboost-iostreams-dev, which libopenvdb-dev does not
# depend on. So the library is located directly: libopenvdb.so brings its own Blosc, zlib and
# Boost.Iostreams; its headers need TBB, Imath (half) and Boost headers. Set
# -DCMAKE_PREFIX_PATH=<prefix> for an OpenVDB installed elsewhere.
find_path(OpenVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(OpenVDB_LIBRARY openvdb)
find_package(Imath CONFIG QUIET)
set(OpenVDB_FOUND FALSE)
if(EXISTS "${OpenVDB_INCLUDE_DIR}/openvdb/version.h" AND OpenVDB_LIBRARY AND TARGET Imath::Imath)
  set(OpenVDB_FOUND TRUE)
  file(STRINGS ${OpenVDB_INCLUDE_DIR}/openvdb/version.h _vdb_version
       REGEX "^#define OPENVDB_LIBRARY_(MAJOR|MINOR|PATCH)_VERSION_NUMBER ")
  string(REGEX REPLACE "[^;]* ([0-9]+);[^;]* ([0-9]+);[^;]* ([0-9]+)" "\\1.\\2.\\3"
         OpenVDB_VERSION "${_vdb_version}")
endif()

if(OpenVDB_FOUND)
  message(STATUS "bench/peers: OpenVDB ${OpenVDB_VERSION} found (${OpenVDB_LIBRARY}): building openvdb_bench")
  add_executable(openvdb_bench peers/openvdb_bench.cpp)
  target_include_directories(openvdb_bench SYSTEM PRIVATE ${OpenVDB_INCLUDE_DIR})
  # No cedar_fp: createLevelSetSphere is a template compiled in this file, and OpenVDB is measured
  # as its users build it (-O2, default floating-point flags). cedar's kernels are in libcedar.
  target_link_libraries(openvdb_bench PRIVATE cedar benchmark::benchmark ${OpenVDB_LIBRARY}
                        Imath::Imath TBB::tbb Boost::headers cedar_warnings)
  target_include_directories(openvdb_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
else()
  message(STATUS "bench/peers: OpenVDB not found (libopenvdb-dev, Imath): openvdb_bench not built")
endif()

# SPEC §5: check_consistent and check_maximal on the test ball at 1/sigma = 32 and 64 (cost
# follows the band).
add_executable(check_consistent_bench check_consistent_bench.cpp)
target_link_libraries(check_consistent_bench PRIVATE cedar TBB::tbb benchmark::benchmark cedar_warnings cedar_fp)

# SPEC §6.1: the cell-set distance kernel (an internal header of src/) on the test ball as a TIR.
add_executable(cell_set_distance_bench cell_set_distance_bench.cpp)
target_include_directories(cell_set_distance_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cell_set_distance_bench PRIVATE cedar benchmark::benchmark cedar_warnings cedar_fp)
