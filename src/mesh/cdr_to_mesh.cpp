// SPEC §7 [seed §9] (R): CDR → BMR by marching simplices on the lattice of cell centres.
//
// The lattice is ℤⁿ, lattice point p standing for the centre ċ(p) = o + σ(p + ½); it extends one
// cell beyond the domain on every side (points −1..N per axis), those points carrying the
// surround value, so that a surface crossing the domain's border closes in the outside layer.
// Each dual cube p + [0,1]ⁿ (p ∈ [−1, N−1]ⁿ) is split into the n! simplices of the Kuhn
// decomposition (kuhn_simplices, the same in every cube, so conforming), and in each simplex the
// zero set of the affine interpolant of the samples is emitted.
//
// Rules (docs/decisions.md, "Mesh extraction (CDR)"):
// * Samples. f = γ·u; the zero rule samples a cell of value 0 as +γ/4 (positive: exterior for
//   topology). Only ratios matter, so the code uses w = 4u, or 1 for u = 0, in units of γ/4:
//   integers, never 0, so no lattice point is on the zero set and every crossing lies strictly
//   inside its edge, at t = w_lo / (w_lo − w_hi) from its lower end (exact integer inputs, one
//   rounding).
// * Vertex keys. Every edge of a Kuhn simplex joins corners c ⊂ c′ of its cube (the corners of a
//   Kuhn simplex form a chain), i.e. lattice points q and q + d with d ∈ {0,1}ⁿ∖{0}: its key is
//   (linear index of q + 1 in the (N + 1)ⁿ box) · 2ⁿ + mask(d). The key is global, so neighbouring
//   simplices and cubes share the vertex, and its numeric order is the total order that the
//   4-D split below needs.
// * Cases. With k negative corners of an n-simplex (0 < k ≤ n) the zero set is the convex
//   polytope Δ^{k−1} × Δ^{n−k} spanned by the crossings of the k·(n+1−k) mixed edges:
//   2-D a segment; 3-D a triangle (k = 1, 3) or a planar quadrilateral (k = 2) split into two
//   triangles along its shorter diagonal (both diagonals lie inside the tetrahedron, so the
//   choice is local; a tie takes the diagonal through the smaller key); 4-D a tetrahedron
//   (k = 1, 4) or a triangular prism (k = 2, 3) split into three tetrahedra by the rule of
//   Dompierre et al. (1999): each quadrilateral face is cut along the diagonal through its
//   vertex of smallest key — a rule of the face alone, so the two 4-simplices sharing the
//   tetrahedron the face lies in cut it alike — and a prism always has a split into three
//   tetrahedra that induces those cuts (the diagonals come from a total order, so they never
//   turn cyclically around the prism).
// * No degenerate simplices. Every vertex is strictly inside its edge and each emitted simplex
//   has n − 1 vertices on one face of the polytope plus one off it (or is the whole polytope),
//   so none is flat in exact arithmetic; with |u| ≤ m the crossings keep a relative distance
//   ≥ 1/(4m + 1) from the lattice points, far above the rounding of the coordinates for the bit
//   widths in use (b ≤ 16). Nothing needs collapsing.
// * Orientation. The gradient of the interpolant points from f < 0 (interior) to f > 0, so a
//   simplex (v₀ … v_{n−1}) is outward (mesh.hpp) when det[c − v₀, v₁ − v₀, …] > 0 for a positive
//   corner c of its lattice simplex; otherwise v₀ and v₁ are swapped. Computed in the cube's
//   local coordinates (corner bits plus t), where the values are well scaled.
//
// Work and determinism. Only tiles of the Grid whose cells, with the one-cell apron the dual
// cubes reach into (and the surround layer at the border), change sign are visited: first whole
// chunks are skipped when they and their upper neighbours are uniform of one sign, then tiles
// likewise. A tile owns the dual cubes whose lower corner lies in it (the first tile of an axis
// also the cubes of corner −1) and the vertices whose edge starts at a lattice point in it: the
// lattice edges (q, q + d) whose ends differ in sign, which the sign pattern of cube q alone
// tells (crossing_bits), in key order (point, then direction). Pass 1 (parallel) stores each
// visited tile's cube sign patterns by owned point (one byte a point in 3-D) and the count of its
// vertices before each row of points, and counts its simplices from a table of cube sign
// patterns; pass 2 gives each tile the offsets of its vertices and simplices in linear tile
// order; pass 3 (parallel) marches each tile again from its stored sign patterns, numbering each
// vertex by its rank in its owner (the tile itself or an upper neighbour: the row's count plus
// the crossings before it in the row) and storing simplices and owned vertices straight into the
// mesh. Nothing is allocated per tile or per simplex beyond the mesh and the sign patterns
// (3.7 bytes per triangle at 1/σ = 64 and 128); the scratch of a tile is per thread. The output
// depends on neither the thread count nor the schedule.
//
// Speed (issue 19). A tile's block is decoded from the stored form of the tile and of the upper
// neighbours it reaches (Grid::stored_tile: one lookup a tile, the value width fixed per grid),
// only the cells it needs (of a neighbour one layer; uniform tiles are filled); the cubes' sign
// patterns are formed once, in pass 1, eight cubes per 64-bit word. In
// 3-D a cube's output comes from a table by sign pattern (build_cube_cases): its vertices (of
// the 19 edges of its Kuhn simplices), triangles already oriented and the quadrilaterals' key
// tie rule — all functions of the signs alone (the orientation determinant cannot change sign
// while the crossings move inside their edges, so it is evaluated once, exactly, at t = ½) —
// leaving only t and the quadrilaterals' diagonal lengths to compute per cube. Keys of one cube
// compare as (lower corner, direction), since off(c) = Σ cᵢ·strideᵢ grows with the corner's
// number c when N ≥ 1. Vertices are cached per tile in a dense table by block edge. 2-D and 4-D
// cubes march simplex by simplex as before. Same bytes as the simplex-by-simplex march.

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh_extract.hpp"
#include "core/huge_pages.hpp"
#include "core/parallel.hpp"
#include "core/sabotage.hpp"

namespace cedar {
namespace {

using std::int64_t;
using std::size_t;
using std::uint32_t;
using std::uint64_t;

constexpr int kTileSide = 8;  // Grid<n>::kTileSide

/// The zero rule (SPEC §7): the sample of value u in units of γ/4.
constexpr int64_t sample(std::int32_t u) noexcept {
  return u == 0 ? 1 : 4 * static_cast<int64_t>(u);
}

template <int n>
double determinant(const std::array<std::array<double, n>, n>& a) noexcept {
  if constexpr (n == 2) {
    return a[0][0] * a[1][1] - a[0][1] * a[1][0];
  } else {
    double d = 0;
    for (int c = 0; c < n; ++c) {
      std::array<std::array<double, n - 1>, n - 1> minor{};
      for (int r = 1; r < n; ++r) {
        int k = 0;
        for (int j = 0; j < n; ++j)
          if (j != c)
            minor[static_cast<size_t>(r - 1)][static_cast<size_t>(k++)] =
                a[static_cast<size_t>(r)][static_cast<size_t>(j)];
      }
      const double term = a[0][static_cast<size_t>(c)] * determinant<n - 1>(minor);
      d += (c % 2 ? -term : term);
    }
    return d;
  }
}

/// Whether a simplex of crossings x[0..n−1] of a cube (local coordinates in [0, 1]ⁿ) must swap its
/// first two vertices to face away from the cube's positive corner: the sign of the determinant
/// of (positive corner − x[0], x[1] − x[0], …, x[n−1] − x[0]).
template <int n>
bool faces_positive_corner(int positive_corner,
                           const std::array<std::array<double, n>, n>& x) noexcept {
  std::array<std::array<double, n>, n> m;
  for (int i = 0; i < n; ++i) {
    m[0][static_cast<size_t>(i)] =
        static_cast<double>((positive_corner >> i) & 1) - x[0][static_cast<size_t>(i)];
    for (int j = 1; j < n; ++j)
      m[static_cast<size_t>(j)][static_cast<size_t>(i)] =
          x[static_cast<size_t>(j)][static_cast<size_t>(i)] - x[0][static_cast<size_t>(i)];
  }
  return determinant<n>(m) < 0;
}

/// The number of set bits of each byte (std::popcount is a library call without -mpopcnt).
constexpr std::array<std::uint8_t, 256> kBitCount = [] {
  std::array<std::uint8_t, 256> c{};
  for (int v = 1; v < 256; ++v)
    c[static_cast<size_t>(v)] = static_cast<std::uint8_t>((v & 1) + c[static_cast<size_t>(v >> 1)]);
  return c;
}();

constexpr unsigned bit_count(unsigned v) noexcept {
  return kBitCount[v & 0xFF] + kBitCount[(v >> 8) & 0xFF];  // masks have at most 16 bits
}

/// The directions d ∈ {1 … 2ⁿ − 1} whose lattice edge (q, q + d) from a cube's lower corner q
/// crosses the zero set, as bits, from the cube's sign pattern (bit c: corner c negative). These
/// are the vertices the cube's lower corner owns, in the order of their keys.
template <int n>
constexpr unsigned crossing_bits(unsigned mask) noexcept {
  constexpr unsigned kAll = (1u << (1 << n)) - 1;
  return ((mask & 1) ? ~mask : mask) & (kAll - 1);
}

/// One vertex as a tile's marching meets it: its key and its global number.
struct Emitted {
  uint64_t key;
  uint32_t global;
};

/// 3-D: what a dual cube emits, by its corners' signs, precomputed from the rules above (the
/// orientation and the quadrilaterals' tie rule depend only on the signs; the diagonal of a
/// quadrilateral is chosen at run time by its lengths). Cube edge e joins corners lower ⊂ upper.
struct CubeEdge {
  std::uint8_t lower, dir;  // dir = upper ^ lower
};
/// One triangle (quad false: tri[0]), or a quadrilateral q0 q1 q2 q3 split by the diagonal q0 q2
/// into tri[0], tri[1] or by q1 q3 into tri[2], tri[3], each outward.
struct CubeOp {
  bool quad = false;
  bool tie02 = false;  // equal diagonals: the one through the smaller key is q0 q2
  std::array<std::uint8_t, 4> q{};
  std::array<std::array<std::uint8_t, 3>, 4> tri{};
};
struct CubeCase {
  uint32_t edges = 0;                  // bit e: cube edge e carries a vertex
  std::uint16_t first = 0, count = 0;  // its ops
};

/// A tile's block of samples and the marching's working state: one per thread, reused from tile
/// to tile (nothing is allocated per tile or per simplex once it has grown).
template <int n>
struct Scratch {
  static constexpr int kCorners = 1 << n;
  // The block: the cells lo..hi + 1 of the tile's cubes lo..hi.
  Index<n> t{}, lo{}, hi{};
  std::array<int64_t, n> side{}, block_stride{};
  int64_t block_cells = 0;
  std::vector<std::int32_t> u;  // the block's values
  bool any_negative = false, any_positive = false;
  // By block offset of a cube's lower corner: its sign pattern (bit c: corner c negative).
  using Mask = std::conditional_t<(kCorners <= 8), std::uint8_t, std::uint16_t>;
  // A count of a tile's vertices: at most 9ⁿ owned points with 2ⁿ − 1 crossings each (5103 in
  // 3-D, 98415 in 4-D).
  using RowCount = std::conditional_t<(n <= 3), std::uint16_t, uint32_t>;
  std::vector<Mask> cube_mask;
  std::vector<std::uint8_t> negative;  // by block offset: the sample is negative
  // Marching.
  std::vector<Emitted> emitted;  // this tile's vertices, unique by key
  // Per block lattice edge ((lower point's block offset) · 2ⁿ + direction): the emitted index,
  // valid when tile_stamp holds this tile's stamp.
  std::vector<uint32_t> tile_slot, tile_stamp;
  std::vector<double> tile_t;  // 3-D: the crossing's parameter t along the edge
  uint32_t stamp_of_tile = 0;
  // Per cube: the emitted index and local coordinates of edge (lower corner, upper corner),
  // valid when edge_stamp holds the cube's stamp.
  std::array<uint32_t, kCorners * kCorners> edge_slot{};
  std::array<int64_t, kCorners * kCorners> edge_stamp{};
  std::array<std::array<double, n>, kCorners * kCorners> edge_local{};
  std::array<int64_t, kCorners> corner_offset{};  // block offsets of the cube's corners
  int64_t base = 0;                               // block offset of the cube's corner 0
  int64_t stamp = 0;
  // Pass 3: the tiles t + d (d ∈ {0,1}ⁿ) that own the vertices met here, and where this tile's
  // simplices go.
  struct Owner {
    const Mask* masks = nullptr;  // its cubes' sign patterns by owned point; null: not active
    const RowCount* row_prefix = nullptr;  // its vertices before each row of owned points
    uint64_t offset = 0;                   // its first vertex's number
    Index<n> lo{};                         // its box of owned points
    std::array<uint32_t, n> stride{};
  };
  std::array<Owner, kCorners> owners{};
  std::vector<uint32_t> own_prefix;  // by owned point: the tile's vertices before it
  std::array<uint32_t, n>* out = nullptr;
  Vec<n>* vertices = nullptr;
  uint64_t capacity = 0, emitted_simplices = 0;
  bool failed = false;
};

template <int n>
class Extractor {
 public:
  static constexpr int kCorners = 1 << n;
  using Simplex = std::array<uint32_t, n>;
  using Mask = typename Scratch<n>::Mask;
  using RowCount = typename Scratch<n>::RowCount;

  explicit Extractor(const Cdr<n>& cdr)
      : cdr_(cdr), kuhn_(kuhn_simplices<n>()), surround_negative_(cdr.surround < 0) {
    const Frame<n>& f = cdr.frame;
    tiles_ = cdr.grid.tile_counts();
    chunks_ = cdr.grid.chunk_counts();
    // Key strides over the (N + 1)ⁿ lattice points −1..N−1 (shifted by one). Frame limits keep
    // ∏(N_i + 1) ≤ 2ⁿ·2⁴⁰, so key · 2ⁿ fits; checked anyway.
    uint64_t stride = 1;
    for (int i = 0; i < n; ++i) {
      key_stride_[static_cast<size_t>(i)] = stride;
      const auto side = static_cast<uint64_t>(f.size[i]) + 1;
      if (stride > (std::numeric_limits<uint64_t>::max() >> (n + 1)) / side)
        throw Error("to_mesh: image size " + std::to_string(f.size[i]) + " on axis " +
                    std::to_string(i) + " is too large for 64-bit vertex keys");
      stride *= side;
    }
    // The simplices a cube emits, by its corners' signs (bit c: corner c negative).
    if constexpr (n <= 4) {
      cube_simplices_.assign(size_t{1} << kCorners, 0);
      for (size_t mask = 0; mask < cube_simplices_.size(); ++mask)
        for (const auto& s : kuhn_) {
          int kn = 0;
          for (const std::uint8_t c : s) kn += static_cast<int>((mask >> c) & 1);
          if (kn == 0 || kn == n + 1) continue;
          cube_simplices_[mask] += (kn == 1 || kn == n) ? 1 : n == 3 ? 2 : 3;
        }
    }
    if constexpr (n == 3) build_cube_cases();
  }

  Mesh<n> run() {
    active_ = active_tiles();
    // Where each active tile's sign patterns and row counts go (one array each for all tiles).
    mask_offset_.assign(active_.size() + 1, 0);
    row_offset_.assign(active_.size() + 1, 0);
    for (size_t k = 0; k < active_.size(); ++k) {
      Index<n> lo, hi;
      tile_box(tile_of(active_[k]), lo, hi);
      uint64_t points = 1;
      for (int i = 0; i < n; ++i) points *= static_cast<uint64_t>(hi[i] - lo[i] + 1);
      mask_offset_[k + 1] = mask_offset_[k] + points;
      row_offset_[k + 1] = row_offset_[k] + points / static_cast<uint64_t>(hi[0] - lo[0] + 1) + 1;
    }
    // Not zeroed (issue 19: a serial zeroing of fresh pages, then the first touch again in pass
    // 1): count_tile writes every entry of slot k's ranges [mask_offset_[k], mask_offset_[k + 1])
    // and [row_offset_[k], row_offset_[k + 1]) — one sign pattern per owned point and one count
    // per row plus the total, or zeros for a tile of one sign (what a zeroed array held) — and
    // nothing reads an entry before pass 1 has ended. The pages are then first touched by the
    // parallel pass 1, each by the thread that fills it.
    masks_ = detail::HugeArray<Mask>::uninitialised(mask_offset_.back());
    row_prefix_ = detail::HugeArray<RowCount>::uninitialised(row_offset_.back());
    simplices_.assign(active_.size(), 0);
    tbb::enumerable_thread_specific<Scratch<n>> scratch;
    // Pass 1 (parallel): what each tile owns and emits.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, active_.size(), 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        Scratch<n>& sc = scratch.local();
                        for (size_t k = r.begin(); k != r.end(); ++k) count_tile(k, sc);
                      });
    if (miscounted_.load())
      throw Error("to_mesh: internal error: a tile's sign patterns did not fill its range");
    // Pass 2: offsets in tile order.
    vertex_offset_.assign(active_.size() + 1, 0);
    std::vector<uint64_t> simplex_offset(active_.size() + 1, 0);
    for (size_t k = 0; k < active_.size(); ++k) {
      vertex_offset_[k + 1] = vertex_offset_[k] + row_prefix_[row_offset_[k + 1] - 1];
      simplex_offset[k + 1] = simplex_offset[k] + simplices_[k];
    }
    if (vertex_offset_.back() > std::numeric_limits<uint32_t>::max())
      throw Error("to_mesh: the mesh would have " + std::to_string(vertex_offset_.back()) +
                  " vertices, more than 32-bit indices hold");
    Mesh<n> mesh;
    detail::resize_huge(mesh.vertices, vertex_offset_.back());
    detail::resize_huge(mesh.simplices, simplex_offset.back());
    // Pass 3 (parallel): march each tile, numbering every vertex by its owner's codes and
    // storing the simplices and owned vertices in place.
    std::vector<char> failed(active_.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, active_.size(), 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        Scratch<n>& sc = scratch.local();
                        for (size_t k = r.begin(); k != r.end(); ++k) {
                          sc.out = mesh.simplices.data() + simplex_offset[k];
                          sc.capacity = simplices_[k];
                          march_tile(k, mesh, sc);
                          failed[k] = sc.failed || sc.emitted_simplices != simplices_[k];
                        }
                      });
    if (std::find(failed.begin(), failed.end(), 1) != failed.end())
      throw Error("to_mesh: internal error: a tile's vertices or simplices were not as counted");
    return mesh;
  }

 private:
  bool negative(std::int32_t u) const noexcept { return u < 0; }

  int64_t tile_linear(const Index<n>& t) const noexcept {
    int64_t k = 0;
    for (int i = n - 1; i >= 0; --i) k = k * tiles_[i] + t[i];
    return k;
  }

  /// Sign class of a uniform tile / chunk neighbourhood: −1 negative, +1 positive, 0 mixed.
  template <class Uniform, class Count>
  int neighbourhood_class(const Index<n>& c, const Count& counts, const Uniform& uniform) const {
    int cls = 2;  // none yet
    const auto join = [&](bool neg) {
      const int s = neg ? -1 : 1;
      if (cls == 2) cls = s;
      if (cls != s) cls = 0;
    };
    for (int i = 0; i < n; ++i)
      if (c[i] == 0) join(surround_negative_);  // the apron layer −1
    for (int d = 0; d < kCorners && cls != 0; ++d) {
      Index<n> q = c;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        q[i] += (d >> i) & 1;
        inside = inside && q[i] < counts[i];
      }
      if (!inside) {
        join(surround_negative_);
        continue;
      }
      std::int32_t v = 0;
      if (!uniform(q, v)) return 0;
      join(negative(v));
    }
    return cls;
  }

  /// The tiles that may hold a sign change within their cubes, ascending linear index.
  std::vector<int64_t> active_tiles() const {
    const Grid<n>& grid = cdr_.grid;
    int64_t chunk_count = 1;
    for (int i = 0; i < n; ++i) chunk_count *= chunks_[i];
    std::vector<std::vector<int64_t>> found(static_cast<size_t>(chunk_count));
    const auto chunk_uniform = [&](const Index<n>& c, std::int32_t& v) {
      return grid.chunk_uniform(c, v);
    };
    const auto tile_uniform = [&](const Index<n>& t, std::int32_t& v) {
      if (!grid.tile_uniform(t)) return false;
      v = grid.tile_value(t);
      return true;
    };
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, chunk_count, 1),
                      [&](const tbb::blocked_range<int64_t>& r) {
                        for (int64_t j = r.begin(); j != r.end(); ++j) {
                          Index<n> c;
                          int64_t rest = j;
                          for (int i = 0; i < n; ++i) {
                            c[i] = rest % chunks_[i];
                            rest /= chunks_[i];
                          }
                          if (neighbourhood_class(c, chunks_, chunk_uniform) != 0) continue;
                          // The chunk's tiles.
                          Index<n> lo, hi;
                          for (int i = 0; i < n; ++i) {
                            lo[i] = c[i] * Grid<n>::kChunkTiles;
                            hi[i] = std::min<int64_t>(lo[i] + Grid<n>::kChunkTiles, tiles_[i]);
                          }
                          Index<n> t = lo;
                          while (true) {
                            if (neighbourhood_class(t, tiles_, tile_uniform) == 0)
                              found[static_cast<size_t>(j)].push_back(tile_linear(t));
                            int i = 0;
                            for (; i < n; ++i) {
                              if (++t[i] < hi[i]) break;
                              t[i] = lo[i];
                            }
                            if (i == n) break;
                          }
                        }
                      });
    // Gathered and sorted in parallel (issue 19: ~5 ms on one thread at 1/σ = 64): the tiles are
    // distinct, so any correct sort gives the same order.
    std::vector<size_t> at(found.size() + 1, 0);
    for (size_t j = 0; j < found.size(); ++j) at[j + 1] = at[j] + found[j].size();
    std::vector<int64_t> all(at.back());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, found.size()),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t j = r.begin(); j != r.end(); ++j)
                          std::copy(found[j].begin(), found[j].end(),
                                    all.begin() + static_cast<std::ptrdiff_t>(at[j]));
                      });
    tbb::parallel_sort(all.begin(), all.end());
    return all;
  }

  static Index<n> tile_plus(Index<n> t, int d) noexcept {
    for (int i = 0; i < n; ++i) t[i] += (d >> i) & 1;
    return t;
  }

  Index<n> tile_of(int64_t linear) const noexcept {
    Index<n> t;
    for (int i = 0; i < n; ++i) {
      t[i] = linear % tiles_[i];
      linear /= tiles_[i];
    }
    return t;
  }

  /// The owned lattice points of tile t (per axis): lo..hi, the lower corners of its cubes.
  void tile_box(const Index<n>& t, Index<n>& lo, Index<n>& hi) const noexcept {
    for (int i = 0; i < n; ++i) {
      lo[i] = t[i] * kTileSide - (t[i] == 0 ? 1 : 0);
      hi[i] = std::min<int64_t>(t[i] * kTileSide + kTileSide - 1, cdr_.frame.size[i] - 1);
    }
  }

  /// Reads the values of tile t's block (its cubes' corners) into sc.u. Each of the tiles t + d
  /// (d ∈ {0,1}ⁿ) that the block reaches is looked up once in its stored form (Grid::stored_tile:
  /// a dense tile's bytes or a uniform tile's value) and only the block's cells are decoded from
  /// it — the whole tile, and of an upper neighbour the one layer the block reaches — with the
  /// value width fixed per grid (a template), not switched per cell.
  void load_block(const Index<n>& t, Scratch<n>& sc) const {
    load_values(t, sc);
    form_cube_masks(sc);
  }

  /// The block's values and corner offsets without the cubes' sign patterns (pass 3 has them).
  void load_values(const Index<n>& t, Scratch<n>& sc) const {
    switch (cdr_.grid.value_bytes()) {
      case 1:
        load_block_as<std::int8_t>(t, sc);
        break;
      case 2:
        load_block_as<std::int16_t>(t, sc);
        break;
      default:
        load_block_as<std::int32_t>(t, sc);
        break;
    }
  }

  template <class Stored>
  void load_block_as(const Index<n>& t, Scratch<n>& sc) const {
    const Frame<n>& frame = cdr_.frame;
    const Grid<n>& grid = cdr_.grid;
    sc.t = t;
    tile_box(t, sc.lo, sc.hi);
    sc.block_cells = 1;
    for (int i = 0; i < n; ++i) {
      sc.side[static_cast<size_t>(i)] = sc.hi[i] - sc.lo[i] + 2;
      sc.block_stride[static_cast<size_t>(i)] = sc.block_cells;
      sc.block_cells *= sc.side[static_cast<size_t>(i)];
    }
    for (int c = 0; c < kCorners; ++c) {
      sc.corner_offset[static_cast<size_t>(c)] = 0;
      for (int i = 0; i < n; ++i)
        if ((c >> i) & 1)
          sc.corner_offset[static_cast<size_t>(c)] += sc.block_stride[static_cast<size_t>(i)];
    }
    const std::int32_t surround = cdr_.surround;
    // The tiles t + d that the block reaches: beyond the grid (the surround), uniform (value) or
    // dense (stored bytes).
    std::array<const std::byte*, kCorners> stored{};
    std::array<std::int32_t, kCorners> uniform{};
    for (int d = 0; d < kCorners; ++d) {
      Index<n> q = t;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        q[i] += (d >> i) & 1;
        inside = inside && q[i] < tiles_[i];
      }
      uniform[static_cast<size_t>(d)] = surround;
      if (inside)
        stored[static_cast<size_t>(d)] = grid.stored_tile(q, uniform[static_cast<size_t>(d)]);
    }
    sc.u.resize(static_cast<size_t>(sc.block_cells));
    // Per axis and block coordinate: inside the domain, which of the tiles t, t + e_i, and the
    // offset of the cell in its tile's values (axis 0 fastest).
    std::array<std::array<int64_t, kTileSide + 2>, n> in_tile{};
    std::array<std::array<int, kTileSide + 2>, n> tile_bit{};
    std::array<std::array<bool, kTileSide + 2>, n> inside{};
    int64_t tile_stride = 1;
    for (int i = 0; i < n; ++i) {
      for (int64_t b = 0; b < sc.side[static_cast<size_t>(i)]; ++b) {
        const int64_t g = sc.lo[i] + b;
        const auto k = static_cast<size_t>(b);
        inside[static_cast<size_t>(i)][k] = g >= 0 && g < frame.size[i];
        tile_bit[static_cast<size_t>(i)][k] = g >= (t[i] + 1) * kTileSide ? 1 << i : 0;
        in_tile[static_cast<size_t>(i)][k] = ((g + kTileSide) % kTileSide) * tile_stride;
      }
      tile_stride *= kTileSide;
    }
    // Along axis 0 a row is: the surround layer −1 (first tile only), the cells of tile
    // t + d_row, then one cell of t + d_row + e₀ or the surround beyond the domain.
    const int64_t row = sc.side[0];
    const int64_t own_begin = t[0] == 0 ? 1 : 0;
    const int64_t own_end =
        own_begin + std::min<int64_t>(kTileSide, frame.size[0] - t[0] * kTileSide);
    const auto fill_from = [&](std::int32_t* out, int d, int64_t count, int64_t cell) {
      const std::byte* bytes = stored[static_cast<size_t>(d)];
      if (bytes == nullptr) {
        std::fill(out, out + count, uniform[static_cast<size_t>(d)]);
        return;
      }
      const std::byte* at = bytes + static_cast<size_t>(cell) * sizeof(Stored);
      for (int64_t b0 = 0; b0 < count; ++b0) {
        Stored v;
        std::memcpy(&v, at + static_cast<size_t>(b0) * sizeof(Stored), sizeof(Stored));
        out[b0] = static_cast<std::int32_t>(v);
      }
    };
    Index<n> b{};
    for (int64_t k = 0; k < sc.block_cells; k += row) {
      bool in_row = true;
      int d_row = 0;
      int64_t cell_row = 0;
      for (int i = 1; i < n; ++i) {
        const auto bi = static_cast<size_t>(b[i]);
        in_row = in_row && inside[static_cast<size_t>(i)][bi];
        d_row |= tile_bit[static_cast<size_t>(i)][bi];
        cell_row += in_tile[static_cast<size_t>(i)][bi];
      }
      std::int32_t* out = sc.u.data() + k;
      if (!in_row) {
        std::fill(out, out + row, surround);
      } else {
        std::fill(out, out + own_begin, surround);
        fill_from(out + own_begin, d_row, own_end - own_begin, cell_row);
        if (own_end < row) {
          if (inside[0][static_cast<size_t>(own_end)])
            fill_from(out + own_end, d_row | 1, row - own_end, cell_row);
          else
            std::fill(out + own_end, out + row, surround);
        }
      }
      for (int i = 1; i < n; ++i) {
        if (++b[i] < sc.side[static_cast<size_t>(i)]) break;
        b[i] = 0;
      }
    }
  }

  /// The cubes' sign patterns of the block in sc.u.
  void form_cube_masks(Scratch<n>& sc) const {
    // The cubes' sign patterns: entry k holds, in bit c, whether corner c of the cube whose
    // lower corner is at block offset k is negative (one pass per corner over contiguous
    // entries; entries near the block's upper faces, where no cube starts, are not filled).
    const int64_t cubes_span = sc.block_cells - sc.corner_offset[static_cast<size_t>(kCorners - 1)];
    // Padded by 8 entries so that masks can be formed 8 cubes at a time.
    sc.negative.resize(static_cast<size_t>(sc.block_cells) + 8);
    sc.cube_mask.resize(static_cast<size_t>(cubes_span) + 8);
    std::uint8_t* __restrict negative = sc.negative.data();
    auto* __restrict mask = sc.cube_mask.data();
    const std::int32_t* __restrict u = sc.u.data();
    // The sign flags eight cells at a time, a byte each (the sign bit shifted into place).
    uint64_t any_negative = 0, any_positive = 0;
    constexpr uint64_t kOnes = 0x0101010101010101;
    int64_t cell = 0;
    for (; cell + 8 <= sc.block_cells; cell += 8) {
      uint64_t flags = 0;
      for (int j = 0; j < 8; ++j)
        flags |= static_cast<uint64_t>(static_cast<uint32_t>(u[cell + j]) >> 31) << (8 * j);
      std::memcpy(negative + cell, &flags, 8);
      any_negative |= flags;
      any_positive |= flags ^ kOnes;
    }
    for (; cell < sc.block_cells; ++cell) {
      negative[cell] = static_cast<std::uint8_t>(u[cell] < 0);
      any_negative |= negative[cell];
      any_positive |= negative[cell] ^ 1u;
    }
    std::fill(negative + sc.block_cells, negative + sc.block_cells + 8, std::uint8_t{0});
    std::array<const std::uint8_t*, kCorners> corner;
    for (int c = 0; c < kCorners; ++c)
      corner[static_cast<size_t>(c)] = negative + sc.corner_offset[static_cast<size_t>(c)];
    if constexpr (kCorners <= 8) {
      // Eight cubes at once, a byte each (the flags are 0 or 1, so shifts stay in their byte).
      for (int64_t k = 0; k < cubes_span; k += 8) {
        uint64_t m = 0;
        for (int c = 0; c < kCorners; ++c) {
          uint64_t bytes;
          std::memcpy(&bytes, corner[static_cast<size_t>(c)] + k, 8);
          m |= bytes << c;
        }
        std::memcpy(mask + k, &m, 8);
      }
    } else {
      for (int64_t k = 0; k < cubes_span; ++k) {
        unsigned m = 0;
        for (int c = 0; c < kCorners; ++c)
          m |= static_cast<unsigned>(corner[static_cast<size_t>(c)][k]) << c;
        mask[k] = static_cast<typename Scratch<n>::Mask>(m);
      }
    }
    sc.any_negative = any_negative != 0;
    sc.any_positive = any_positive != 0;
  }

  /// Pass 1 for one tile: the owned vertices are the crossings of the lattice edges (q, q + d)
  /// with q among the tile's owned points whose ends differ in sign (every such edge is an edge
  /// of a Kuhn simplex of cube q, which the tile marches and which has a sign change, so it
  /// emits the crossing); the simplices come from the table of cube sign patterns.
  void count_tile(size_t k, Scratch<n>& sc) {
    load_block(tile_of(active_[k]), sc);
    Mask* __restrict masks = masks_.data() + mask_offset_[k];
    RowCount* __restrict row_prefix = row_prefix_.data() + row_offset_[k];
    if (!sc.any_negative || !sc.any_positive) {  // no vertex, no simplex: its entries are zeros
      std::fill(masks, masks_.data() + mask_offset_[k + 1], Mask{0});
      std::fill(row_prefix, row_prefix_.data() + row_offset_[k + 1], RowCount{0});
      return;
    }
    const int64_t row = sc.hi[0] - sc.lo[0] + 1;
    uint64_t simplices = 0;
    uint32_t vertices = 0;
    Index<n> p = sc.lo;  // p[0] unused: rows start at lo[0]
    while (true) {
      *row_prefix++ = static_cast<RowCount>(vertices);
      int64_t base = 0;
      for (int i = 1; i < n; ++i)
        base += (p[i] - sc.lo[i]) * sc.block_stride[static_cast<size_t>(i)];
      const Mask* mask_row = sc.cube_mask.data() + base;
      for (int64_t x = 0; x < row; ++x) {
        const Mask mask = mask_row[x];
        *masks++ = mask;
        simplices += cube_simplices_[mask];  // 0 for a cube of one sign
        vertices += bit_count(crossing_bits<n>(mask));
      }
      int i = 1;
      for (; i < n; ++i) {
        if (++p[i] <= sc.hi[i]) break;
        p[i] = sc.lo[i];
      }
      if (i == n) break;
    }
    *row_prefix++ = static_cast<RowCount>(vertices);
    simplices_[k] = simplices;
    // The ranges were filled exactly (the arrays are not zeroed: run relies on it).
    if (masks != masks_.data() + mask_offset_[k + 1] ||
        row_prefix != row_prefix_.data() + row_offset_[k + 1])
      miscounted_.store(true, std::memory_order_relaxed);
  }

  /// Pass 3 for the tile in active slot k.
  void march_tile(size_t k, Mesh<n>& mesh, Scratch<n>& sc) const {
    const int64_t linear = active_[k];
    const Index<n> t = tile_of(linear);
    sc.emitted_simplices = 0;
    sc.failed = false;
    sc.emitted.clear();
    if (simplices_[k] == 0) return;  // no sign change in its cubes
    load_values(t, sc);
    for (int d = 0; d < kCorners; ++d) {
      Index<n> q = t;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        q[i] += (d >> i) & 1;
        inside = inside && q[i] < tiles_[i];
      }
      typename Scratch<n>::Owner& owner = sc.owners[static_cast<size_t>(d)];
      owner.masks = nullptr;
      if (!inside) continue;
      const int64_t l = tile_linear(q);
      const auto it = std::lower_bound(active_.begin(), active_.end(), l);
      if (it == active_.end() || *it != l) continue;
      const auto slot = static_cast<size_t>(it - active_.begin());
      owner.masks = masks_.data() + mask_offset_[slot];
      owner.row_prefix = row_prefix_.data() + row_offset_[slot];
      owner.offset = vertex_offset_[slot];
      Index<n> hi;
      tile_box(q, owner.lo, hi);
      uint32_t stride = 1;
      for (int i = 0; i < n; ++i) {
        owner.stride[static_cast<size_t>(i)] = stride;
        stride *= static_cast<uint32_t>(hi[i] - owner.lo[i] + 1);
      }
    }
    // The tile's vertices before each of its owned points.
    {
      const size_t points = static_cast<size_t>(mask_offset_[k + 1] - mask_offset_[k]);
      if (sc.own_prefix.size() < points) sc.own_prefix.resize(points);
      const Mask* masks = sc.owners[0].masks;
      uint32_t before = 0;
      for (size_t q = 0; q < points; ++q) {
        sc.own_prefix[q] = before;
        before += bit_count(crossing_bits<n>(masks[q]));
      }
    }
    const size_t slots = static_cast<size_t>(sc.block_cells) << n;
    if (sc.tile_slot.size() < slots) {
      sc.tile_slot.resize(slots);
      sc.tile_stamp.assign(slots, 0);
      sc.stamp_of_tile = 0;
      if constexpr (n == 3) sc.tile_t.resize(slots);
    }
    if (++sc.stamp_of_tile == 0) {  // wrapped: start the stamps afresh
      std::fill(sc.tile_stamp.begin(), sc.tile_stamp.end(), 0);
      sc.stamp_of_tile = 1;
    }
    sc.edge_stamp.fill(-1);
    sc.stamp = 0;
    sc.vertices = mesh.vertices.data();

    // The cubes by owned point, row by row along axis 0, skipping those of one sign by their
    // sign patterns from pass 1.
    const Mask* masks = sc.owners[0].masks;
    const int64_t row = sc.hi[0] - sc.lo[0] + 1;
    Index<n> p = sc.lo;
    while (true) {
      int64_t row_base = 0;
      for (int i = 1; i < n; ++i)
        row_base += (p[i] - sc.lo[i]) * sc.block_stride[static_cast<size_t>(i)];
      for (int64_t x = 0; x < row; ++x) {
        const unsigned mask = masks[x];
        if (mask == 0 || mask == (1u << kCorners) - 1) continue;
        p[0] = sc.lo[0] + x;
        sc.base = row_base + x;
        if constexpr (n == 3) {
          march_cube3(p, mask, sc);
        } else {
          std::array<int64_t, kCorners> cw;
          for (int c = 0; c < kCorners; ++c)
            cw[static_cast<size_t>(c)] = sample(
                sc.u[static_cast<size_t>(sc.base + sc.corner_offset[static_cast<size_t>(c)])]);
          ++sc.stamp;
          march_cube(p, cw, sc);
        }
      }
      masks += row;
      int i = 1;
      for (; i < n; ++i) {
        if (++p[i] <= sc.hi[i]) break;
        p[i] = sc.lo[i];
      }
      if (i == n) break;
    }
  }

  /// The global number of the vertex on edge (q, q + dir), from its owner tile's codes; writes
  /// its position when this tile owns it.
  uint32_t number(const Index<n>& q, int dir, double t, Scratch<n>& sc) const {
    int d = 0;  // the owner is tile t + d: the edge starts in the tile or just above it
    for (int i = 0; i < n; ++i) d |= static_cast<int>(q[i] > sc.hi[i]) << i;
    const typename Scratch<n>::Owner& owner = sc.owners[static_cast<size_t>(d)];
    if (owner.masks == nullptr) {
      sc.failed = true;  // cannot happen: the owner marches the cube of the edge's start
      return 0;
    }
    uint32_t point = 0;
    for (int i = 0; i < n; ++i)
      point += static_cast<uint32_t>(q[i] - owner.lo[i]) * owner.stride[static_cast<size_t>(i)];
    const unsigned crossing = crossing_bits<n>(owner.masks[point]);
    if (((crossing >> dir) & 1) == 0) {
      sc.failed = true;  // cannot happen: the owner counted every crossing of its points
      return 0;
    }
    // The vertex's rank among its owner's: those of the points before it, then of the lower
    // directions at its point.
    size_t rank = bit_count(crossing & ((1u << dir) - 1));
    if (d == 0) {
      rank += sc.own_prefix[point];
    } else {
      const uint32_t r = point / owner.stride[1];
      rank += owner.row_prefix[r];
      for (uint32_t x = r * owner.stride[1]; x < point; ++x)
        rank += bit_count(crossing_bits<n>(owner.masks[x]));
    }
    const auto global = static_cast<uint32_t>(owner.offset + rank);
    if (d == 0) {
      const Frame<n>& frame = cdr_.frame;
      Vec<n>& x = sc.vertices[global];
      for (int i = 0; i < n; ++i) {
        const double offset = ((dir >> i) & 1) ? t : 0.0;
        x[i] = frame.origin[i] + (static_cast<double>(q[i]) + 0.5 + offset) * frame.sigma;
      }
    }
    return global;
  }

  /// The emitted index of the crossing on the edge between cube corners a and b.
  uint32_t crossing(const Index<n>& p, const std::array<int64_t, kCorners>& cw, int a, int b,
                    Scratch<n>& sc) const {
    const int lower = (a & b) == a ? a : b;  // Kuhn corners form a chain: one contains the other
    const int upper = lower == a ? b : a;
    const size_t slot = static_cast<size_t>(lower * kCorners + upper);
    if (sc.edge_stamp[slot] == sc.stamp) return sc.edge_slot[slot];
    const int dir = lower ^ upper;
    const auto w_lo = static_cast<double>(cw[static_cast<size_t>(lower)]);
    const auto w_hi = static_cast<double>(cw[static_cast<size_t>(upper)]);
    const double t = w_lo / (w_lo - w_hi);  // in (0, 1): the signs differ and neither is 0
    std::array<double, n>& local = sc.edge_local[slot];
    for (int i = 0; i < n; ++i)
      local[static_cast<size_t>(i)] =
          static_cast<double>((lower >> i) & 1) + (((dir >> i) & 1) ? t : 0.0);
    sc.edge_stamp[slot] = sc.stamp;
    const size_t edge =
        (static_cast<size_t>(sc.base + sc.corner_offset[static_cast<size_t>(lower)]) << n) |
        static_cast<size_t>(dir);
    if (sc.tile_stamp[edge] == sc.stamp_of_tile) return sc.edge_slot[slot] = sc.tile_slot[edge];
    Index<n> q;
    uint64_t linear = 0;
    for (int i = n - 1; i >= 0; --i) {
      q[i] = p[i] + ((lower >> i) & 1);  // the edge's lower lattice point
      linear += static_cast<uint64_t>(q[i] + 1) * key_stride_[static_cast<size_t>(i)];
    }
    sc.emitted.push_back({(linear << n) | static_cast<uint64_t>(dir), number(q, dir, t, sc)});
    const auto index = static_cast<uint32_t>(sc.emitted.size() - 1);
    sc.tile_stamp[edge] = sc.stamp_of_tile;
    sc.tile_slot[edge] = index;
    return sc.edge_slot[slot] = index;
  }

  void march_cube(const Index<n>& p, const std::array<int64_t, kCorners>& cw,
                  Scratch<n>& sc) const {
    for (const auto& s : kuhn_) {
      std::array<int, n + 1> neg{}, pos{};
      int kn = 0, kp = 0;
      for (const std::uint8_t c : s) {
        if (cw[c] < 0)
          neg[static_cast<size_t>(kn++)] = c;
        else
          pos[static_cast<size_t>(kp++)] = c;
      }
      if (kn == 0 || kp == 0) continue;
      const int positive_corner = pos[0];
      // The crossing between neg[i] and pos[j], with its local coordinates and key.
      const auto vertex = [&](int i, int j) {
        const int a = neg[static_cast<size_t>(i)], b = pos[static_cast<size_t>(j)];
        const int lower = (a & b) == a ? a : b;
        const auto slot = static_cast<size_t>(lower * kCorners + (lower == a ? b : a));
        if (sc.edge_stamp[slot] == sc.stamp) return sc.edge_slot[slot];  // met in this cube
        return crossing(p, cw, a, b, sc);
      };
      const auto local_of = [&](int i, int j) -> const std::array<double, n>& {
        const int a = neg[static_cast<size_t>(i)], b = pos[static_cast<size_t>(j)];
        const int lower = (a & b) == a ? a : b;
        return sc.edge_local[static_cast<size_t>(lower * kCorners + (lower == a ? b : a))];
      };
      // Emits the simplex of the given (neg, pos) pairs, oriented outward.
      const auto emit = [&](const std::array<std::pair<int, int>, n>& pairs) {
        std::array<uint32_t, n> idx;
        std::array<std::array<double, n>, n> x;
        for (int j = 0; j < n; ++j) {
          idx[static_cast<size_t>(j)] =
              vertex(pairs[static_cast<size_t>(j)].first, pairs[static_cast<size_t>(j)].second);
          x[static_cast<size_t>(j)] =
              local_of(pairs[static_cast<size_t>(j)].first, pairs[static_cast<size_t>(j)].second);
        }
        if (faces_positive_corner<n>(positive_corner, x)) std::swap(idx[0], idx[1]);
        if (sc.emitted_simplices++ >= sc.capacity) {
          sc.failed = true;  // cannot happen: pass 1 counted the same cases
          return;
        }
        Simplex g;
        for (int j = 0; j < n; ++j)
          g[static_cast<size_t>(j)] = sc.emitted[idx[static_cast<size_t>(j)]].global;
        *sc.out++ = g;
      };
      const auto key_of = [&](int i, int j) { return sc.emitted[vertex(i, j)].key; };

      if (kn == 1 || kp == 1) {
        // A simplex: the n crossings around the lone corner.
        std::array<std::pair<int, int>, n> pairs;
        for (int j = 0; j < n; ++j)
          pairs[static_cast<size_t>(j)] = kn == 1 ? std::pair{0, j} : std::pair{j, 0};
        emit(pairs);
        continue;
      }
      if constexpr (n == 3) {
        // kn = kp = 2: the quadrilateral q0 q1 q2 q3 (consecutive ones share a corner).
        const std::array<std::pair<int, int>, 4> q{{{0, 0}, {0, 1}, {1, 1}, {1, 0}}};
        const auto dist2 = [&](const std::pair<int, int>& a, const std::pair<int, int>& b) {
          const auto& xa = local_of(a.first, a.second);
          const auto& xb = local_of(b.first, b.second);
          double s2 = 0;
          for (int i = 0; i < n; ++i) {
            const double d = xa[static_cast<size_t>(i)] - xb[static_cast<size_t>(i)];
            s2 += d * d;
          }
          return s2;
        };
        for (const auto& v : q) (void)vertex(v.first, v.second);  // compute all four first
        const double d02 = dist2(q[0], q[2]), d13 = dist2(q[1], q[3]);
        bool diagonal02 = d02 < d13;
        if (d02 == d13)
          diagonal02 = std::min(key_of(0, 0), key_of(1, 1)) < std::min(key_of(0, 1), key_of(1, 0));
        if (diagonal02) {
          emit({q[0], q[1], q[2]});
          emit({q[0], q[2], q[3]});
        } else {
          emit({q[1], q[2], q[3]});
          emit({q[1], q[3], q[0]});
        }
      } else if constexpr (n == 4) {
        // A prism: the side with two corners (index a) × the side with three (index b).
        const bool two_negative = kn == 2;
        const auto pair_of = [&](int a, int b) {
          return two_negative ? std::pair{a, b} : std::pair{b, a};
        };
        std::array<std::pair<int, int>, 6> v;  // v[3a + b]
        std::array<uint64_t, 6> key;
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 3; ++b) {
            v[static_cast<size_t>(3 * a + b)] = pair_of(a, b);
            key[static_cast<size_t>(3 * a + b)] = key_of(pair_of(a, b).first, pair_of(a, b).second);
          }
        // Dompierre et al.: relabel so that the smallest key is vertex 0 (bottom 0 1 2, top
        // 3 4 5, vertical edges 0–3, 1–4, 2–5), then split by the diagonal of face 1 2 5 4.
        const auto smallest =
            static_cast<int>(std::min_element(key.begin(), key.end()) - key.begin());
        const int a0 = smallest / 3, b0 = smallest % 3;
        std::array<std::pair<int, int>, 6> r;
        std::array<uint64_t, 6> rk;
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 3; ++b) {
            const int from = 3 * (a == 0 ? a0 : 1 - a0) + (b0 + b) % 3;
            r[static_cast<size_t>(3 * a + b)] = v[static_cast<size_t>(from)];
            rk[static_cast<size_t>(3 * a + b)] = key[static_cast<size_t>(from)];
          }
        if (std::min(rk[1], rk[5]) < std::min(rk[2], rk[4])) {
          emit({r[0], r[1], r[2], r[5]});
          emit({r[0], r[1], r[5], r[4]});
          emit({r[0], r[4], r[5], r[3]});
        } else {
          emit({r[0], r[1], r[2], r[4]});
          emit({r[0], r[4], r[2], r[5]});
          emit({r[0], r[4], r[5], r[3]});
        }
      }
    }
  }

  /// 3-D: the cube edges and, per sign pattern, the ops march_cube emits — the same simplices in
  /// the same order and orientation (the sign of the orientation determinant is that of the
  /// signs alone: it is evaluated here with every crossing at t = ½, where it is exact).
  void build_cube_cases() {
    std::array<std::array<int, kCorners>, kCorners> edge_of{};
    for (int upper = 0; upper < kCorners; ++upper)
      for (int lower = 0; lower < kCorners; ++lower)
        if (lower != upper && (lower & upper) == lower) {
          edge_of[static_cast<size_t>(lower)][static_cast<size_t>(upper)] =
              static_cast<int>(cube_edges_.size());
          cube_edges_.push_back(
              {static_cast<std::uint8_t>(lower), static_cast<std::uint8_t>(lower ^ upper)});
        }
    cube_cases_.assign(size_t{1} << kCorners, CubeCase{});
    for (unsigned mask = 0; mask < (1u << kCorners); ++mask) {
      CubeCase& cs = cube_cases_[mask];
      cs.first = static_cast<std::uint16_t>(cube_ops_.size());
      for (const auto& s : kuhn_) {
        std::array<int, n + 1> neg{}, pos{};
        int kn = 0, kp = 0;
        for (const std::uint8_t c : s) {
          if ((mask >> c) & 1)
            neg[static_cast<size_t>(kn++)] = c;
          else
            pos[static_cast<size_t>(kp++)] = c;
        }
        if (kn == 0 || kp == 0) continue;
        const int positive_corner = pos[0];
        const auto edge = [&](std::pair<int, int> v) {
          const int a = neg[static_cast<size_t>(v.first)], b = pos[static_cast<size_t>(v.second)];
          const int lower = (a & b) == a ? a : b;
          const int e =
              edge_of[static_cast<size_t>(lower)][static_cast<size_t>(lower == a ? b : a)];
          cs.edges |= uint32_t{1} << e;
          return static_cast<std::uint8_t>(e);
        };
        const auto local = [&](std::uint8_t e) {
          std::array<double, n> x{};
          for (int i = 0; i < n; ++i)
            x[static_cast<size_t>(i)] = static_cast<double>((cube_edges_[e].lower >> i) & 1) +
                                        (((cube_edges_[e].dir >> i) & 1) ? 0.5 : 0.0);
          return x;
        };
        const auto oriented = [&](const std::array<std::pair<int, int>, n>& pairs) {
          std::array<std::uint8_t, 3> tri{};
          std::array<std::array<double, n>, n> x;
          for (int j = 0; j < n; ++j) {
            tri[static_cast<size_t>(j)] = edge(pairs[static_cast<size_t>(j)]);
            x[static_cast<size_t>(j)] = local(tri[static_cast<size_t>(j)]);
          }
          if (faces_positive_corner<n>(positive_corner, x)) std::swap(tri[0], tri[1]);
          return tri;
        };
        CubeOp op;
        if (kn == 1 || kp == 1) {
          std::array<std::pair<int, int>, n> pairs;
          for (int j = 0; j < n; ++j)
            pairs[static_cast<size_t>(j)] = kn == 1 ? std::pair{0, j} : std::pair{j, 0};
          op.tri[0] = oriented(pairs);
        } else {
          const std::array<std::pair<int, int>, 4> q{{{0, 0}, {0, 1}, {1, 1}, {1, 0}}};
          op.quad = true;
          for (int j = 0; j < 4; ++j)
            op.q[static_cast<size_t>(j)] = edge(q[static_cast<size_t>(j)]);
          // Keys of one cube compare as (lower corner, direction): see the file comment.
          const auto key = [&](int j) {
            const CubeEdge& ce = cube_edges_[op.q[static_cast<size_t>(j)]];
            return ce.lower * kCorners + ce.dir;
          };
          op.tie02 = std::min(key(0), key(2)) < std::min(key(1), key(3));
          op.tri[0] = oriented({q[0], q[1], q[2]});
          op.tri[1] = oriented({q[0], q[2], q[3]});
          op.tri[2] = oriented({q[1], q[2], q[3]});
          op.tri[3] = oriented({q[1], q[3], q[0]});
        }
        cube_ops_.push_back(op);
      }
      cs.count = static_cast<std::uint16_t>(cube_ops_.size() - cs.first);
    }
  }

  /// 3-D march of the cube at lattice point p (block offset sc.base) with sign pattern mask.
  void march_cube3(const Index<n>& p, unsigned mask, Scratch<n>& sc) const {
    const CubeCase& cs = cube_cases_[mask];
    std::array<uint32_t, 19> gid;
    std::array<double, 19> te;
    for (uint32_t bits = cs.edges; bits != 0; bits &= bits - 1) {
      const int e = std::countr_zero(bits);
      const CubeEdge& ce = cube_edges_[static_cast<size_t>(e)];
      const int64_t at = sc.base + sc.corner_offset[ce.lower];
      const size_t slot = (static_cast<size_t>(at) << n) | ce.dir;
      if (sc.tile_stamp[slot] != sc.stamp_of_tile) {
        const auto w_lo = static_cast<double>(sample(sc.u[static_cast<size_t>(at)]));
        const auto w_hi = static_cast<double>(
            sample(sc.u[static_cast<size_t>(sc.base + sc.corner_offset[ce.lower | ce.dir])]));
        const double t = w_lo / (w_lo - w_hi);  // in (0, 1): the signs differ and neither is 0
        Index<n> q;
        for (int i = 0; i < n; ++i) q[i] = p[i] + ((ce.lower >> i) & 1);
        sc.tile_slot[slot] = number(q, ce.dir, t, sc);
        sc.tile_t[slot] = t;
        sc.tile_stamp[slot] = sc.stamp_of_tile;
      }
      gid[static_cast<size_t>(e)] = sc.tile_slot[slot];
      te[static_cast<size_t>(e)] = sc.tile_t[slot];
    }
    const auto emit = [&](const std::array<std::uint8_t, 3>& tri) {
      if (sc.emitted_simplices++ >= sc.capacity) {
        sc.failed = true;  // cannot happen: pass 1 counted the same cases
        return;
      }
      *sc.out++ = Simplex{gid[tri[0]], gid[tri[1]], gid[tri[2]]};
    };
    const auto local = [&](std::uint8_t e) {
      std::array<double, n> x;
      const CubeEdge& ce = cube_edges_[e];
      for (int i = 0; i < n; ++i)
        x[static_cast<size_t>(i)] =
            static_cast<double>((ce.lower >> i) & 1) + (((ce.dir >> i) & 1) ? te[e] : 0.0);
      return x;
    };
    const auto dist2 = [&](std::uint8_t a, std::uint8_t b) {
      const auto xa = local(a), xb = local(b);
      double s2 = 0;
      for (int i = 0; i < n; ++i) {
        const double d = xa[static_cast<size_t>(i)] - xb[static_cast<size_t>(i)];
        s2 += d * d;
      }
      return s2;
    };
    for (int k = 0; k < cs.count; ++k) {
      const CubeOp& op = cube_ops_[static_cast<size_t>(cs.first + k)];
      if (!op.quad) {
        emit(op.tri[0]);
        continue;
      }
      const double d02 = dist2(op.q[0], op.q[2]), d13 = dist2(op.q[1], op.q[3]);
      const bool diagonal02 = d02 == d13 ? op.tie02 : d02 < d13;
      emit(op.tri[diagonal02 ? 0 : 2]);
      emit(op.tri[diagonal02 ? 1 : 3]);
    }
  }

  const Cdr<n>& cdr_;
  std::vector<std::array<std::uint8_t, n + 1>> kuhn_;
  bool surround_negative_;
  Index<n> tiles_{}, chunks_{};
  std::array<uint64_t, n> key_stride_{};
  std::vector<std::uint8_t> cube_simplices_;  // by cube sign pattern
  std::vector<CubeEdge> cube_edges_;          // 3-D: the 19 edges of the cube's Kuhn simplices
  std::vector<CubeCase> cube_cases_;          // 3-D: by cube sign pattern
  std::vector<CubeOp> cube_ops_;
  std::vector<int64_t> active_;  // the active tiles, ascending
  // Pass 1, by active slot: the sign patterns of each tile's cubes (by owned point, axis 0
  // fastest), its vertices before each row of owned points and in all (row_prefix_, one more
  // entry than rows), its simplices.
  std::vector<uint64_t> mask_offset_, row_offset_;
  detail::HugeArray<Mask> masks_;  // every entry written by count_tile (see run)
  detail::HugeArray<RowCount> row_prefix_;
  std::atomic<bool> miscounted_{false};  // pass 1 wrote other than its ranges (cannot happen)
  std::vector<uint64_t> simplices_;
  std::vector<uint64_t> vertex_offset_;  // pass 2, by active slot
};

}  // namespace

template <int n>
Mesh<n> to_mesh(const Cdr<n>& cdr, const MeshOptions& options) {
  if (thin_band<n>(cdr) && !options.allow_thin_band) {
    throw Error("to_mesh: delta " + detail::format_number(cdr.quant.delta()) + " < sigma*sqrt(" +
                std::to_string(n) + ") = " +
                detail::format_number(cdr.frame.sigma * std::sqrt(static_cast<double>(n))) +
                ": a lattice edge crossing the boundary may have a saturated end, and its vertex "
                "is then placed anywhere along it (SPEC §7); remake the image with delta >= "
                "sigma*sqrt(n), or set MeshOptions::allow_thin_band");
  }
  if constexpr (n == 3) {
    if (options.adaptive) return adaptive_mesh(cdr, options);  // issue 14: adaptive_mesh.cpp
  }
  Extractor<n> extractor(cdr);
  return detail::sabotage_mesh<n>(detail::in_arena(options.exec, [&] { return extractor.run(); }));
}

template <int n>
bool thin_band(const Cdr<n>& cdr) noexcept {
  return cdr.quant.delta() < cdr.frame.sigma * std::sqrt(static_cast<double>(n));
}

template bool thin_band<2>(const Cdr<2>&) noexcept;
template bool thin_band<3>(const Cdr<3>&) noexcept;
template bool thin_band<4>(const Cdr<4>&) noexcept;
template Mesh<2> to_mesh<2>(const Cdr<2>&, const MeshOptions&);
template Mesh<3> to_mesh<3>(const Cdr<3>&, const MeshOptions&);
template Mesh<4> to_mesh<4>(const Cdr<4>&, const MeshOptions&);

}  // namespace cedar
