// cedar-mpi's ranks and messages (session.hpp, docs/mpi.md "Protocol").

#include "session.hpp"

#include <mpi.h>

#include <cstdint>
#include <optional>
#include <string>

#include "cedar/error.hpp"
#include "wire.hpp"

namespace cedar::mpi {
namespace {

// Rank 0: the end message of each rank, once received.
std::vector<std::optional<cli::Outcome>>& ends() {
  static std::vector<std::optional<cli::Outcome>> e(static_cast<std::size_t>(ranks()));
  return e;
}

}  // namespace

int rank() noexcept {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int ranks() noexcept {
  int p = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

void send(int destination, int tag, std::span<const std::byte> message) {
  if (message.size() > static_cast<std::size_t>(INT32_MAX))
    throw Error("cedar-mpi: a message of " + std::to_string(message.size()) + " bytes is too long");
  MPI_Send(message.data(), static_cast<int>(message.size()), MPI_BYTE, destination, tag,
           MPI_COMM_WORLD);
}

std::vector<std::byte> receive(int source, int& tag) {
  MPI_Status status;
  MPI_Probe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
  int bytes = 0;
  MPI_Get_count(&status, MPI_BYTE, &bytes);
  std::vector<std::byte> message(static_cast<std::size_t>(bytes));
  MPI_Recv(message.data(), bytes, MPI_BYTE, source, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  tag = status.MPI_TAG;
  return message;
}

void end_received(int source, const cli::Outcome& outcome) {
  ends()[static_cast<std::size_t>(source)] = outcome;
}

cli::Outcome finish(const cli::Outcome& own) {
  if (rank() != 0) {
    send(0, kTagEnd, encode_end(own));
    return own;
  }
  cli::Outcome report = own;
  for (int source = 1; source < ranks(); ++source) {
    std::optional<cli::Outcome>& end = ends()[static_cast<std::size_t>(source)];
    while (!end) {
      int tag = 0;
      const std::vector<std::byte> message = receive(source, tag);
      if (tag != kTagEnd) continue;  // chunks of a make that rank 0 did not finish
      try {
        end = decode_end(message);
      } catch (const Error& e) {
        end = cli::Outcome{1, e.what(), ""};
      }
    }
    if (report.status == 0 && end->status != 0) {
      report = *end;
      report.error =
          "rank " + std::to_string(source) + ": " +
          (report.error.empty() ? "failed (exit status " + std::to_string(report.status) + ")"
                                : report.error);
    }
  }
  return report;
}

}  // namespace cedar::mpi
