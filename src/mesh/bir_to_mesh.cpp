// SPEC §7, seed Alg 10: BIR → BMR. Every face between a 1-cell and a 0-cell (cells outside the
// domain have the surround value and count) is split into (n−1)! simplices by the Kuhn
// decomposition of the face (kuhn_facet), oriented from the 1-cell out (mesh.hpp).
//
// Vertices sit on the lattice points o + σ·x, x ∈ ℤⁿ. Where the union of 1-cells touches itself
// only along a lower-dimensional face, one lattice point becomes several vertices ("copies"), so
// that the mesh is a manifold. The connectivity rule (docs/decisions.md, "Mesh extraction (BIR)"):
//
// * The boundary faces at a lattice point x are the faces between the 2ⁿ cells x − 1 + {0,1}ⁿ
//   ("x's block") that separate a 1-cell from a 0-cell. Copies of x = groups of these faces.
// * Around each (n−2)-face τ of the lattice (an edge in 3-D, a square in 4-D, a point in 2-D)
//   lie 4 cells, and 0, 2 or 4 boundary faces. With 2, those two faces are joined (they share
//   their (n−2)-simplices on τ). With 4 — the 1-cells touch only along τ, diagonally — the faces
//   are joined in two pairs, by one of two rules:
//     - "solid apart" (the default): the two faces of the same 1-cell are joined; the 1-cells are
//       face-connected only (6-connectivity of the solid in 3-D), the 0-cells pass through τ;
//     - "solid joined": the two faces of the same 0-cell are joined (the 1-cells connect across τ).
//   Solid apart is used unless it cannot give a manifold. A choice at τ is good when every
//   Kuhn simplex ρ of τ (the (n−2)-simplices of the mesh on τ) has a corner c at which the two
//   pairs of faces fall into different copies of c — judged by grouping c's faces with that
//   choice at τ and "solid apart" at c's other diagonal ridges. Otherwise ρ would be on 4
//   simplices: a tunnel of zero width that vertices on the lattice cannot show (e.g. 1-cells
//   touching diagonally along a single edge, face-connected around both of its ends). Solid
//   apart is taken when good, else solid joined when good, else solid apart.
// * The copies of x are the connected components of x's boundary faces under these joins,
//   numbered by their smallest face slot.
// In 2-D this is plain 4-connectivity of the 1-cells. In 3-D it always gives a manifold: around
// x the boundary faces are arcs on the link sphere; under "apart" the two pairs at τ share a copy
// of c iff the two 1-cells are face-connected in c's block, under "joined" only if the two 0-cells
// are, and (Jordan curve theorem on the link sphere) not both; so one of the choices is good, no
// decision changes what another relied on, every edge is on two triangles and every vertex link
// is one cycle. In 4-D a 3-D vertex pinch carried along a lattice edge and capped at both ends
// cannot be resolved by copies of lattice points at all; there the output is still consistently
// oriented and of the exact volume but may be open or non-manifold (docs/decisions.md).
//
// Work: lattice points are grouped in tiles of 8ⁿ points; a chunk of 8ⁿ tiles or a tile whose
// cells (plus a one-cell apron) hold one value is skipped, so cost follows the boundary. Each
// tile is worked by one task (oneTBB), and vertices and simplices are numbered tile by tile in
// tile order, so the output is the same for any thread count.

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cedar/error.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh_extract.hpp"
#include "core/parallel.hpp"
#include "core/sabotage.hpp"
#include "core/window.hpp"

namespace cedar {
namespace {

constexpr int kSide = 8;  // lattice points per tile per axis

template <int n>
class BirMesher {
 public:
  static constexpr int kBlock = 1 << n;                       // cells around a lattice point
  static constexpr int kSlots = n * (1 << (n - 1));           // faces around a lattice point
  static constexpr int kTilePoints = 1 << (3 * n);            // 8ⁿ
  static constexpr int kApron = 2;                            // window cells beyond a tile
  static constexpr int kWindowSide = kSide + 2 * kApron + 1;  // cells [8T − 2, 8T + 9)

  /// The copies of one lattice point: group[slot] ∈ 0..copies−1, or −1 (no boundary face).
  struct Point {
    std::int32_t local;   // linear index inside its tile (axis 0 fastest)
    std::uint32_t first;  // the index of its first copy, relative to the tile's first vertex
    std::array<std::int8_t, kSlots> group;
  };
  struct Tile {
    std::int64_t key;  // linear index of the tile in the tile lattice
    Index<n> tile;
    std::vector<Point> points;
    std::uint32_t copies = 0;
    std::uint64_t first_vertex = 0;
    std::vector<typename Mesh<n>::Simplex> simplices;
  };

  BirMesher(const Bir<n>& bir, const MeshOptions& options) : bir_(bir), options_(options) {
    if (bir.surround != 0 && bir.surround != 1)
      throw Error("to_mesh: BIR surround: must be 0 or 1, got " + std::to_string(bir.surround));
    for (int i = 0; i < n; ++i) {
      tiles_[i] = bir.frame.size[i] / kSide + 1;  // lattice points 0..N_i
      chunks_[i] = (tiles_[i] + kSide - 1) / kSide;
    }
    facets_ = {};
    for (int i = 0; i < n; ++i)
      for (int side = 0; side < 2; ++side) facets_[2 * i + side] = kuhn_facet<n>(i, side);
    // The Kuhn simplices of an (n−2)-cube, as chains of bit masks over its own n−2 axes.
    std::array<int, n - 2 == 0 ? 1 : n - 2> pi{};
    const int k = n - 2;
    std::iota(pi.begin(), pi.begin() + k, 0);
    do {
      std::vector<int> chain{0};
      for (int j = 0; j < k; ++j)
        chain.push_back(chain.back() | (1 << pi[static_cast<std::size_t>(j)]));
      ridge_simplices_.push_back(chain);
    } while (std::next_permutation(pi.begin(), pi.begin() + k));
  }

  Mesh<n> run() {
    Mesh<n> mesh;
    detail::in_arena(options_.exec, [&] {
      find_tiles();
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, active_.size(), 1),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t t = r.begin(); t < r.end(); ++t) group_tile(active_[t]);
                        });
      if (bad_value_.load()) {
        throw Error("to_mesh: the BIR holds a cell value other than 0 and 1 (first seen at cell " +
                    detail::index_text<n>(bad_cell_) + ")");
      }
      std::uint64_t total = 0;
      for (Tile& t : active_) {
        t.first_vertex = total;
        total += t.copies;
      }
      if (total > std::numeric_limits<std::uint32_t>::max())
        throw Error("to_mesh: the mesh would have " + std::to_string(total) +
                    " vertices, more than 32-bit indices hold");
      mesh.vertices.resize(static_cast<std::size_t>(total));
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, active_.size(), 1),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t t = r.begin(); t < r.end(); ++t)
                            emit_tile(active_[t], mesh.vertices);
                        });
    });
    std::size_t count = 0;
    for (const Tile& t : active_) count += t.simplices.size();
    mesh.simplices.reserve(count);
    for (Tile& t : active_) {
      mesh.simplices.insert(mesh.simplices.end(), t.simplices.begin(), t.simplices.end());
      t.simplices = {};
    }
    return mesh;
  }

 private:
  // ---- which tiles to walk ------------------------------------------------------------------

  /// True when the cells lo ≤ q < hi all hold 0, or all hold 1 (judged from uniform storage).
  bool quiet(const Index<n>& lo, const Index<n>& hi) const {
    return detail::window_uniform<n>(bir_, lo, hi, 0) || detail::window_uniform<n>(bir_, lo, hi, 1);
  }

  void find_tiles() {
    std::int64_t chunk_count = 1;
    for (int i = 0; i < n; ++i) chunk_count *= chunks_[i];
    std::vector<std::vector<Tile>> found(static_cast<std::size_t>(chunk_count));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, chunk_count, 1),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        for (std::int64_t j = r.begin(); j < r.end(); ++j)
                          find_in_chunk(detail::unlinear<n>(j, chunks_),
                                        found[static_cast<std::size_t>(j)]);
                      });
    for (auto& f : found)
      for (Tile& t : f) active_.push_back(std::move(t));
    std::sort(active_.begin(), active_.end(),
              [](const Tile& a, const Tile& b) { return a.key < b.key; });
  }

  void find_in_chunk(const Index<n>& c, std::vector<Tile>& out) const {
    const std::int64_t span = std::int64_t{kSide} * kSide;
    Index<n> lo, hi, tlo, thi;
    for (int i = 0; i < n; ++i) {
      lo[i] = c[i] * span - 1;  // the cells around lattice points c·64 … c·64 + 63
      hi[i] = (c[i] + 1) * span;
      tlo[i] = c[i] * kSide;
      thi[i] = std::min<std::int64_t>(tiles_[i], (c[i] + 1) * kSide);
    }
    if (quiet(lo, hi)) return;
    detail::for_each_index<n>(tlo, thi, [&](const Index<n>& t) {
      Index<n> a, b;
      for (int i = 0; i < n; ++i) {
        a[i] = t[i] * kSide - 1;
        b[i] = (t[i] + 1) * kSide;
      }
      if (quiet(a, b)) return;
      Tile tile;
      tile.tile = t;
      tile.key = tile_key(t);
      out.push_back(std::move(tile));
    });
  }

  std::int64_t tile_key(const Index<n>& t) const noexcept {
    std::int64_t k = 0;
    for (int i = n - 1; i >= 0; --i) k = k * tiles_[i] + t[i];
    return k;
  }

  // ---- the copies of the lattice points of one tile --------------------------------------------

  /// The cell values of a window around a tile (surround outside the domain).
  struct Cells {
    detail::Window<n> w;
    std::int32_t at(const Index<n>& q) const noexcept { return w.at(q); }
  };

  /// Cell b (bit mask) of the block of lattice point x: x − 1 + b.
  static Index<n> block_cell(const Index<n>& x, int b) noexcept {
    Index<n> q;
    for (int i = 0; i < n; ++i) q[i] = x[i] - 1 + ((b >> i) & 1);
    return q;
  }

  /// The face slot (axis i, the block mask b with bit i cleared) of the face between cells b and
  /// b ^ (1 << i) of a block: i·2^(n−1) + (b without bit i).
  static int slot_of(int i, int b) noexcept {
    const int low = b & ((1 << i) - 1);
    const int high = (b >> (i + 1)) << i;
    return i * (1 << (n - 1)) + (low | high);
  }

  /// An (n−2)-face τ: the two axes i < j it is perpendicular to, and its lowest corner.
  struct Ridge {
    int i, j;
    Index<n> low;
    bool operator==(const Ridge&) const = default;
  };
  /// A trial decision for one ridge (the others of the point then keep their 1-cells apart).
  struct Probe {
    Ridge ridge;
    bool apart;
  };

  /// The slot, in the block of lattice point c, of the face between cell a and its neighbour
  /// across axis `axis` on the side `up` (both cells in c's block).
  static int slot_at(const Index<n>& c, const Index<n>& a, int axis, bool up) noexcept {
    Index<n> lower = a;
    if (!up) lower[axis] -= 1;
    int m = 0;
    for (int k = 0; k < n; ++k)
      if (lower[k] - (c[k] - 1) == 1) m |= 1 << k;
    return slot_of(axis, m & ~(1 << axis));
  }

  /// The rule of the file comment for ridge τ whose four cells are c00 = `base`, base + e_i,
  /// base + e_j, base + e_i + e_j, two of them diagonal 1-cells: true = "solid apart". A choice
  /// is good when every Kuhn simplex ρ of τ has a corner whose copies keep the two pairs of faces
  /// apart, judged with that choice at τ and "apart" at the corner's other ridges; "apart" is
  /// preferred; when neither is good (4-D only, see docs/decisions.md) "apart" is kept.
  bool solid_apart(const Cells& cells, const Ridge& ridge, const Index<n>& base) {
    std::array<int, n> others{};
    int k = 0;
    for (int a = 0; a < n; ++a)
      if (a != ridge.i && a != ridge.j) others[static_cast<std::size_t>(k++)] = a;
    Index<n> b10 = base, b01 = base;
    b10[ridge.i] += 1;
    b01[ridge.j] += 1;
    for (const bool apart : {true, false}) {
      const Probe probe{ridge, apart};
      bool good = true;
      for (const std::vector<int>& rho : ridge_simplices_) {
        bool separated_somewhere = false;
        for (const int mask : rho) {
          Index<n> c = ridge.low;
          for (int a = 0; a < k; ++a) c[others[static_cast<std::size_t>(a)]] += (mask >> a) & 1;
          std::array<std::int8_t, kSlots> g;
          group_point(cells, c, g, &probe);
          const auto at = [&](const Index<n>& cell, int axis, bool up) {
            return g[static_cast<std::size_t>(slot_at(c, cell, axis, up))];
          };
          const std::int8_t fa = at(base, ridge.i, true), fc = at(base, ridge.j, true);
          const std::int8_t fb = at(b01, ridge.i, true), fd = at(b10, ridge.j, true);
          if (!(fa == fb && fa == fc && fa == fd)) {
            separated_somewhere = true;
            break;
          }
        }
        if (!separated_somewhere) {
          good = false;
          break;
        }
      }
      if (good) return apart;
    }
    return true;
  }

  static int find(std::array<int, kSlots>& parent, int a) noexcept {
    while (parent[static_cast<std::size_t>(a)] != a) {
      parent[static_cast<std::size_t>(a)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
      a = parent[static_cast<std::size_t>(a)];
    }
    return a;
  }
  static void unite(std::array<int, kSlots>& parent, int a, int b) noexcept {
    a = find(parent, a);
    b = find(parent, b);
    if (a < b) std::swap(a, b);
    parent[static_cast<std::size_t>(a)] = b;  // the smaller slot is the root
  }

  /// The face groups of lattice point x; returns the number of copies (0: no boundary face).
  int group_point(const Cells& cells, const Index<n>& x, std::array<std::int8_t, kSlots>& group,
                  const Probe* probe = nullptr) {
    std::array<std::int32_t, kBlock> v{};
    for (int m = 0; m < kBlock; ++m) v[static_cast<std::size_t>(m)] = cells.at(block_cell(x, m));
    bool any = false;
    for (int m = 0; m < kBlock; ++m) any = any || v[static_cast<std::size_t>(m)] != v[0];
    group.fill(-1);
    if (!any) return 0;
    std::array<int, kSlots> parent;
    std::iota(parent.begin(), parent.end(), 0);
    std::array<bool, kSlots> boundary{};
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < kBlock; ++m)
        if (!((m >> i) & 1))
          boundary[static_cast<std::size_t>(slot_of(i, m))] =
              v[static_cast<std::size_t>(m)] != v[static_cast<std::size_t>(m | (1 << i))];
    // Each (n−2)-face τ through x: axes i < j fixed at x, the others on the side `rest` picks.
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const int fixed = (1 << i) | (1 << j);
        for (int rest = 0; rest < kBlock; ++rest) {
          if (rest & fixed) continue;
          const int c00 = rest, c10 = rest | (1 << i), c01 = rest | (1 << j);
          // The four faces around τ: (cells, slot).
          const int f_a = slot_of(i, c00);  // c00 | c10
          const int f_b = slot_of(i, c01);  // c01 | c11
          const int f_c = slot_of(j, c00);  // c00 | c01
          const int f_d = slot_of(j, c10);  // c10 | c11
          std::array<int, 4> on{};
          int count = 0;
          for (const int f : {f_a, f_b, f_c, f_d})
            if (boundary[static_cast<std::size_t>(f)]) on[static_cast<std::size_t>(count++)] = f;
          if (count == 2) {
            unite(parent, on[0], on[1]);
          } else if (count == 4) {
            // Diagonal: c00 and c11 have one value, c10 and c01 the other.
            const bool c00_solid = v[static_cast<std::size_t>(c00)] == 1;
            Ridge ridge{i, j, x};  // its lowest corner
            for (int a = 0; a < n; ++a)
              if (a != i && a != j && !((rest >> a) & 1)) ridge.low[a] -= 1;
            const bool apart = probe == nullptr ? solid_apart(cells, ridge, block_cell(x, c00))
                               : probe->ridge == ridge ? probe->apart
                                                       : true;
            // Join the two faces of the same cell of the class kept apart.
            if (apart == c00_solid) {   // c00 / c11 kept apart
              unite(parent, f_a, f_c);  // the faces of c00
              unite(parent, f_b, f_d);  // the faces of c11
            } else {                    // c10 / c01 kept apart
              unite(parent, f_a, f_d);  // the faces of c10
              unite(parent, f_b, f_c);  // the faces of c01
            }
          }
        }
      }
    }
    int copies = 0;
    std::array<std::int8_t, kSlots> ordinal;
    ordinal.fill(-1);
    for (int s = 0; s < kSlots; ++s) {
      if (!boundary[static_cast<std::size_t>(s)]) continue;
      const int root = find(parent, s);
      if (ordinal[static_cast<std::size_t>(root)] < 0)
        ordinal[static_cast<std::size_t>(root)] = static_cast<std::int8_t>(copies++);
      group[static_cast<std::size_t>(s)] = ordinal[static_cast<std::size_t>(root)];
    }
    return copies;
  }

  void group_tile(Tile& tile) {
    Cells cells;
    Index<n> lo, extent;
    for (int i = 0; i < n; ++i) {
      lo[i] = tile.tile[i] * kSide - kApron - 1;
      extent[i] = kWindowSide;
    }
    detail::fill_window<n>(bir_, lo, extent, cells.w);
    for (std::size_t k = 0; k < cells.w.values.size(); ++k) {
      const std::int32_t value = cells.w.values[k];
      if (value != 0 && value != 1) {
        if (!bad_value_.exchange(true)) {
          bad_cell_ = detail::unlinear<n>(static_cast<std::int64_t>(k), extent);
          for (int i = 0; i < n; ++i) bad_cell_[i] += lo[i];
        }
        return;
      }
    }
    // Offsets, in the window, of the cells of a point's block from its lowest cell: a point whose
    // block holds one value is skipped without further work.
    std::array<std::int64_t, kBlock> delta{};
    for (int m = 0; m < kBlock; ++m)
      for (int i = 0; i < n; ++i)
        if ((m >> i) & 1) delta[static_cast<std::size_t>(m)] += cells.w.stride[i];
    std::uint32_t copies = 0;
    for (int local = 0; local < kTilePoints; ++local) {
      Index<n> x;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        x[i] = tile.tile[i] * kSide + ((local >> (3 * i)) & 7);
        inside = inside && x[i] <= bir_.frame.size[i];
      }
      if (!inside) continue;
      Index<n> corner;
      for (int i = 0; i < n; ++i) corner[i] = x[i] - 1;
      const std::int32_t* base = cells.w.values.data() + cells.w.offset(corner);
      bool uniform = true;
      for (int m = 1; m < kBlock && uniform; ++m)
        uniform = base[delta[static_cast<std::size_t>(m)]] == base[0];
      if (uniform) continue;
      Point p;
      p.local = local;
      p.first = copies;
      const int c = group_point(cells, x, p.group);
      if (c == 0) continue;
      copies += static_cast<std::uint32_t>(c);
      tile.points.push_back(p);
    }
    tile.copies = copies;
  }

  // ---- vertices and simplices ------------------------------------------------------------------

  /// The global index of the copy of lattice point x that face `slot` of x's block belongs to.
  std::uint32_t vertex_of(const Index<n>& x, int slot) const {
    Index<n> t;
    int local = 0;
    for (int i = n - 1; i >= 0; --i) {
      t[i] = x[i] / kSide;
      local = local * kSide + static_cast<int>(x[i] % kSide);
    }
    const std::int64_t key = tile_key(t);
    const auto tile = std::lower_bound(active_.begin(), active_.end(), key,
                                       [](const Tile& a, std::int64_t k) { return a.key < k; });
    const auto point = std::lower_bound(tile->points.begin(), tile->points.end(), local,
                                        [](const Point& p, int l) { return p.local < l; });
    return static_cast<std::uint32_t>(
        tile->first_vertex + point->first +
        static_cast<std::uint32_t>(point->group[static_cast<std::size_t>(slot)]));
  }

  void emit_tile(Tile& tile, std::vector<Vec<n>>& vertices) const {
    const Frame<n>& f = bir_.frame;
    for (const Point& p : tile.points) {
      Index<n> x;
      for (int i = 0; i < n; ++i) x[i] = tile.tile[i] * kSide + ((p.local >> (3 * i)) & 7);
      Vec<n> position;
      for (int i = 0; i < n; ++i) position[i] = f.origin[i] + f.sigma * static_cast<double>(x[i]);
      int copies = 0;
      for (const std::int8_t g : p.group) copies = std::max(copies, g + 1);
      for (int c = 0; c < copies; ++c)
        vertices[static_cast<std::size_t>(tile.first_vertex + p.first) +
                 static_cast<std::size_t>(c)] = position;
      // The faces whose lowest corner is x: perpendicular to axis i, spanning the other axes
      // upward — between block cells m = (all other bits 1, bit i 0) and m | (1 << i).
      for (int i = 0; i < n; ++i) {
        const int m = (kBlock - 1) & ~(1 << i);
        const int slot = slot_of(i, m);
        if (p.group[static_cast<std::size_t>(slot)] < 0) continue;
        const Index<n> below = block_cell(x, m);
        const Index<n> above = block_cell(x, m | (1 << i));
        const bool below_solid = bir_.value(below) == 1;
        const Index<n>& solid = below_solid ? below : above;
        // Kuhn facet of the solid cell's cube on this face: side 1 when the face is its top.
        for (const auto& s : facets_[static_cast<std::size_t>(2 * i + (below_solid ? 1 : 0))]) {
          typename Mesh<n>::Simplex out;
          for (int k = 0; k < n; ++k) {
            const std::uint8_t corner = s[static_cast<std::size_t>(k)];
            Index<n> y;
            for (int a = 0; a < n; ++a) y[a] = solid[a] + ((corner >> a) & 1);
            // The face seen from y: the block mask of the two cells relative to y.
            int mb = 0;
            for (int a = 0; a < n; ++a)
              if (below[a] - (y[a] - 1) == 1) mb |= 1 << a;
            out[static_cast<std::size_t>(k)] = vertex_of(y, slot_of(i, mb & ~(1 << i)));
          }
          tile.simplices.push_back(out);
        }
      }
    }
  }

  const Bir<n>& bir_;
  const MeshOptions& options_;
  Index<n> tiles_{};
  Index<n> chunks_{};
  std::array<std::vector<std::array<std::uint8_t, n>>, 2 * n> facets_;
  std::vector<std::vector<int>> ridge_simplices_;
  std::vector<Tile> active_;
  std::atomic<bool> bad_value_{false};
  Index<n> bad_cell_{};
};

}  // namespace

template <int n>
Mesh<n> to_mesh(const Bir<n>& bir, const MeshOptions& options) {
  return detail::sabotage_mesh<n>(BirMesher<n>(bir, options).run());  // core/sabotage.hpp
}

template Mesh<2> to_mesh<2>(const Bir<2>&, const MeshOptions&);
template Mesh<3> to_mesh<3>(const Bir<3>&, const MeshOptions&);
template Mesh<4> to_mesh<4>(const Bir<4>&, const MeshOptions&);

}  // namespace cedar
