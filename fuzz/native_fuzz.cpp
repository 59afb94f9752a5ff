// libFuzzer target for the native file reader (SPEC §9, DESIGN "Reliability", docs/format.md):
// any input either decodes into an image or throws cedar::Error — never crashes, leaks, hangs or
// allocates what a header merely claims. A decoded image must encode to a file that decodes to
// the same image.
//
// Each input is tried three ways, so that mutations get past the checksums to the code behind
// them: (1) as it is; (2) with the checksums recomputed (version 1: both, and the payload
// recompressed when the bytes after the header still form a zstd frame; version 2: every
// entry's, the index's and the header's); (3) with the bytes after the header taken as a
// version-1 payload, compressed and sealed under the input's header. A decoded image must give
// the same image again from both versions' encodings, and read_region of a corner of it the
// same cells (version-2 seeds: fuzz/corpus/native/v2_*.cedar).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/image.hpp"
#include "cedar/io/native.hpp"

namespace {

void decode(std::span<const std::byte> bytes) {
  try {
    const cedar::AnyImage image = cedar::decode_native(bytes, "fuzz");
    (void)cedar::decode_native_info(bytes, "fuzz");
    std::visit(
        [&](const auto& im) {
          constexpr int n = cedar::image_dimension<std::decay_t<decltype(im)>>;
          const std::vector<std::byte> again = cedar::encode_native<n>(im, "fuzz");
          if (!(cedar::decode_native(again, "again") == image)) __builtin_trap();
          const std::vector<std::byte> v1 = cedar::encode_native<n>(im, "fuzz", {1, {}});
          if (!(cedar::decode_native(v1, "again") == image)) __builtin_trap();
          // A corner box reaching one cell beyond the domain, from the input and from v1: a
          // region read checks a subset of what a whole read checks, so it must not fail here.
          constexpr std::int64_t side = n <= 2 ? 70 : n == 3 ? 20 : 6;
          cedar::CellBox box{std::vector<std::int64_t>(n, -1), std::vector<std::int64_t>(n)};
          for (int i = 0; i < n; ++i)
            box.hi[static_cast<std::size_t>(i)] = std::min<std::int64_t>(im.frame.size[i], side);
          try {
            const cedar::AnyImage a = cedar::decode_region(bytes, "fuzz", box).image;
            const cedar::AnyImage b = cedar::decode_region(v1, "fuzz", box).image;
            if (!(a == b)) __builtin_trap();
          } catch (const cedar::Error&) {
            __builtin_trap();
          }
        },
        image);
  } catch (const cedar::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  decode(bytes);
  if (size < cedar::kNativeHeaderBytes) return 0;
  const bool v2 = size >= 12 && data[10] == 2 && data[11] == 0;
  const auto payload =
      v2 ? std::nullopt : cedar::detail::native_payload(bytes, std::size_t{1} << 20);
  decode(cedar::detail::native_reseal(bytes, payload ? &*payload : nullptr));
  const std::vector<std::byte> raw(bytes.begin() + cedar::kNativeHeaderBytes, bytes.end());
  decode(cedar::detail::native_reseal(bytes, &raw));
  return 0;
}
