#pragma once
// src/core: big arrays backed by transparent huge pages where the kernel offers them (Linux, THP
// in "madvise" mode, as on Debian by default). A multi-hundred-megabyte mesh or file buffer is
// otherwise filled 4 KiB page fault by page fault, which costs as much as computing it on a
// paravirtualised machine; with 2 MiB pages there are 512 times fewer. Only where the memory is
// touched first after the advice (a fresh reserve): it changes no value, only how pages come.

#include <cstddef>
#include <cstdint>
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

/// v.resize(count) on fresh storage advised for huge pages first (v must be empty).
template <class T>
void resize_huge(std::vector<T>& v, std::size_t count) {
  v.reserve(count);
  advise_huge_pages(v.data(), count * sizeof(T));
  v.resize(count);
}

}  // namespace cedar::detail
