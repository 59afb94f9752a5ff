# Issue 17 item 3: cedar-mpi (apps/cedar-mpi, docs/mpi.md), registered only with -DCEDAR_MPI=ON
# (the release preset; OpenMPI and the sanitizers do not mix). Label `mpi`.
#   wire_test      the wire format's encoders and strict decoders (no MPI)
#   mpi_make_test  `mpirun -n P cedar-mpi make …` is cmp-identical to `cedar make …`, P = 1, 2, 3
#   mpi_check_test `mpirun -n P cedar-mpi check …` prints what `cedar check …` prints, P = 1, 2, 3
find_program(CEDAR_MPIRUN NAMES mpirun mpiexec REQUIRED)

cedar_test(wire_test SOURCES mpi/wire_test.cpp LABELS mpi LIBS cedar_mpi_wire)

cedar_test(mpi_make_test SOURCES mpi/mpi_make_test.cpp)
target_compile_definitions(mpi_make_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>"
                           CEDAR_MPI_PATH="$<TARGET_FILE:cedar_mpi>" CEDAR_MPIRUN="${CEDAR_MPIRUN}")
add_dependencies(mpi_make_test cedar_cli cedar_mpi)
cedar_test(mpi_check_test SOURCES mpi/mpi_check_test.cpp)
target_compile_definitions(mpi_check_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>"
                           CEDAR_MPI_PATH="$<TARGET_FILE:cedar_mpi>" CEDAR_MPIRUN="${CEDAR_MPIRUN}")
add_dependencies(mpi_check_test cedar_cli cedar_mpi)
# gtest_discover_tests cannot pass list-valued properties (see cedar_test): the labels and the
# environment (OpenMPI refuses to run as root without these, as CI does) are set by a script
# ctest includes after the discovered tests.
set(_mpi_script ${CMAKE_CURRENT_BINARY_DIR}/mpi_make_test_properties.cmake)
file(WRITE ${_mpi_script}
     "foreach(t IN LISTS mpi_make_test_TESTS mpi_check_test_TESTS)\n"
     "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"unit;mpi\" ENVIRONMENT\n"
     "    \"OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1\")\n"
     "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_mpi_script})
