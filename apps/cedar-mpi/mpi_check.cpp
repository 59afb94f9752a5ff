// check_hook.hpp across MPI ranks (linked into `cedar-mpi`; docs/mpi.md "check"). Every rank
// reads the image and scans the chunks k with k mod P = rank of each check; the ranks other than
// 0 send rank 0 their parts of each scan (wire.hpp CheckParts), and rank 0 merges every rank's
// parts — the counts, then the chunks in chunk order (detail::scan_chunks) — into the report one
// process makes: the same counts, worst cells and floating-point slack sums, to the bit, for
// every P. The check's verdict is rank 0's; the other ranks' reports (of their share) print
// nowhere.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "cedar/error.hpp"
#include "check_hook.hpp"
#include "session.hpp"
#include "wire.hpp"

namespace cedar::cli {

void split_check(CheckOptions& options, const std::string& check) {
  const int me = mpi::rank(), count = mpi::ranks();
  if (count == 1) return;
  options.chunk_filter = [me, count](std::int64_t k) { return k % count == me; };
  options.exchange_parts = [me, count, check](std::vector<CheckPart> mine) {
    if (me != 0) {
      mpi::post(0, mpi::kTagCheckParts, mpi::encode_check_parts({check, mine}));
      mpi::flush();
      return mine;  // this rank's share: its report prints nowhere
    }
    std::vector<CheckPart> every = std::move(mine);
    std::vector<std::byte> buffer;
    for (int source = 1; source < count; ++source) {
      const std::string from = "rank " + std::to_string(source) + ": ";
      int tag = 0;
      const std::span<const std::byte> m = mpi::receive(source, tag, buffer);
      if (tag == mpi::kTagEnd) throw mpi::RankFailed(from + mpi::early_end(source, m));
      if (tag != mpi::kTagCheckParts) {
        throw mpi::RankFailed(from + "sent a message with tag " + std::to_string(tag) +
                              " where its check parts were due (do all ranks run the same "
                              "command?)");
      }
      mpi::CheckParts theirs;
      try {
        theirs = mpi::decode_check_parts(m);
      } catch (const Error& e) {
        throw mpi::RankFailed(from + e.what());
      }
      if (theirs.check != check) {
        throw mpi::RankFailed(from + "check-parts message: the parts of check '" + theirs.check +
                              "' where those of '" + check +
                              "' were due (do all ranks run the same command?)");
      }
      // Its counts once, first, then its chunks (k mod P = its rank) in increasing order.
      for (std::size_t j = 0; j < theirs.parts.size(); ++j) {
        const std::int64_t k = theirs.parts[j].chunk;
        const bool ok =
            j == 0 ? k == -1 : k >= 0 && k % count == source && k > theirs.parts[j - 1].chunk;
        if (!ok) {
          throw mpi::RankFailed(from + "check-parts message: part " + std::to_string(j) +
                                ": chunk " + std::to_string(k) +
                                (j == 0 ? " where the counts (chunk -1) were due"
                                        : " is not the next of its chunks"));
        }
        every.push_back(std::move(theirs.parts[j]));
      }
    }
    return every;
  };
}

}  // namespace cedar::cli
