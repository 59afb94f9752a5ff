// The failure of the lowest-numbered piece of parallel work, so that an error message does not
// depend on the order in which threads finish (resample, slice: "same input, same bytes out" holds
// for messages too).
#pragma once

#include <cstdint>
#include <limits>
#include <mutex>

namespace cedar::detail {

/// `Failure` has a `bool failed` member; offer() keeps the failure of the smallest piece index.
template <class Failure>
struct FirstFailure {
  std::mutex lock;
  std::int64_t piece = std::numeric_limits<std::int64_t>::max();
  Failure failure;
  void offer(std::int64_t k, const Failure& f) {
    if (!f.failed) return;
    const std::lock_guard<std::mutex> guard(lock);
    if (k < piece) {
      piece = k;
      failure = f;
    }
  }
};

}  // namespace cedar::detail
