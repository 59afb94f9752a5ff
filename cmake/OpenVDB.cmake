# OpenVDB (Debian: libopenvdb-dev, installed by scripts/install-deps.sh): .vdb import / export
# (SPEC §9), the OpenVDB rows of the accuracy study and bench/peers. Optional, on by default
# (-DCEDAR_WITH_OPENVDB=OFF builds without it).
#
# OpenVDB's own FindOpenVDB.cmake (Debian puts it in /usr/lib/x86_64-linux-gnu/cmake/OpenVDB) ends
# with find_package(Boost REQUIRED COMPONENTS iostreams), a hard configure error without
# libboost-iostreams-dev, which libopenvdb-dev does not depend on. So the library is located
# directly: libopenvdb.so brings its own Blosc, zlib and Boost.Iostreams; its headers need TBB,
# Imath (half) and Boost headers. Set -DCMAKE_PREFIX_PATH=<prefix> for an OpenVDB installed
# elsewhere.
#
# Result: CEDAR_HAVE_OPENVDB (TRUE / FALSE), OpenVDB_VERSION, and the INTERFACE target
# cedar_openvdb (include directory as SYSTEM, the library and what its headers need).
option(CEDAR_WITH_OPENVDB "Use OpenVDB when it is found (.vdb files, peer rows, bench/peers)" ON)
set(CEDAR_HAVE_OPENVDB FALSE)
if(CEDAR_WITH_OPENVDB)
  find_path(OpenVDB_INCLUDE_DIR openvdb/openvdb.h)
  find_library(OpenVDB_LIBRARY openvdb)
  find_package(Imath CONFIG QUIET)
  find_package(Boost 1.74 QUIET)
  if(EXISTS "${OpenVDB_INCLUDE_DIR}/openvdb/version.h" AND OpenVDB_LIBRARY AND TARGET Imath::Imath
     AND TARGET Boost::headers)
    set(CEDAR_HAVE_OPENVDB TRUE)
    file(STRINGS ${OpenVDB_INCLUDE_DIR}/openvdb/version.h _vdb_version
         REGEX "^#define OPENVDB_LIBRARY_(MAJOR|MINOR|PATCH)_VERSION_NUMBER ")
    string(REGEX REPLACE "[^;]* ([0-9]+);[^;]* ([0-9]+);[^;]* ([0-9]+)" "\\1.\\2.\\3"
           OpenVDB_VERSION "${_vdb_version}")
    add_library(cedar_openvdb INTERFACE)
    target_include_directories(cedar_openvdb SYSTEM INTERFACE ${OpenVDB_INCLUDE_DIR})
    target_link_libraries(cedar_openvdb INTERFACE ${OpenVDB_LIBRARY} Imath::Imath TBB::tbb
                          Boost::headers)
    message(STATUS "OpenVDB ${OpenVDB_VERSION} found (${OpenVDB_LIBRARY})")
  else()
    message(STATUS "OpenVDB not found (libopenvdb-dev, Imath, Boost headers): no .vdb files, "
                   "no OpenVDB rows, no bench/peers")
  endif()
endif()
