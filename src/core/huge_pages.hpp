#pragma once
// src/core: big arrays backed by transparent huge pages where the kernel offers them (Linux, THP
// in "madvise" mode, as on Debian by default). A multi-hundred-megabyte mesh or file buffer is
// otherwise filled 4 KiB page fault by page fault, which costs as much as computing it on a
// paravirtualised machine; with 2 MiB pages there are 512 times fewer. Only where the memory is
// touched first after the advice (a fresh reserve): it changes no value, only how pages come.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace cedar::detail {

/// Advises huge pages for the whole 2 MiB pages inside [data, data + bytes); a hint, never an
/// error (ignored where unsupported).
inline void advise_huge_pages(void* data, std::size_t bytes) noexcept {
#ifdef __linux__
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  if (data == nullptr || bytes < 4 * kHuge) return;
  const auto at = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t begin = (at + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (at + bytes) & ~(kHuge - 1);
  if (end > begin) (void)::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// v.resize(count) on fresh storage advised for huge pages first (v must be empty). The pages
/// are touched in parallel (inside the caller's arena) before the vector value-initialises them,
/// so that the kernel's clearing of fresh pages is not all done on one thread.
template <class T>
void resize_huge(std::vector<T>& v, std::size_t count) {
  static_assert(std::is_trivially_copyable_v<T>, "the storage is touched as bytes");
  v.reserve(count);
  const std::size_t bytes = count * sizeof(T);
  advise_huge_pages(v.data(), bytes);
  constexpr std::size_t kPage = 4096, kGrain = 512;  // 2 MiB a task
  auto* storage = reinterpret_cast<unsigned char*>(v.data());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (bytes + kPage - 1) / kPage, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t p = r.begin(); p != r.end(); ++p) storage[p * kPage] = 0;
                    });
  v.resize(count);
}

/// A fixed-size array of trivially copyable T for scratch of hundreds of megabytes, advised huge
/// pages and never initialised by a serial pass (std::vector::resize zeroes on one thread, after
/// resize_huge's parallel touch: 14–27 % of profiles were first-touch page clearing, and the
/// serial zeroing came on top). zeros(): zero-filled in parallel (inside the caller's arena), so
/// the kernel's clearing of the fresh pages is spread too; uninitialised(): the caller writes
/// every element it reads (in parallel, which is then the first touch).
template <class T>
class HugeArray {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_default_constructible_v<T>,
                "the storage is written as bytes");

 public:
  HugeArray() = default;
  static HugeArray uninitialised(std::size_t count) {
    HugeArray a;
    a.data_.reset(new T[count]);  // default-initialised: no value is written
    a.size_ = count;
    advise_huge_pages(a.data_.get(), count * sizeof(T));
    return a;
  }
  static HugeArray zeros(std::size_t count) {
    HugeArray a = uninitialised(count);
    constexpr std::size_t kPiece = std::size_t{2} << 20;  // bytes a task
    const std::size_t bytes = count * sizeof(T);
    auto* storage = reinterpret_cast<unsigned char*>(a.data_.get());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (bytes + kPiece - 1) / kPiece, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t p = r.begin(); p != r.end(); ++p) {
                          const std::size_t at = p * kPiece;
                          std::memset(storage + at, 0, std::min(kPiece, bytes - at));
                        }
                      });
    return a;
  }
  std::size_t size() const noexcept { return size_; }
  T* data() noexcept { return data_.get(); }
  const T* data() const noexcept { return data_.get(); }
  T& operator[](std::size_t k) noexcept { return data_[k]; }
  const T& operator[](std::size_t k) const noexcept { return data_[k]; }

 private:
  std::unique_ptr<T[]> data_;
  std::size_t size_ = 0;
};

}  // namespace cedar::detail
