// libFuzzer target for the PLY reader (SPEC §9, DESIGN "Reliability",
// include/cedar/io/mesh_io.hpp): ASCII and binary little/big-endian, 3-D faces and 2-D edges. Any
// input either decodes into a mesh or throws cedar::Error — never crashes, leaks, hangs or
// allocates what an element count merely claims. A decoded mesh is valid (indices in range, finite
// coordinates, attributes one per vertex / simplex); written as binary PLY and read back it is a
// fixed point after one round trip (the first may round coordinates to float32).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/mesh_io.hpp"
#include "mesh_fuzz.hpp"

namespace {

template <int n>
void run(std::span<const std::byte> bytes) {
  try {
    const cedar::Mesh<n> mesh = cedar::decode_ply<n>(bytes, "fuzz");
    cedar::fuzz::check_valid(mesh);
    const cedar::Mesh<n> once = cedar::decode_ply<n>(cedar::encode_ply(mesh), "once");
    const cedar::Mesh<n> twice = cedar::decode_ply<n>(cedar::encode_ply(once), "twice");
    if (!cedar::fuzz::same(once, twice)) __builtin_trap();
  } catch (const cedar::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  run<3>(bytes);
  run<2>(bytes);
  return 0;
}
