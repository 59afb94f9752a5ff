# The Python module `cedar` (issue 10 part 4; docs/python.md): pybind11 from Debian
# (pybind11-dev, python3-dev), built into build/<preset>/python/cedar/ — the compiled extension
# _cedar and __init__.py — so that PYTHONPATH=build/<preset>/python makes `import cedar` work.
# Debian's numpy, matplotlib and pytest load only under /usr/bin/python3, so that is the Python
# the module is built for and tested with. Tests: tests/python/ (label python) and
# examples/python/ (examples.python).
option(CEDAR_BUILD_PYTHON "Build the Python module (needs pybind11-dev and python3-dev)" ON)
if(NOT CEDAR_BUILD_PYTHON OR CEDAR_SANITIZE OR CEDAR_BUILD_FUZZ)
  return()  # a sanitised extension cannot load into an uninstrumented Python
endif()

if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()

set(CEDAR_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python module: not built (pybind11-dev or python3-dev is absent); its tests "
                 "are skipped")
  if(CEDAR_BUILD_TESTS)
    add_test(NAME python.skipped
             COMMAND sh -c "echo 'SKIP: pybind11-dev or python3-dev was absent when cedar was configured; install them (scripts/install-deps.sh) and reconfigure'; exit 77")
    set_tests_properties(python.skipped PROPERTIES LABELS "unit;python" SKIP_RETURN_CODE 77)
  endif()
  return()
endif()
message(STATUS "Python module: ${CEDAR_PYTHON_DIR}/cedar for ${Python_EXECUTABLE} "
               "(pybind11 ${pybind11_VERSION})")

pybind11_add_module(cedar_python MODULE NO_EXTRAS cedar_module.cpp bind_mesh_import.cpp
                    bind_operations.cpp bind_slices.cpp bind_mesh_bound.cpp)
set_target_properties(cedar_python PROPERTIES OUTPUT_NAME _cedar
                      LIBRARY_OUTPUT_DIRECTORY ${CEDAR_PYTHON_DIR}/cedar)
target_link_libraries(cedar_python PRIVATE cedar cedar_warnings)
# The module registers the OpenVDB plugin's directory relative to its own file (the build tree's
# python/cedar → lib/cedar), so a build tree that was moved still finds the plugin
# (docs/python.md; the loader's rule 2, src/io/plugin_loader.hpp).
if(CEDAR_HAVE_OPENVDB)
  file(RELATIVE_PATH _cedar_module_plugin_dir ${CEDAR_PYTHON_DIR}/cedar ${CEDAR_PLUGIN_BUILD_DIR})
  target_compile_definitions(cedar_python PRIVATE
                             CEDAR_MODULE_PLUGIN_DIR="${_cedar_module_plugin_dir}")
endif()
configure_file(cedar/__init__.py ${CEDAR_PYTHON_DIR}/cedar/__init__.py COPYONLY)

if(CEDAR_BUILD_TESTS AND TARGET cedar_cli)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE _cedar_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  set(_env PYTHONPATH=${CEDAR_PYTHON_DIR} CEDAR_CLI=$<TARGET_FILE:cedar_cli>
      CEDAR_SOURCE_DIR=${PROJECT_SOURCE_DIR} CEDAR_HAVE_OPENVDB=${CEDAR_HAVE_OPENVDB} MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1)
  file(GLOB _cedar_pytests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(test_file IN LISTS _cedar_pytests)
    get_filename_component(name ${test_file} NAME_WE)
    if(_cedar_pytest_missing)
      add_test(NAME python.${name}
               COMMAND sh -c "echo 'SKIP: ${Python_EXECUTABLE} cannot import pytest and numpy (python3-pytest, python3-numpy)'; exit 77")
    else()
      add_test(NAME python.${name}
               COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                       --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-${name} ${test_file})
    endif()
    set_tests_properties(python.${name} PROPERTIES LABELS "unit;python" SKIP_RETURN_CODE 77
                         ENVIRONMENT "${_env}")
  endforeach()
  # examples/python/make_plot_mesh.py: a CDR, a slice plotted next to the exact distance, a mesh.
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/example)
  add_test(NAME examples.python
           COMMAND sh -c [=[
             rm -rf "$3" && "$1" "$2" "$3" || exit 1
             for f in "$3/ball_slice.png"; do
               printf '\211PNG\r\n\032\n' | cmp -s -n 8 - "$f" || { echo "not a PNG: $f"; exit 1; }
             done
             test -s "$3/ball.stl" || { echo "no STL: $3/ball.stl"; exit 1; }]=]
           example_python ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/make_plot_mesh.py
           ${_out})
  set_tests_properties(examples.python PROPERTIES LABELS "unit;python" ENVIRONMENT "${_env}")
endif()
