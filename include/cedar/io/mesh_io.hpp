#pragma once
// SPEC §9 (interchange), §7 (the meshes): boundary meshes in the usual exchange formats.
//
//   STL  write: binary, 3-D.  read: binary and ASCII, 3-D; identical vertices welded.
//   PLY  write: binary little-endian; 3-D faces, 2-D edges (z = 0); vertex colours, scalars.
//        read: ASCII, binary little- and big-endian.
//   OBJ  write: 3-D `f` triangles, 2-D `l` segments (z = 0), shortest round-trip decimals.
//        read: v; f (fan-triangulated) or l; i, i/j, i//k, i/j/k, negative (relative) indices.
//   SVG  write only: 2-D polylines, y axis up, over an optional cell grid and cell values.
//
// docs/decisions.md ("## Mesh files") records the choices: float32 coordinates in the binary
// formats, the PLY property names, how 2-D meshes are stored, which OBJ statements are ignored.
//
// Readers are hardened like the native reader (SPEC §9, DESIGN "Reliability"): every count is
// checked against the limits below and against the bytes left in the file before anything is
// allocated, every index is range-checked, non-finite coordinates are rejected, and each
// cedar::Error names the source, the place (line or byte offset) and the problem
// ("m.ply: line 7: element vertex: count 9999999999 needs at least 119999999988 bytes, the file
// has 301 after the header"). Writers are atomic (src/io/atomic_file.hpp) and deterministic: the
// same mesh always gives the same bytes.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/error.hpp"
#include "cedar/frame.hpp"
#include "cedar/mesh.hpp"
#include "cedar/tir.hpp"

namespace cedar {

/// Limits of every mesh reader: more vertices or simplices than this is rejected before any
/// allocation (a vertex costs 8·n bytes in memory, a simplex 4·n).
inline constexpr std::int64_t kMaxMeshVertices = std::int64_t{1} << 27;
inline constexpr std::int64_t kMaxMeshSimplices = std::int64_t{1} << 27;

// ---- STL (3-D) ---------------------------------------------------------------------------------
/// Binary STL: an 80-byte header (never starting with "solid"), the triangle count, and per
/// triangle the unit normal (v₁ − v₀) × (v₂ − v₀) / ‖·‖ (zero when degenerate), the three vertices
/// in float32 and a zero attribute word. Throws when a coordinate is not finite as a float or an
/// index is out of range.
std::vector<std::byte> encode_stl(const Mesh<3>& mesh, const std::string& name = "mesh");
/// Binary when the size is exactly 84 + 50·T for the count T at byte 80 (whatever the first bytes
/// say); otherwise ASCII, which must start with "solid". The file's normals are ignored (the
/// vertex order is the orientation, as in mesh.hpp); vertices with identical coordinates are
/// welded into one (in order of first appearance) so that check_mesh can judge the topology.
Mesh<3> decode_stl(std::span<const std::byte> bytes, const std::string& source_name);

// ---- PLY (2-D and 3-D) ------------------------------------------------------------------------
/// Binary little-endian PLY: `vertex` with float x y z (z = 0 in 2-D) and, when the mesh has
/// them, uchar red green blue; 3-D: `face` with `list uchar int vertex_indices`, 2-D: `edge`
/// with int vertex1 vertex2; a per-simplex scalar is the float property `quality` of the face /
/// edge (the name MeshLab reads).
template <int n>
std::vector<std::byte> encode_ply(const Mesh<n>& mesh, const std::string& name = "mesh");
/// Reads `format ascii | binary_little_endian | binary_big_endian 1.0` with any of the PLY scalar
/// types. vertex: x y (and z; in 2-D z must be 0 when present), optional red green blue (integer
/// types 0..255, or float types 0..1). 3-D: element face, list `vertex_indices` (or
/// `vertex_index`), polygons fan-triangulated, optional `quality`. 2-D: element edge, vertex1
/// vertex2, optional `quality`. Other elements and properties are skipped.
template <int n>
Mesh<n> decode_ply(std::span<const std::byte> bytes, const std::string& source_name);

// ---- OBJ (2-D and 3-D) ------------------------------------------------------------------------
/// `v x y z` with the shortest decimals that read back exactly (doubles round-trip), then
/// 3-D: `f a b c`, 2-D: `l a b` (1-based). Vertex colours and scalars are not stored.
template <int n>
std::vector<std::byte> encode_obj(const Mesh<n>& mesh, const std::string& name = "mesh");
/// `v x y z [w …]` (w and further numbers ignored), 3-D: `f` with i, i/j, i//k or i/j/k entries
/// (negative = relative to the vertices so far), polygons fan-triangulated; `l` and `p` ignored.
/// 2-D: `l` polylines become segments, z must be 0 when given, `f` is an error. vt, vn, vp, o, g,
/// s, usemtl, mtllib and comments are ignored; any other statement is an error.
template <int n>
Mesh<n> decode_obj(std::span<const std::byte> bytes, const std::string& source_name);

// ---- SVG (2-D) ---------------------------------------------------------------------------------
struct SvgOptions {
  /// Pixels per world unit.
  double scale = 40.0;
  /// Draws thin lines between the cells of this frame (and the drawing covers its domain).
  std::optional<Frame<2>> grid;
  /// Fills the cells of the grid by value (at most one; its frame is the grid when `grid` is
  /// empty): BIR 1 grey; TIR −1 green, 0 yellow; CDR inside green / outside magenta, lighter
  /// towards ±m. Not owned; must outlive the call.
  const Bir<2>* bir = nullptr;
  const Tir<2>* tir = nullptr;
  const Cdr<2>* cdr = nullptr;
};
/// The segments chained into polylines, one `<path>` each (closed with Z where the chain
/// returns to its start), in world coordinates with the y axis pointing up.
std::vector<std::byte> encode_svg(const Mesh<2>& mesh, const SvgOptions& options = {},
                                  const std::string& name = "mesh");

// ---- 3MF (3-D; issue 13, src/io/threemf.cpp) --------------------------------------------------
/// Only when cedar was built with lib3mf (CEDAR_HAVE_LIB3MF; otherwise .3mf paths are refused).
/// Reading: the union of the build items — each item's object (a mesh, or components with their
/// transforms), the item's transform applied (a mirrored one reverses its triangles), the model's
/// unit converted to millimetres. Refuses a file that is not a zip, has no build items, or refers
/// to a missing object. Writing: one mesh object in millimetres, one build item.
std::vector<std::byte> encode_3mf(const Mesh<3>& mesh, const std::string& name = "mesh");
Mesh<3> decode_3mf(std::span<const std::byte> bytes, const std::string& source_name);
void write_3mf(const std::string& path, const Mesh<3>& mesh);
Mesh<3> read_3mf(const std::string& path);

// ---- files -------------------------------------------------------------------------------------
/// Writes atomically in the format of the extension (case-insensitive): .stl (3-D), .ply, .obj,
/// .svg (2-D). Any other extension, or a format that cannot hold an n-D mesh, throws before
/// anything is written ("out.xyz: unknown mesh file extension \".xyz\" (use .stl, .ply, .obj
/// or .svg)").
template <int n>
void write_mesh(const std::string& path, const Mesh<n>& mesh);
/// Throws the error write_mesh would throw for `path` before writing (an unknown extension, or a
/// format that cannot hold an n-D mesh); for tools that check their output path up front.
template <int n>
void check_mesh_path(const std::string& path);
/// Reads .stl (3-D), .ply and .obj by extension.
template <int n>
Mesh<n> read_mesh(const std::string& path);

void write_stl(const std::string& path, const Mesh<3>& mesh);
Mesh<3> read_stl(const std::string& path);
template <int n>
void write_ply(const std::string& path, const Mesh<n>& mesh);
template <int n>
Mesh<n> read_ply(const std::string& path);
template <int n>
void write_obj(const std::string& path, const Mesh<n>& mesh);
template <int n>
Mesh<n> read_obj(const std::string& path);
void write_svg(const std::string& path, const Mesh<2>& mesh, const SvgOptions& options = {});

#define CEDAR_MESH_IO_EXTERN(n)                                                             \
  extern template std::vector<std::byte> encode_ply<n>(const Mesh<n>&, const std::string&); \
  extern template Mesh<n> decode_ply<n>(std::span<const std::byte>, const std::string&);    \
  extern template std::vector<std::byte> encode_obj<n>(const Mesh<n>&, const std::string&); \
  extern template Mesh<n> decode_obj<n>(std::span<const std::byte>, const std::string&);    \
  extern template void write_mesh<n>(const std::string&, const Mesh<n>&);                   \
  extern template void check_mesh_path<n>(const std::string&);                              \
  extern template Mesh<n> read_mesh<n>(const std::string&);                                 \
  extern template void write_ply<n>(const std::string&, const Mesh<n>&);                    \
  extern template Mesh<n> read_ply<n>(const std::string&);                                  \
  extern template void write_obj<n>(const std::string&, const Mesh<n>&);                    \
  extern template Mesh<n> read_obj<n>(const std::string&);
CEDAR_MESH_IO_EXTERN(2)
CEDAR_MESH_IO_EXTERN(3)
#undef CEDAR_MESH_IO_EXTERN

}  // namespace cedar
