#pragma once
// DESIGN "Performance design": how a long call runs — on how many threads, with what progress
// report, and whether the caller may stop it. Every options struct of the library embeds one
// (ConvertOptions, MeshOptions, CheckOptions, ...), so that the same three knobs work the same
// way in every call, from C++, the CLI and Python.
//
// Results never depend on `threads`: work is split into pieces (chunks of the grid) whose
// results are combined in a fixed order.

#include <atomic>
#include <functional>

#include "cedar/error.hpp"

namespace cedar {

struct Exec {
  /// Worker threads; 0 = all the machine has. Values above kMaxThreads are clamped to it.
  int threads = 0;
  /// Called with the fraction done (0..1), never concurrently (under a lock), at most once per
  /// percent; keep it short. May be empty.
  std::function<void(double)> progress;
  /// When non-null and set to true (by any thread, e.g. a signal handler or a GUI), the call
  /// stops at its next piece of work and throws cedar::Cancelled. Nothing is written then.
  const std::atomic<bool>* cancel = nullptr;

  /// The most worker threads a call uses (oneTBB arenas of more threads than this only cost
  /// memory; an arena of 65 537 threads crashed oneTBB).
  static constexpr int kMaxThreads = 1024;

  /// threads clamped to 0..kMaxThreads (0 = the default arena).
  int effective_threads() const noexcept {
    return threads <= 0 ? 0 : threads > kMaxThreads ? kMaxThreads : threads;
  }
  bool cancelled() const noexcept { return cancel && cancel->load(std::memory_order_relaxed); }
};

/// Thrown by a call whose Exec::cancel was set.
struct Cancelled : Error {
  Cancelled() : Error("cancelled") {}
};

}  // namespace cedar
