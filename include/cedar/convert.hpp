#pragma once
// SPEC §4: from an interval distance representation (a Shape) to images, with hierarchical
// interval pruning (chunk → tile → sub-block → cell), in parallel with oneTBB. Results are the
// same bit for bit for any thread count and with or without pruning.
//
//   to_bir [seed Alg 8]: B[p] = 1 iff h̃(ċ(p)).hi ≤ 0. Not conservative (samples centres only).
//   to_tir [seed Alg 9]: −1 if h̃(cell).hi < 0, +1 if h̃(cell).lo > 0, else 0. Conservative.
//   to_cdr [seed §7.1]:  x = h̃(ċ(p)); +min(m, ⌊x.lo/γ + ½⌋) if x.lo > 0,
//                        −min(m, ⌊−x.hi/γ + ½⌋) if x.hi < 0, else 0 (rounded down: valid).
//
// The surround value is certified from the shape's bounding box (Shape::bounds): exterior when
// the box, grown by the claim the surround makes, lies inside the domain; interior when the same
// holds for the complement; otherwise the conversion fails with a message that says so.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/shape.hpp"
#include "cedar/tir.hpp"

namespace cedar {

struct ConvertOptions {
  int threads = 0;    ///< worker threads; 0 = all the machine has
  bool prune = true;  ///< hierarchical interval pruning (false: every cell on its own; for tests)
  /// Called with the fraction done (0..1), from the calling thread's context under a lock; keep
  /// it short. May be empty.
  std::function<void(double)> progress;
};

struct ConvertStats {
  std::int64_t block_evaluations = 0;  ///< interval evaluations on blocks of more than one cell
  std::int64_t cell_evaluations = 0;   ///< interval evaluations on single cells
  std::int64_t tape_prunings = 0;      ///< tapes shortened for a block
};

template <int n>
Bir<n> to_bir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options = {},
              ConvertStats* stats = nullptr);
template <int n>
Tir<n> to_tir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options = {},
              ConvertStats* stats = nullptr);
template <int n>
Cdr<n> to_cdr(const Shape<n>& shape, const Frame<n>& frame, const Quant& quant,
              const ConvertOptions& options = {}, ConvertStats* stats = nullptr);

/// The CDR value certified by an interval x of the signed distance at a cell centre (SPEC §4).
std::int32_t quantize(const Interval& x, const Quant& quant) noexcept;

/// A frame of cell size sigma covering `domain` (origin at its min corner, N = ⌈extent / σ⌉).
template <int n>
Frame<n> frame_covering(const Box<n>& domain, double sigma);
/// A frame of cell size sigma covering the shape's certified bounding box grown by `pad`, its
/// origin snapped to a whole multiple of sigma. Throws when the shape is unbounded or empty.
template <int n>
Frame<n> frame_around(const Shape<n>& shape, double sigma, double pad);

}  // namespace cedar
