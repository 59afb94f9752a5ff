#pragma once
// The MPI side of cedar-mpi (docs/mpi.md "Protocol"): this process's rank, point-to-point
// messages to and from rank 0, and the end of a run, at which every rank other than 0 sends
// rank 0 one end message (how its command ended) and rank 0 receives all of them — whatever it
// was doing — so that an error on any rank reaches the user once, from rank 0.

#include <cstddef>
#include <span>
#include <stdexcept>
#include <vector>

#include "command_line.hpp"

namespace cedar::mpi {

/// Another rank failed, or sent what rank 0 refuses: "rank r: <its message>". Not a cedar::Error,
/// so that the command does not prefix it with its own input file (cli::naming_file).
struct RankFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int rank() noexcept;
int ranks() noexcept;

/// Sends a message without waiting for it to arrive (at most a few dozen in flight: posting
/// more waits for the oldest). Messages to one destination arrive in the order posted.
void post(int destination, int tag, std::vector<std::byte> message);
/// Waits until every posted message has been delivered.
void flush();
/// The next message from `source` (any tag, in the order sent), and its tag; the message is
/// held in `buffer` (grown as needed, reused by the caller from one message to the next).
std::span<const std::byte> receive(int source, int& tag, std::vector<std::byte>& buffer);

/// Whether a message from `source` has arrived (receive() then takes it without waiting).
bool has_message(int source);
/// Waits, sleeping, until a message from some rank has arrived; returns that rank.
int wait_for_any();

/// Rank 0: rank `source`'s end message came where other messages were due (its chunks, its check
/// parts): recorded (it is the rank's last, so finish() does not wait for another), and what to
/// report — the rank's own error, or that it ended without sending them.
std::string early_end(int source, std::span<const std::byte> message);

/// Rank 0: rank `source`'s end message was received (by the make hook, in place of its chunks).
void end_received(int source, const cli::Outcome& outcome);

/// Ends the run: a rank other than 0 sends `own` and returns it; rank 0 receives the end message
/// of every rank that has not sent it yet, discarding what comes before it, and returns the
/// outcome to report: its own when it failed, else the first failure of another rank (its error
/// prefixed with "rank r: "), else success.
cli::Outcome finish(const cli::Outcome& own);

/// Waits, sleeping, until every rank has called it (before MPI_Finalize, which would wait for the
/// slowest rank — rank 0 writing the file — polling at full speed).
void barrier();

}  // namespace cedar::mpi
