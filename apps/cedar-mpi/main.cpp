// cedar-mpi: cedar's command line under `mpirun -n P` (docs/mpi.md). `make` is split across the
// ranks by chunks (mpi_make.cpp) and rank 0 writes the same bytes `cedar make` writes; `check` is
// split by chunks too (mpi_check.cpp) and rank 0 prints the report `cedar check` prints; every
// other command runs on rank 0 alone. Only rank 0 prints: the other ranks' stdout and stderr go to
// /dev/null, and how their command ended reaches rank 0 (session.hpp), which reports the first
// failure once — "cedar-mpi: error: …", exit status non-zero, no output file.

#include <fcntl.h>
#include <mpi.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "cedar/io/files.hpp"
#include "command_line.hpp"
#include "session.hpp"

namespace {

void silence_output() {
  const int null = ::open("/dev/null", O_WRONLY);
  if (null < 0) return;
  std::fflush(stdout);
  std::fflush(stderr);
  ::dup2(null, 1);
  ::dup2(null, 2);
  ::close(null);
}

}  // namespace

int main(int argc, char** argv) {
  if (MPI_Init(&argc, &argv) != MPI_SUCCESS) {
    std::cerr << "cedar-mpi: error: MPI_Init failed\n";
    return 1;
  }
  const int rank = cedar::mpi::rank();
  if (rank != 0) silence_output();
  cedar::remove_temporary_files_on_signals();  // no *.tmp-* left by SIGINT / SIGTERM (issue 11)
  CLI::App app{
      "cedar-mpi: cedar's commands across MPI processes (mpirun -n P cedar-mpi make …; "
      "docs/mpi.md)"};
  cedar::cli::add_commands(app, "cedar-mpi");
  // `make` and `check` run on every rank (each computes or checks its chunks); any other command
  // on rank 0 alone.
  const std::string command = argc > 1 ? argv[1] : "";
  const bool split = command == "make" || command == "check";
  cedar::cli::Outcome own;
  if (rank == 0 || split) own = cedar::cli::run_command_line(app, argc, argv, "cedar-mpi");
  // A check's verdict (exit status 1, its report printed) is rank 0's, of the whole image; another
  // rank's judges its share only and prints nowhere.
  if (rank != 0 && command == "check" && own.status == 1 && own.error.empty()) own = {};
  const cedar::cli::Outcome outcome = cedar::mpi::finish(own);
  if (rank == 0) std::cerr << cedar::cli::error_text("cedar-mpi", outcome) << std::flush;
  cedar::mpi::barrier();
  MPI_Finalize();
  return rank == 0 ? outcome.status : 0;
}
