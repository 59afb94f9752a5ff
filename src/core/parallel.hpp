#pragma once
// src/core: the parallel loops of the library (oneTBB), driven by one Exec (include/cedar/
// exec.hpp): an arena of Exec::threads workers, a loop over independent pieces of work (chunks)
// reporting progress as pieces finish and stopping when the caller cancels. Each piece writes
// only its own output, so results do not depend on the number of threads.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cedar/exec.hpp"

namespace cedar::detail {

/// Runs f() inside a task arena of exec.effective_threads() workers (0: the default arena) and
/// returns what f returns.
template <class F>
decltype(auto) in_arena(const Exec& exec, F&& f) {
  const int threads = exec.effective_threads();
  if (threads > 0) {
    tbb::task_arena arena(threads);
    return arena.execute(std::forward<F>(f));
  }
  return f();
}

/// Throws cedar::Cancelled when the caller asked to stop.
inline void throw_if_cancelled(const Exec& exec) {
  if (exec.cancelled()) throw Cancelled();
}

/// Reports progress as pieces of work finish: at most once per percent, never concurrently.
class ProgressCounter {
 public:
  ProgressCounter(const Exec& exec, std::int64_t total) : exec_(exec), total_(total) {}
  /// One more piece done (thread-safe).
  void step(std::int64_t pieces = 1) {
    const std::int64_t finished = done_ += pieces;
    if (!exec_.progress || total_ <= 0) return;
    const std::int64_t percent = finished * 100 / total_;
    const std::lock_guard<std::mutex> lock(lock_);
    if (percent > reported_) {
      reported_ = percent;
      exec_.progress(static_cast<double>(finished) / static_cast<double>(total_));
    }
  }

 private:
  const Exec& exec_;
  std::int64_t total_;
  std::atomic<std::int64_t> done_{0};
  std::mutex lock_;
  std::int64_t reported_ = -1;
};

/// Calls body(k) for every k in [0, count) in parallel (inside the caller's arena), reporting
/// progress as pieces finish. When the caller cancels, the remaining pieces are skipped and
/// cedar::Cancelled is thrown after the loop. body must not throw (record failures and throw
/// afterwards, in a deterministic order).
template <class Body>
void parallel_chunks(std::int64_t count, const Exec& exec, Body&& body) {
  ProgressCounter progress(exec, count);
  std::atomic<bool> stopped{false};
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, count, 1),
                    [&](const tbb::blocked_range<std::int64_t>& r) {
                      for (std::int64_t k = r.begin(); k < r.end(); ++k) {
                        if (exec.cancelled()) {
                          stopped = true;
                          return;
                        }
                        body(k);
                        progress.step();
                      }
                    });
  if (stopped) throw Cancelled();
}

/// parallel_chunks inside an arena of exec's threads.
template <class Body>
void parallel_chunks_in_arena(std::int64_t count, const Exec& exec, Body&& body) {
  in_arena(exec, [&] { parallel_chunks(count, exec, std::forward<Body>(body)); });
}

}  // namespace cedar::detail
