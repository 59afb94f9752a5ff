add_executable(cedar_cli main.cpp scene_command.cpp make_command.cpp info_command.cpp dump_command.cpp check_command.cpp
                         convert_command.cpp)
set_target_properties(cedar_cli PROPERTIES OUTPUT_NAME cedar RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(cedar_cli PRIVATE cedar CLI11::CLI11 cedar_warnings)
