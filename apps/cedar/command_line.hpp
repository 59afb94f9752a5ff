#pragma once
// The command line shared by `cedar` (main.cpp) and `cedar-mpi` (apps/cedar-mpi/main.cpp): the
// subcommands, and one run of them that catches every failure and says how it ended, so that each
// program decides where the message goes (cedar-mpi prints it once, on rank 0; docs/mpi.md).

#include <string>

#include <CLI/CLI.hpp>

namespace cedar::cli {

/// Registers every subcommand on `app` (named `program`: "cedar", "cedar-mpi").
void add_commands(CLI::App& app, const std::string& program);

/// How one run of the command line ended.
struct Outcome {
  int status = 0;     ///< 0 done; 1 the work failed; 2 a usage error (DESIGN "Reliability")
  std::string error;  ///< what to print after "<program>: error: " (empty: nothing to print)
  std::string hint;   ///< a line to print after the error (usage errors: where the help is)
};

/// Parses argv and runs the chosen subcommand; --help and --version print and end with status 0.
/// Never throws: every failure is turned into an Outcome (control characters in messages escaped).
Outcome run_command_line(CLI::App& app, int argc, char** argv, const std::string& program);

/// "<program>: error: <error>\n" followed by the hint line, or "" when the outcome has no error.
std::string error_text(const std::string& program, const Outcome& outcome);

}  // namespace cedar::cli
