#pragma once
// The cedar command line: one file per subcommand, each registering itself on the app.

#include <CLI/CLI.hpp>

namespace cedar::cli {

void add_scene_command(CLI::App& app);
void add_make_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_dump_command(CLI::App& app);

}  // namespace cedar::cli
