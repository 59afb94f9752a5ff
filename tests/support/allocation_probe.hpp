#pragma once
// DESIGN "Reliability": readers never allocate what a header merely claims. This probe replaces
// the global operator new / delete of the test executable that includes it (include it from
// exactly one source file per executable) and reports the largest single allocation made while
// a callable runs — the readers' tests feed headers claiming huge counts and check it stays small.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace cedar::test::probe_detail {
inline std::atomic<bool> active{false};
inline std::atomic<std::size_t> largest{0};

inline void* allocate(std::size_t bytes) {
  if (active.load(std::memory_order_relaxed)) {
    std::size_t seen = largest.load(std::memory_order_relaxed);
    while (bytes > seen && !largest.compare_exchange_weak(seen, bytes, std::memory_order_relaxed)) {
    }
  }
  return std::malloc(bytes == 0 ? 1 : bytes);
}
}  // namespace cedar::test::probe_detail

[[gnu::noinline]] void* operator new(std::size_t bytes) {
  if (void* p = cedar::test::probe_detail::allocate(bytes)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t bytes) {
  if (void* p = cedar::test::probe_detail::allocate(bytes)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new(std::size_t bytes, const std::nothrow_t&) noexcept {
  return cedar::test::probe_detail::allocate(bytes);
}
[[gnu::noinline]] void* operator new[](std::size_t bytes, const std::nothrow_t&) noexcept {
  return cedar::test::probe_detail::allocate(bytes);
}
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

namespace cedar::test {

/// Runs f with the probe on; returns the largest single allocation it made.
template <class F>
std::size_t largest_allocation(F&& f) {
  probe_detail::largest.store(0);
  probe_detail::active.store(true);
  try {
    f();
  } catch (...) {
    probe_detail::active.store(false);
    throw;
  }
  probe_detail::active.store(false);
  return probe_detail::largest.load();
}

}  // namespace cedar::test
