// libFuzzer target for the 3MF reader (issue 13, src/io/threemf.cpp, include/cedar/io/mesh_io.hpp):
// any input either decodes into a mesh or throws cedar::Error — never crashes, leaks or hangs. A
// decoded mesh has its indices in range and finite coordinates, and written as 3MF and read back it
// is a fixed point (the first round trip may round to float). Seeds in corpus/threemf.

#include <cstddef>
#include <cstdint>
#include <span>

#include "cedar/error.hpp"
#include "cedar/io/mesh_io.hpp"
#include "mesh_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const cedar::Mesh<3> mesh = cedar::decode_3mf(bytes, "fuzz");
    cedar::fuzz::check_valid(mesh);
    const cedar::Mesh<3> once = cedar::decode_3mf(cedar::encode_3mf(mesh), "once");
    const cedar::Mesh<3> twice = cedar::decode_3mf(cedar::encode_3mf(once), "twice");
    if (!cedar::fuzz::same(once, twice)) __builtin_trap();
  } catch (const cedar::Error&) {
  }
  return 0;
}
