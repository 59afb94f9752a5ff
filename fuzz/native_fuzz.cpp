// libFuzzer target for the native file reader (SPEC §9, DESIGN "Reliability", docs/format.md):
// any input either decodes into an image or throws cedar::Error — never crashes, leaks, hangs or
// allocates what a header merely claims. A decoded image must encode to a file that decodes to
// the same image.
//
// Each input is tried three ways, so that mutations get past the checksums to the code behind
// them: (1) as it is; (2) with both checksums recomputed (and the payload recompressed when the
// bytes after the header still form a zstd frame); (3) with the bytes after the header taken as
// the uncompressed payload, compressed and sealed under the input's header.

#include <cstddef>
#include <cstdint>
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
  const auto payload = cedar::detail::native_payload(bytes, std::size_t{1} << 20);
  decode(cedar::detail::native_reseal(bytes, payload ? &*payload : nullptr));
  const std::vector<std::byte> raw(bytes.begin() + cedar::kNativeHeaderBytes, bytes.end());
  decode(cedar::detail::native_reseal(bytes, &raw));
  return 0;
}
