#pragma once
// SPEC §6.1: the distance from the centres of a coarse grid to a union of closed fine cells — the
// shared kernel of BIR → CDR (SPEC §6.2) and TIR → CDR (SPEC §6.3, seed Alg 14). Internal API.
//
// Problem. A fine image (cell size σ_f, origin o, size N_f, surround value v) and a class C of
// its values (ValueClass: lo ≤ value ≤ hi) define a set of closed fine cell boxes, the cells
// outside the domain included when v ∈ C. A coarse grid has cell size σ = k·σ_f (integer k ≥ 1),
// the same origin and ⌈N_f / k⌉ cells per axis. For every coarse centre c we want
//     D(c) = min over boxes β ∈ C of dist(c, β),  dist² = Σᵢ max(0, |cᵢ − βᵢ.centre| − σ_f/2)²,
// clipped at Dmax (callers only care about values below their δ).
//
// Exactness. In units of h = σ_f/2 measured from o, fine cell p is the box [2p, 2p + 2] and the
// coarse centre q sits at the integer point X = k(2q + 1) (a fine centre for odd k, a fine vertex
// for even k). Per axis the gap from X to [2p, 2p + 2] is max(0, |X − 2p − 1| − 1), an integer, so
// D² = h²·S with S an integer. The kernel computes S exactly (int64 arithmetic) and clips it at
// S_clip = ⌈(Dmax/h)²⌉ (rounded up, so h·√S_clip ≥ Dmax). A certified lower bound of D follows
// with one downward-rounded square root and product (lower_bound()): never an overestimate.
//
// Algorithm (separable and narrow-band). S is a squared Euclidean distance transform of a point
// set on the doubled lattice: min over p of Σᵢ hᵢ(Xᵢ, pᵢ) with hᵢ = min over the three lattice
// points Yᵢ ∈ {2pᵢ, 2pᵢ + 1, 2pᵢ + 2} of (Xᵢ − Yᵢ)². It is computed axis by axis: axis 0 on the
// cells' class bits, 64 to a word, the nearest C cell on each side of a query found by counting
// leading / trailing zeros; every further axis by the lower envelope of parabolas (Meijster et al.
// 2000) over the 2L + 1 doubled positions of a line, where position 2j + 1 carries the value of
// fine cell j and position 2j the smaller of cells j − 1 and j. Each pass is linear in the line
// length and evaluates only the coarse query positions, so after pass i the block has shrunk by k
// along axes 0..i. Values ≥ S_clip are dropped as they arise (they can only grow).
//   Work is done per coarse tile (8ⁿ coarse cells, 8k fine cells per axis) on a dense block of
// the fine cells it covers plus an apron of A fine cells, the smallest A with (2A + 1)² ≥ S_clip
// (every cell farther away is at least Dmax from every centre of the tile). A coarse tile whose
// block holds only C cells is uniform 0, one with no C cell is uniform S_clip. This is decided
// without computing: each fine chunk that is not of one class keeps, from one parallel pass in
// the constructor, its tiles' class flags and for every mixed tile its cells' class bits (one bit
// a cell); a coarse chunk is decided from the fine chunks' flags, a coarse tile from the fine
// tiles' flags and, where those are mixed, from the very cells its block would read. So the cost
// follows the cells near C's boundary: one flag per fine chunk, one read of each mixed fine tile,
// and (8k + 2A)ⁿ bit operations per coarse tile within A of the boundary. When (8k + 2A)ⁿ exceeds
// kMaxBlockCells, a tile is split into sub-blocks of b = 4, 2 or 1 coarse cells per axis (same
// results). Measured by bench/cell_set_distance_bench.
//
// Threads. The constructor's flag computation and cell_set_distance() run tbb::parallel_for
// over chunks; every chunk's result depends only on the input, so results are identical for any
// thread count.

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/convert.hpp"
#include "cedar/grid.hpp"
#include "cedar/image.hpp"

namespace cedar::detail {

/// A class of cell values: the cells whose value v satisfies lo ≤ v ≤ hi.
struct ValueClass {
  std::int32_t lo = std::numeric_limits<std::int32_t>::min();
  std::int32_t hi = std::numeric_limits<std::int32_t>::max();
  constexpr bool contains(std::int32_t v) const noexcept { return lo <= v && v <= hi; }
};

/// The kernel of SPEC §6.1 for one fine image, one class and one coarsening (see the file comment).
/// Holds a reference to the fine image, which must outlive it. Thread-safe after construction
/// (tile() only reads; each thread passes its own Workspace).
template <int n>
class CellSetDistance {
 public:
  static constexpr int kTileSide = Grid<n>::kTileSide;
  static constexpr int kTileCells = Grid<n>::kTileCells;
  /// The largest dense block of fine cells one tile computation may use (memory per thread).
  static constexpr std::int64_t kMaxBlockCells = std::int64_t{1} << 22;
  /// The largest apron, in fine cells (keeps S_clip < 2³¹).
  static constexpr std::int64_t kMaxApron = 16384;

  /// Validates k ≥ 1, Dmax finite and > 0, and that a block fits kMaxBlockCells; throws
  /// cedar::Error otherwise. Computes the per-tile class flags of the fine image (uses oneTBB:
  /// call it inside the task_arena that should do the work).
  CellSetDistance(const ImageBase<n>& fine, ValueClass cls, int k, double dmax);
  ~CellSetDistance();
  CellSetDistance(const CellSetDistance&) = delete;
  CellSetDistance& operator=(const CellSetDistance&) = delete;

  int k() const noexcept { return k_; }
  /// ⌈N_f / k⌉ per axis.
  const Index<n>& coarse_size() const noexcept { return coarse_size_; }
  /// S_clip: S values are reported as min(S, S_clip); S_clip means "D ≥ Dmax".
  std::int64_t clip() const noexcept { return clip_; }
  double dmax() const noexcept { return dmax_; }
  /// A: fine cells of apron around a tile's footprint.
  std::int64_t apron() const noexcept { return apron_; }
  /// Coarse cells per axis of one dense block (8, or 4, 2, 1 for very large blocks).
  int block_side() const noexcept { return block_; }
  /// The value class C, and whether the fine surround belongs to it.
  ValueClass value_class() const noexcept { return cls_; }
  bool surround_in_class() const noexcept { return surround_flag_ == kInClass; }

  /// What a coarse tile's (or chunk's) values are known to be without computing them.
  enum class Kind : std::uint8_t {
    zero,     ///< every S is 0 (every fine cell near it is in C)
    clipped,  ///< every S is S_clip (no fine cell within Dmax is in C)
    mixed,    ///< compute with tile()
  };
  /// Coarse chunk c (64ⁿ coarse cells), any c ∈ ℤⁿ.
  Kind chunk_kind(const Index<n>& c) const noexcept;
  /// Coarse tile t (8ⁿ coarse cells, 8t ≤ q < 8t + 8), any t ∈ ℤⁿ (the surround ring included).
  Kind tile_kind(const Index<n>& t) const noexcept;

  /// Scratch memory of one thread.
  struct Workspace {
    std::vector<std::uint64_t> bits;           // the block's cells in C, per line along axis 0
    std::vector<std::int64_t> a, b;            // pass buffers
    std::vector<std::int64_t> line, envelope;  // one line and its doubled positions
    std::vector<std::int64_t> sites, starts;   // the lower envelope
    std::vector<std::int64_t> out;             // one sub-block's results
  };
  /// The exact S = D²/h² (clipped at S_clip) of the 8ⁿ coarse cells of tile t, axis 0 fastest,
  /// for any t ∈ ℤⁿ (cells beyond the coarse grid are computed too: they are the surround ring).
  void tile(const Index<n>& t, std::span<std::int32_t> squared, Workspace& ws) const;

  /// A certified lower bound of D = h·√S: RD(h·RD(√S)), or Dmax when S ≥ S_clip; at most Dmax.
  /// PRECONDITION: inside RoundingScope(upward).
  double lower_bound(std::int64_t squared) const noexcept;

 private:
  static constexpr std::uint8_t kInClass = 1, kOutOfClass = 2;
  std::uint8_t flag_of(std::int32_t v) const noexcept {
    return cls_.contains(v) ? kInClass : kOutOfClass;
  }
  // The class flags of fine tile ft (any ft ∈ ℤⁿ), and for a mixed tile its bits: kTileCells / 8
  // bytes, byte r holding the cells 8r..8r + 7 (one row along axis 0), bit x set when cell 8r + x
  // is in C (cells beyond the grid: the surround's class). Null for a tile that is not mixed.
  const std::uint8_t* fine_tile(const Index<n>& ft, std::uint8_t& flags) const noexcept;
  // OR of the flags of the fine tiles lo ≤ ft < hi, and of the fine cells lo ≤ p < hi.
  std::uint8_t fine_tiles_flags(const Index<n>& lo, const Index<n>& hi) const noexcept;
  std::uint8_t fine_cells_flags(const Index<n>& lo, const Index<n>& hi) const noexcept;
  static Kind kind_of(std::uint8_t flags) noexcept {
    return flags == kInClass ? Kind::zero : flags == kOutOfClass ? Kind::clipped : Kind::mixed;
  }
  void block(const Index<n>& first, Workspace& ws) const;
  void fill_block(const Index<n>& origin, std::int64_t side, Workspace& ws) const;

  const ImageBase<n>& fine_;
  ValueClass cls_;
  int k_;
  double dmax_;
  double half_sigma_lo_;  // RD(σ_f / 2)
  std::int64_t clip_ = 0;
  std::int64_t apron_ = 0;
  int block_ = 8;
  Index<n> coarse_size_{};
  Index<n> fine_chunks_{};  // fine chunks per axis
  std::uint8_t surround_flag_ = kOutOfClass;
  // Per fine chunk that is not of one class: its tiles' flags and the bits of its mixed tiles.
  struct ChunkTable {
    std::array<std::uint8_t, static_cast<std::size_t>(kTileCells)> flags;  // per tile (8ⁿ tiles)
    std::array<std::int32_t, static_cast<std::size_t>(kTileCells)> slot;   // into bits, or −1
    std::vector<std::uint8_t> bits;  // kTileCells / 8 bytes per mixed tile
  };
  std::vector<std::uint8_t> chunk_flags_;            // per fine chunk: OR of its cells' flags
  std::vector<std::unique_ptr<ChunkTable>> tables_;  // per fine chunk, or null (one class)
};

extern template class CellSetDistance<1>;
extern template class CellSetDistance<2>;
extern template class CellSetDistance<3>;
extern template class CellSetDistance<4>;

/// The kernel over the whole coarse grid: a Grid of the exact S values (clipped at
/// kernel.clip()), built chunk by chunk in parallel in an arena of exec's threads.
template <int n>
Grid<n> cell_set_distance(const CellSetDistance<n>& kernel, const Exec& exec = {});

/// SPEC §6.2 / §6.3: a CDR with σ = k·σ_f, the same origin and ⌈N_f / k⌉ cells from a fine image
/// whose cells split into interior and exterior certainties. `not_interior` is the class of the
/// cells that are not certainly inside (BIR: 0; TIR: 0 and +1), `not_exterior` the cells not
/// certainly outside (BIR: 1; TIR: −1 and 0). A centre with D(not_interior) > 0 lies in the
/// interior of the union of interior cells: u = −min(m, ⌊D/γ + ½⌋), rounded down; symmetrically
/// for the exterior; else 0. The surround is −m or +m by the class of the fine surround, and is
/// checked (the ring of coarse cells just outside the domain must quantise to it; outside cells
/// farther away are farther from every fine cell of the domain): otherwise cedar::Error.
/// `what` names the conversion in messages.
template <int n>
Cdr<n> coarsen_to_cdr(const ImageBase<n>& fine, ValueClass not_interior, ValueClass not_exterior,
                      int k, const Quant& quant, const ConvertOptions& options, const char* what);

}  // namespace cedar::detail
