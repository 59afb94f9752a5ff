#pragma once
// The cedar command line: one file per subcommand, each registering itself on the app.

#include <CLI/CLI.hpp>

namespace cedar::cli {

/// Thrown by a command whose report was printed and whose outcome is a failure (exit status 1).
struct CheckFailed {};

void add_scene_command(CLI::App& app);
void add_make_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_dump_command(CLI::App& app);
void add_check_command(CLI::App& app);
void add_convert_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_mesh_command(CLI::App& app);
// Operations on images (issue 15).
void add_csg_command(CLI::App& app);
void add_offset_command(CLI::App& app);
void add_shell_command(CLI::App& app);
void add_slice_command(CLI::App& app);  // issue 16

}  // namespace cedar::cli
