#pragma once
// The cedar command line: one file per subcommand, each registering itself on the app.

#include <CLI/CLI.hpp>

namespace cedar::cli {

void add_scene_command(CLI::App& app);

}  // namespace cedar::cli
