// libFuzzer target for the STL reader (SPEC §9, DESIGN "Reliability",
// include/cedar/io/mesh_io.hpp): any input either decodes into a mesh or throws cedar::Error —
// never crashes, leaks, hangs or allocates what a triangle count merely claims. A decoded mesh has
// its indices in range and finite coordinates; written as binary STL and read back it is a fixed
// point: a second round trip changes nothing (the first may round to float and weld).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/mesh_io.hpp"
#include "mesh_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const cedar::Mesh<3> mesh = cedar::decode_stl(bytes, "fuzz");
    cedar::fuzz::check_valid(mesh);
    const cedar::Mesh<3> once = cedar::decode_stl(cedar::encode_stl(mesh), "once");
    const cedar::Mesh<3> twice = cedar::decode_stl(cedar::encode_stl(once), "twice");
    if (!cedar::fuzz::same(once, twice)) __builtin_trap();
    (void)cedar::check_mesh(mesh);
  } catch (const cedar::Error&) {
  }
  return 0;
}
