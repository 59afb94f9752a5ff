# ctest examples.consumer (label consumer): install cedar from the build tree into a fresh
# temporary prefix, move the prefix, configure and build examples/consumer against the moved
# prefix with find_package(cedar), run it on examples/bracket.json without CEDAR_PLUGIN_DIR, and
# require "check passed", a binary STL of at least one triangle and (with OpenVDB) the moved
# install's plugin loaded; a nested find_package(cedar) in a unity build; then the moved
# bin/cedar, and the missing-plugin errors. Arguments:
# -DBUILD_DIR (cedar's build tree) -DSOURCE_DIR (cedar's source tree) -DWORK_DIR (scratch,
# emptied first) -DGENERATOR.
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_consumer_test.cmake: -D${v}=... is required")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer test: ${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
  set(last_error "${err}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
# Installed into one prefix, then moved: the consumer must follow the install to where it is now.
set(installed ${WORK_DIR}/installed)
set(prefix "${WORK_DIR}/moved é")  # a space and a non-ASCII letter: the generated source quotes it
run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${installed})
file(RENAME ${installed} ${prefix})
foreach(f lib/cmake/cedar/cedarConfig.cmake lib/cmake/cedar/cedarConfigVersion.cmake
          lib/cmake/cedar/cedarTargets.cmake lib/cmake/cedar/cedar_plugin_directory.cpp.in
          include/cedar/cdr.hpp include/cedar/version.hpp bin/cedar)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "consumer test: the install has no ${f}")
  endif()
endforeach()
# Only the prefix: the consumer must find cedar there, not in the build tree.
run("configure examples/consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer
    -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
run("build examples/consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
# find_package(cedar) again in a subdirectory, which sees the parent's cedar::cedar: the target
# still has one generated source (two redefined its variable in a unity build: a compile error).
file(WRITE ${WORK_DIR}/nested/CMakeLists.txt
     "cmake_minimum_required(VERSION 3.25)\nproject(nested LANGUAGES CXX)\n"
     "set(CMAKE_CXX_STANDARD 20)\nfind_package(cedar 0.1 REQUIRED)\nadd_subdirectory(sub)\n")
file(WRITE ${WORK_DIR}/nested/sub/CMakeLists.txt
     "find_package(cedar 0.1 REQUIRED)\n"
     "add_executable(consumer \"${SOURCE_DIR}/examples/consumer/main.cpp\")\n"
     "target_link_libraries(consumer PRIVATE cedar::cedar)\n"
     "set_target_properties(consumer PROPERTIES UNITY_BUILD ON)\n")
run("configure a nested find_package(cedar)" ${CMAKE_COMMAND} -S ${WORK_DIR}/nested
    -B ${WORK_DIR}/nested-build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
run("build a nested find_package(cedar) in a unity build" ${CMAKE_COMMAND} --build
    ${WORK_DIR}/nested-build)
set(stl ${WORK_DIR}/bracket.stl)
# Without CEDAR_PLUGIN_DIR: find_package(cedar) compiled the moved install's lib/cedar into the
# consumer (cmake/cedar_plugin_directory.cpp.in). The build tree's lib/cedar is on the loader's
# list too, so LD_DEBUG=files shows which libcedar_vdb.so was loaded: it must be the moved one.
run("consumer" ${CMAKE_COMMAND} -E env --unset=CEDAR_PLUGIN_DIR LD_DEBUG=files
    ${WORK_DIR}/build/consumer ${SOURCE_DIR}/examples/bracket.json ${stl})
message(STATUS "${last_output}")
if(NOT last_output MATCHES "check passed")
  message(FATAL_ERROR "consumer test: the consumer did not print \"check passed\"")
endif()
string(FIND "${last_error}" "file=${prefix}/lib/cedar/libcedar_vdb.so " loaded)
if(EXISTS ${stl}.vdb AND loaded EQUAL -1)
  message(FATAL_ERROR
          "consumer test: the consumer did not load ${prefix}/lib/cedar/libcedar_vdb.so:\n${last_error}")
endif()
if(NOT EXISTS ${stl})
  message(FATAL_ERROR "consumer test: no ${stl}")
endif()
file(SIZE ${stl} bytes)
if(bytes LESS 134)  # 80-byte header, 4-byte count, 50 bytes a triangle
  message(FATAL_ERROR "consumer test: ${stl} has ${bytes} bytes, not a binary STL of a triangle")
endif()
# The installed program works too, and finds its OpenVDB plugin next to itself (bin/../lib/cedar).
run("installed cedar" ${prefix}/bin/cedar --version)
message(STATUS "installed cedar: ${last_output}")
if(EXISTS ${stl}.vdb)
  if(NOT EXISTS ${prefix}/lib/cedar/libcedar_vdb.so)
    message(FATAL_ERROR "consumer test: the install has no lib/cedar/libcedar_vdb.so")
  endif()
  run("installed cedar info .vdb" ${CMAKE_COMMAND} -E env --unset=CEDAR_PLUGIN_DIR LD_DEBUG=files
      ${prefix}/bin/cedar info ${stl}.vdb)
  if(NOT last_output MATCHES "kind +cdr, 3-D")
    message(FATAL_ERROR "consumer test: installed cedar info ${stl}.vdb:\n${last_output}")
  endif()
  string(FIND "${last_error}" "file=${prefix}/lib/cedar/libcedar_vdb.so " loaded)
  if(loaded EQUAL -1)
    message(FATAL_ERROR "consumer test: the moved cedar did not load its own plugin:\n${last_error}")
  endif()
  # Without the plugin (an empty CEDAR_PLUGIN_DIR): a clear error, exit 1, nothing written.
  file(MAKE_DIRECTORY ${WORK_DIR}/no-plugins)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env CEDAR_PLUGIN_DIR=${WORK_DIR}/no-plugins
                          ${prefix}/bin/cedar convert ${stl}.vdb -o ${WORK_DIR}/again.vdb
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT rc EQUAL 1 OR NOT err MATCHES "no-plugins/libcedar_vdb.so" OR EXISTS ${WORK_DIR}/again.vdb)
    message(FATAL_ERROR "consumer test: without the plugin, cedar convert gave ${rc}: ${err}")
  endif()
  # The same for the consumer: CEDAR_PLUGIN_DIR still comes first, and alone.
  execute_process(COMMAND ${CMAKE_COMMAND} -E env CEDAR_PLUGIN_DIR=${WORK_DIR}/no-plugins
                          ${WORK_DIR}/build/consumer ${SOURCE_DIR}/examples/bracket.json
                          ${WORK_DIR}/again.stl
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(NOT rc EQUAL 1 OR NOT err MATCHES "not found \\(tried [^,;]*no-plugins/libcedar_vdb.so;"
     OR EXISTS ${WORK_DIR}/again.stl.vdb)
    message(FATAL_ERROR "consumer test: without the plugin, the consumer gave ${rc}: ${err}")
  endif()
endif()
