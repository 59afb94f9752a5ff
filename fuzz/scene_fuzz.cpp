// libFuzzer target for the scene reader (SPEC §2, DESIGN "Reliability"): any input either parses
// into a shape that evaluates, or throws cedar::Error — never crashes, leaks or hangs.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <variant>

#include "cedar/error.hpp"
#include "cedar/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const cedar::AnyScene scene = cedar::parse_scene(text, "fuzz");
    std::visit(
        [](const auto& s) {
          using S = std::decay_t<decltype(s)>;
          constexpr int n = decltype(s.shape.bounds().box.lo)::size();
          (void)sizeof(S);
          cedar::IBox<n> box;
          for (int i = 0; i < n; ++i) box[i] = cedar::Interval(-1.0, 17.0);
          (void)s.shape.eval(box);
          (void)s.shape.tape().prune(box);
          (void)s.shape.bounds();
          (void)s.shape.describe();
        },
        scene);
  } catch (const cedar::Error&) {
  }
  return 0;
}
