add_executable(cedar_cli main.cpp scene_command.cpp make_command.cpp info_command.cpp dump_command.cpp check_command.cpp
                         convert_command.cpp render_command.cpp
                         experiment_command.cpp mesh_command.cpp output.cpp make_mesh.cpp
                         csg_command.cpp offset_command.cpp shell_command.cpp slice_command.cpp)
set_target_properties(cedar_cli PROPERTIES OUTPUT_NAME cedar RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(cedar_cli PRIVATE cedar cedar_experiments CLI11::CLI11 cedar_warnings)
# experiment_command.cpp finds experiments/plot.py in the source tree (or $CEDAR_PLOT_SCRIPT).
set_source_files_properties(experiment_command.cpp PROPERTIES COMPILE_DEFINITIONS
                            CEDAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
