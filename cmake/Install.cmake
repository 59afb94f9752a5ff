# install(EXPORT) → find_package(cedar) (issue 10 part 3): the library, its headers, the `cedar`
# program, and cedarConfig.cmake / cedarConfigVersion.cmake under lib/cmake/cedar. A consumer:
#
#   find_package(cedar 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE cedar::cedar)
#
# examples/consumer/ is such a project; the ctest examples.consumer installs into a temporary
# prefix and builds and runs it (examples/consumer/run_consumer_test.cmake).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CEDAR_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cedar)

# The static library's link interface names cedar_native_deps (zstd, xxhash): exported with it
# (as cedar::detail_native_deps), so that a consumer's link line gets those libraries.
# cedar_warnings and cedar_fp are build-only (src/CMakeLists.txt). OpenVDB is not in the link
# interface: libcedar dlopens the plugin libcedar_vdb.so, installed in <libdir>/cedar, where the
# installed libcedar.a looks for it (src/io/plugin_loader.hpp; docs/decisions.md "OpenVDB as a
# plugin").
set(_cedar_export_targets cedar cedar_native_deps)
set_target_properties(cedar_native_deps PROPERTIES EXPORT_NAME detail_native_deps)
install(TARGETS ${_cedar_export_targets} EXPORT cedarTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(TARGET cedar_vdb)
  install(TARGETS cedar_vdb LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/cedar)
endif()
if(TARGET cedar_cli)
  set_target_properties(cedar_cli PROPERTIES EXPORT_NAME cli)
  install(TARGETS cedar_cli EXPORT cedarTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET cedar_mpi)  # -DCEDAR_MPI=ON (issue 17): cedar-mpi next to cedar
  install(TARGETS cedar_mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/cedar DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/cedar/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cedar)

install(EXPORT cedarTargets NAMESPACE cedar:: DESTINATION ${CEDAR_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cedarConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cedarConfig.cmake
                              INSTALL_DESTINATION ${CEDAR_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cedarConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
# cedar_plugin_directory.cpp.in: find_package(cedar) compiles it into the consumer, naming the
# install's plugin directory (cmake/cedarConfig.cmake.in).
install(FILES ${PROJECT_BINARY_DIR}/cedarConfig.cmake ${PROJECT_BINARY_DIR}/cedarConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/cedar_plugin_directory.cpp.in
        DESTINATION ${CEDAR_INSTALL_CMAKEDIR})
