# The commands as a library (command_line.hpp), shared by `cedar` (main.cpp) and `cedar-mpi`
# (apps/cedar-mpi, -DCEDAR_MPI=ON). make_command.cpp converts through make_hook.hpp, which each
# program implements: make_hook.cpp (in this process) is linked into `cedar` only; likewise
# check_command.cpp's check_hook.hpp (check_hook.cpp).
add_library(cedar_cli_commands STATIC command_line.cpp scene_command.cpp make_command.cpp
                                      info_command.cpp dump_command.cpp check_command.cpp
                                      convert_command.cpp render_command.cpp
                                      experiment_command.cpp mesh_command.cpp output.cpp
                                      make_mesh.cpp csg_command.cpp offset_command.cpp
                                      shell_command.cpp slice_command.cpp)
target_include_directories(cedar_cli_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cedar_cli_commands PUBLIC cedar cedar_experiments CLI11::CLI11
                      PRIVATE cedar_warnings)
# experiment_command.cpp finds experiments/plot.py in the source tree (or $CEDAR_PLOT_SCRIPT).
set_source_files_properties(experiment_command.cpp PROPERTIES COMPILE_DEFINITIONS
                            CEDAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(cedar_cli main.cpp make_hook.cpp check_hook.cpp)
set_target_properties(cedar_cli PROPERTIES OUTPUT_NAME cedar RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(cedar_cli PRIVATE cedar_cli_commands cedar_warnings)
