// The cedar command-line tool. Errors print "cedar: error: …" on stderr; usage errors exit 2,
// failures of the work itself exit 1 (DESIGN "Reliability"). The commands live in
// command_line.cpp, shared with cedar-mpi (apps/cedar-mpi).

#include <iostream>

#include <CLI/CLI.hpp>

#include "cedar/io/files.hpp"
#include "command_line.hpp"

int main(int argc, char** argv) {
  cedar::remove_temporary_files_on_signals();  // no *.tmp-* left by SIGINT / SIGTERM (issue 11)
  CLI::App app{
      "cedar: certified clipped signed Euclidean distance representations (CDR) of shapes"};
  cedar::cli::add_commands(app, "cedar");
  const cedar::cli::Outcome outcome = cedar::cli::run_command_line(app, argc, argv, "cedar");
  std::cerr << cedar::cli::error_text("cedar", outcome);
  return outcome.status;
}
