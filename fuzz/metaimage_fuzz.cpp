// libFuzzer target for the metaimage reader (SPEC §9, include/cedar/io/nrrd.hpp): any input either
// decodes into an image or throws cedar::Error — never crashes, leaks, hangs or allocates what a
// header merely claims. A decoded image must export to a file that decodes to the same image.

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/nrrd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const cedar::AnyImage image = cedar::decode_metaimage(bytes, "fuzz");
    const std::vector<std::byte> again = cedar::encode_metaimage(image, {}, "fuzz");
    const cedar::AnyImage back = cedar::decode_metaimage(again, "again");
    const bool same = std::visit(
        [&](const auto& im) {
          using Image = std::decay_t<decltype(im)>;
          const Image* other = std::get_if<Image>(&back);
          return other != nullptr && *other == im;
        },
        image);
    if (!same) __builtin_trap();
  } catch (const cedar::Error&) {
  }
  return 0;
}
