# cedar-mpi (-DCEDAR_MPI=ON, docs/mpi.md): cedar's commands under mpirun, `make` split across the
# ranks by chunks, and `check`. A separate program, so that `cedar` and its tests never initialise MPI.
find_package(MPI REQUIRED COMPONENTS CXX)

# The wire format alone (no MPI), for cedar-mpi and its decoder test (tests/mpi/wire_test.cpp).
add_library(cedar_mpi_wire STATIC wire.cpp)
# Headers only from apps/cedar (cli::Outcome) and src/core (bytes, index, window).
target_include_directories(cedar_mpi_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/apps/cedar ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cedar_mpi_wire PUBLIC cedar CLI11::CLI11 PRIVATE cedar_warnings)

add_executable(cedar_mpi main.cpp session.cpp mpi_make.cpp mpi_check.cpp)
set_target_properties(cedar_mpi PROPERTIES OUTPUT_NAME cedar-mpi
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(cedar_mpi PRIVATE cedar_mpi_wire cedar_cli_commands MPI::MPI_CXX
                      cedar_warnings)
