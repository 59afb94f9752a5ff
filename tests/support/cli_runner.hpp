#pragma once
// Runs the cedar command line (CEDAR_CLI_PATH) through /bin/sh and captures what it printed: for
// the command-line tests (tests/cli_test.cpp, tests/cli/).

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace cedar::test {

struct CliResult {
  int status;      ///< the exit status, or -1 when the process did not exit
  int signal = 0;  ///< the signal that ended it, or 0
  std::string out;
  std::string err;
};

inline std::string slurp_file(const std::filesystem::path& p) {
  std::string s;
  if (FILE* f = std::fopen(p.c_str(), "rb")) {
    std::array<char, 4096> buf;
    std::size_t k;
    while ((k = std::fread(buf.data(), 1, buf.size(), f)) > 0) s.append(buf.data(), k);
    std::fclose(f);
  }
  return s;
}

/// Runs a shell command line, capturing its stdout and stderr (run_cli; cedar-mpi's tests run
/// mpirun with it).
inline CliResult run_shell(const std::string& command) {
  static std::atomic<int> counter{0};
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("cedar_cli_run_" + std::to_string(::getpid()) + "_" + std::to_string(counter.fetch_add(1)));
  std::filesystem::create_directories(dir);
  const auto out = dir / "out", err = dir / "err";
  // Braces: the redirections take everything the fragment runs (a pipe, a `wait`).
  const std::string cmd = "{ " + command + " ; } >" + out.string() + " 2>" + err.string();
  const int rc = std::system(cmd.c_str());
  CliResult r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, WIFSIGNALED(rc) ? WTERMSIG(rc) : 0,
              slurp_file(out), slurp_file(err)};
  // sh reports a child killed by signal s as exit status 128 + s.
  if (r.status > 128 && r.status < 128 + 65) r.signal = r.status - 128;
  std::filesystem::remove_all(dir);
  return r;
}

/// Runs `prefix cedar args` (shell fragments: prefix may set limits or start a background job,
/// args may pipe the output on or `wait`), capturing the fragment's stdout and stderr.
inline CliResult run_cli(const std::string& args, const std::string& prefix = "") {
  return run_shell(prefix + " " + std::string(CEDAR_CLI_PATH) + " " + args);
}

}  // namespace cedar::test
