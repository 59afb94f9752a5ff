// cedar-mpi's ranks and messages (session.hpp, docs/mpi.md "Protocol").

#include "session.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <thread>

#include "cedar/error.hpp"
#include "wire.hpp"

namespace cedar::mpi {
namespace {

// OpenMPI's blocking calls poll the network at full speed while they wait: a rank waiting for
// another (rank 1 for rank 0 to finish its own chunks, rank 0 for rank 1's) would take a core
// from the ranks still computing. Waits poll with MPI_Test / MPI_Iprobe and sleep in between,
// from 20 µs up to 2 ms (docs/mpi.md "Protocol").
class Backoff {
 public:
  void wait() {
    std::this_thread::sleep_for(std::chrono::microseconds(pause_));
    pause_ = std::min(pause_ * 2, 2000);
  }

 private:
  int pause_ = 20;
};

void wait_for(MPI_Request& request) {
  Backoff backoff;
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    backoff.wait();
  }
}

// Messages posted and not yet delivered (MPI_Isend), oldest first, at most kWindow: the sender
// encodes the next chunks while the earlier ones travel.
constexpr std::size_t kWindow = 32;
struct Posted {
  MPI_Request request;
  std::vector<std::byte> message;
};
std::deque<Posted>& in_flight() {
  static std::deque<Posted> q;
  return q;
}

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

void post(int destination, int tag, std::vector<std::byte> message) {
  if (message.size() > static_cast<std::size_t>(INT32_MAX))
    throw Error("cedar-mpi: a message of " + std::to_string(message.size()) + " bytes is too long");
  std::deque<Posted>& q = in_flight();
  if (q.size() >= kWindow) {
    wait_for(q.front().request);
    q.pop_front();
  }
  q.push_back({MPI_REQUEST_NULL, std::move(message)});
  Posted& p = q.back();  // deque: references stay valid when elements are added at the ends
  MPI_Isend(p.message.data(), static_cast<int>(p.message.size()), MPI_BYTE, destination, tag,
            MPI_COMM_WORLD, &p.request);
}

void flush() {
  std::deque<Posted>& q = in_flight();
  for (; !q.empty(); q.pop_front()) wait_for(q.front().request);
}

std::span<const std::byte> receive(int source, int& tag, std::vector<std::byte>& buffer) {
  MPI_Status status;
  Backoff backoff;
  for (int found = 0;;) {
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &found, &status);
    if (found) break;
    backoff.wait();
  }
  int bytes = 0;
  MPI_Get_count(&status, MPI_BYTE, &bytes);
  // One buffer for all messages: a fresh one per chunk would be mapped and faulted in anew.
  if (buffer.size() < static_cast<std::size_t>(bytes))
    buffer.resize(static_cast<std::size_t>(bytes));
  MPI_Recv(buffer.data(), bytes, MPI_BYTE, source, status.MPI_TAG, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  tag = status.MPI_TAG;
  return std::span<const std::byte>(buffer.data(), static_cast<std::size_t>(bytes));
}

bool has_message(int source) {
  int found = 0;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &found, MPI_STATUS_IGNORE);
  return found != 0;
}

int wait_for_any() {
  MPI_Status status;
  Backoff backoff;
  for (int found = 0;;) {
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &found, &status);
    if (found) return status.MPI_SOURCE;
    backoff.wait();
  }
}

void end_received(int source, const cli::Outcome& outcome) {
  ends()[static_cast<std::size_t>(source)] = outcome;
}

std::string early_end(int source, std::span<const std::byte> message) {
  cli::Outcome end;
  try {
    end = decode_end(message);
  } catch (const Error& e) {
    end = {1, e.what(), ""};
  }
  end_received(source, end);
  if (end.status == 0)
    return "ended its command without sending what was due (do all ranks run the same command?)";
  return end.error.empty() ? "failed (exit status " + std::to_string(end.status) + ")" : end.error;
}

void barrier() {
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  wait_for(request);
}

cli::Outcome finish(const cli::Outcome& own) {
  if (rank() != 0) {
    post(0, kTagEnd, encode_end(own));
    flush();
    return own;
  }
  cli::Outcome report = own;
  std::vector<std::byte> buffer;
  for (int source = 1; source < ranks(); ++source) {
    std::optional<cli::Outcome>& end = ends()[static_cast<std::size_t>(source)];
    while (!end) {
      int tag = 0;
      const std::span<const std::byte> message = receive(source, tag, buffer);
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
