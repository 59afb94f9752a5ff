// libFuzzer target for the OBJ reader (SPEC §9, DESIGN "Reliability",
// include/cedar/io/mesh_io.hpp): 3-D faces (any index form, negative indices, polygons) and 2-D
// lines. Any input either decodes into a mesh or throws cedar::Error — never crashes, leaks or
// hangs. A decoded mesh is valid (indices in range, finite coordinates), and OBJ round-trips it
// exactly (shortest decimals).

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
    const cedar::Mesh<n> mesh = cedar::decode_obj<n>(bytes, "fuzz");
    cedar::fuzz::check_valid(mesh);
    const cedar::Mesh<n> again = cedar::decode_obj<n>(cedar::encode_obj(mesh), "again");
    if (!cedar::fuzz::same(mesh, again)) __builtin_trap();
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
