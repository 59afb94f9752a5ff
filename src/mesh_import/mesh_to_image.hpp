#pragma once
// The hierarchical path of mesh_to_image.cpp (chunk → tile → sub-block → cell), which to_cdr,
// to_tir and to_bir of a closed mesh no longer take (scan_convert.hpp computes the same values
// faster): kept as the oracle of tests/mesh_import/scan_convert_test.cpp. Thickened solids always
// take it. Arguments and results as for to_cdr_with_stats etc. (include/cedar/mesh_import.hpp).

#include "cedar/mesh_import.hpp"

namespace cedar::mesh_import {

MeshConverted<Cdr<3>> to_cdr_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const Quant& quant, const ConvertOptions& options = {},
                                          const MeshSolid& solid = {});
MeshConverted<Tir<3>> to_tir_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const ConvertOptions& options = {},
                                          const MeshSolid& solid = {});
MeshConverted<Bir<3>> to_bir_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const ConvertOptions& options = {},
                                          const MeshSolid& solid = {});

}  // namespace cedar::mesh_import
