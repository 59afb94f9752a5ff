// SPEC §7 [seed §5.2]: TIR → BMR. The TIR is first made binary by dilation (SPEC §6.6, to_bir:
// the 0-cells take the class of the ±1 cells that reach them first, ties by the seeded choice),
// then its boundary is extracted by seed Alg 10 (bir_to_mesh.cpp, with its connectivity rule).
// Both steps are deterministic for any thread count, so this one is too.

#include "cedar/convert.hpp"
#include "cedar/mesh_extract.hpp"

namespace cedar {

template <int n>
Mesh<n> to_mesh(const Tir<n>& tir, const MeshOptions& options) {
  ConvertOptions convert;
  convert.exec = options.exec;
  convert.seed = options.seed;
  return to_mesh<n>(to_bir<n>(tir, convert), options);
}

template Mesh<2> to_mesh<2>(const Tir<2>&, const MeshOptions&);
template Mesh<3> to_mesh<3>(const Tir<3>&, const MeshOptions&);
template Mesh<4> to_mesh<4>(const Tir<4>&, const MeshOptions&);

}  // namespace cedar
