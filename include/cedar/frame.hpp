#pragma once
// SPEC §0 [seed eq 3.5–3.7]: the cell lattice of an image. Cell p ∈ ℤⁿ is the closed box
// o + σ·[p, p + 1]; its centre is ċ(p) = o + σ·(p + ½·1); the domain is o + [0, σN].
// Certified computations use the interval enclosures below, never the rounded doubles.

#include <array>
#include <cstdint>
#include <string>

#include "cedar/interval.hpp"
#include "cedar/vec.hpp"

namespace cedar {

/// A cell index (or a size, or a count per axis).
template <int n>
using Index = Vec<n, std::int64_t>;

/// Limits every image's frame must respect (checked by Frame::make and by every file reader
/// before it allocates anything). Grid limits (chunks) are in grid.hpp.
inline constexpr std::int64_t kMaxCellsPerAxis = std::int64_t{1} << 31;
inline constexpr std::int64_t kMaxCells = std::int64_t{1} << 40;

template <int n>
struct Frame {
  double sigma = 1.0;  ///< cell size, > 0
  Vec<n> origin{};     ///< o, the corner of cell 0
  Index<n> size{};     ///< N, cells per axis, each ≥ 1

  /// A validated frame; throws cedar::Error naming the field ("sigma: must be > 0, got -1").
  static Frame make(double sigma, const Vec<n>& origin, const Index<n>& size);

  /// ∏ N_i.
  std::int64_t cell_count() const noexcept;
  bool contains(const Index<n>& p) const noexcept;

  /// Enclosure of the closed cell box o + σ·[p, p + 1].
  IBox<n> cell_box(const Index<n>& p) const noexcept;
  /// Enclosure of the centre o + σ·(p + ½).
  IBox<n> centre(const Index<n>& p) const noexcept;
  /// Enclosure of the box hull of the centres of the cells lo ≤ p < hi (lo < hi per axis).
  IBox<n> centres_hull(const Index<n>& lo, const Index<n>& hi) const noexcept;
  /// The centre rounded to nearest (for display and meshes, not for certified decisions).
  Vec<n> centre_point(const Index<n>& p) const noexcept;
  /// Enclosure of the domain box o + [0, σN].
  IBox<n> domain() const noexcept;

  bool operator==(const Frame&) const = default;
};

extern template struct Frame<1>;
extern template struct Frame<2>;
extern template struct Frame<3>;
extern template struct Frame<4>;

}  // namespace cedar
