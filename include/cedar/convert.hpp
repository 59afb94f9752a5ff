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

#include <cstdint>
#include <functional>
#include <optional>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/scene.hpp"
#include "cedar/shape.hpp"
#include "cedar/tir.hpp"

namespace cedar {

struct ConvertOptions {
  Exec exec;          ///< threads, progress, cancellation (include/cedar/exec.hpp)
  bool prune = true;  ///< hierarchical interval pruning (false: every cell on its own; for tests)
  std::uint64_t seed = 0;  ///< TIR → BIR dilation: the seed of the tie rule (SPEC §6.6)
  /// to_bir / to_tir / to_cdr of a shape: compute only the chunks (64ⁿ cells; linear index, axis
  /// 0 fastest, as Grid numbers them) for which this returns true; the others are left uniform at
  /// the surround value. A chunk's content depends only on its own cells, so images computed
  /// with complementary filters combine, chunk by chunk, into exactly the unfiltered image — the
  /// way one image's work is split across processes or streamed window by window. Empty: all.
  std::function<bool(std::int64_t chunk)> chunk_filter;
};

/// What a conversion from a shape did (to_*_with_stats).
struct ConvertStats {
  std::int64_t block_evaluations = 0;  ///< interval evaluations on blocks of more than one cell
  std::int64_t cell_evaluations = 0;   ///< interval evaluations on single cells
  std::int64_t tape_prunings = 0;      ///< tapes shortened for a block
  /// The counts of two conversions (e.g. of separate chunks) added.
  ConvertStats& operator+=(const ConvertStats& o) noexcept {
    block_evaluations += o.block_evaluations;
    cell_evaluations += o.cell_evaluations;
    tape_prunings += o.tape_prunings;
    return *this;
  }
};

/// An image with the statistics of the conversion that made it.
template <class Image>
struct Converted {
  Image image;
  ConvertStats stats;
};

template <int n>
Converted<Bir<n>> to_bir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options = {});
template <int n>
Converted<Tir<n>> to_tir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options = {});
template <int n>
Converted<Cdr<n>> to_cdr_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const Quant& quant, const ConvertOptions& options = {});

/// The same conversions, without their statistics.
template <int n>
Bir<n> to_bir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options = {}) {
  return to_bir_with_stats<n>(shape, frame, options).image;
}
template <int n>
Tir<n> to_tir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options = {}) {
  return to_tir_with_stats<n>(shape, frame, options).image;
}
template <int n>
Cdr<n> to_cdr(const Shape<n>& shape, const Frame<n>& frame, const Quant& quant,
              const ConvertOptions& options = {}) {
  return to_cdr_with_stats<n>(shape, frame, quant, options).image;
}

/// SPEC §6.2 [seed §7.2]: BIR → CDR, coarsening by k ≥ 1 (σ = k·σ_f, same origin, ⌈N_f/k⌉ cells
/// per axis). Correct, and tight up to rounding, for the BIR's own shape (the union of its
/// 1-cells). SPEC §6.3 [seed Alg 14]: TIR → CDR likewise, correct for every shape the TIR
/// represents. The surround is −m or +m by the fine surround's class; throws cedar::Error when
/// k < 1, when the fine surround is 0, or when cells of the other class come so close to the
/// domain's border that the coarse cells just outside it cannot take the surround value.
template <int n>
Cdr<n> to_cdr(const Bir<n>& bir, int k, const Quant& quant, const ConvertOptions& options = {});
template <int n>
Cdr<n> to_cdr(const Tir<n>& tir, int k, const Quant& quant, const ConvertOptions& options = {});

/// The CDR value certified by an interval x of the signed distance at a cell centre (SPEC §4).
std::int32_t quantize(const Interval& x, const Quant& quant) noexcept;

/// A frame of cell size sigma covering `domain` (origin at its min corner, N = ⌈extent / σ⌉).
template <int n>
Frame<n> frame_covering(const Box<n>& domain, double sigma);
/// A frame of cell size sigma covering the shape's certified bounding box grown by `pad`, its
/// origin snapped to a whole multiple of sigma. Throws when the shape is unbounded or empty.
template <int n>
Frame<n> frame_around(const Shape<n>& shape, double sigma, double pad);
/// The frame `cedar make` rasterises a scene on: the scene's domain when it has one (covered at
/// cell size sigma), else the shape's certified bounding box padded by δ + 2σ — room for the
/// surround's claim of δ and a cell to spare — with the origin snapped to a multiple of sigma
/// (docs/decisions.md "Default domain"). A shape unbounded only because it is the complement of
/// a bounded one (a hole in all of space) is framed around that bounded shape. `delta` is the
/// clip distance of the image to be made (for a TIR or BIR: 2σ, as `cedar make` uses).
template <int n>
Frame<n> frame_for(const Scene<n>& scene, double sigma, double delta);
template <int n>
Frame<n> frame_for(const Scene<n>& scene, double sigma, const Quant& quant) {
  return frame_for<n>(scene, sigma, quant.delta());
}

// ---- image → image: refinement, dilation, resampling (src/convert/cdr_to_tir.cpp,
// tir_to_bir.cpp, resample.cpp) --------------------------------------------------------------

/// SPEC §6.5 [seed Alg 15]: CDR → TIR refined by k ≥ 1 (σ/k, same origin, k·N cells per axis).
/// A fine cell is −1 (+1) when its closed box certainly lies inside one interior (exterior) ball
/// of the CDR, surround balls included (SPEC §3.2), else 0; the surround is the sign of the
/// CDR's (SPEC §6.5). Every ±1 cell of the domain is correct for every shape the CDR is correct
/// for; the surround's claim is certified by the CDR's surround balls when rad(m) > σ√n/2 (so
/// that they hold the closed cells outside the domain). Throws cedar::Error when k < 1 or the
/// CDR's surround is 0.
template <int n>
Tir<n> to_tir(const Cdr<n>& cdr, int k, const ConvertOptions& options = {});

/// SPEC §6.6 [seed §5.2]: TIR → BIR by dilation. Until no 0 remains, the 0-cells face-adjacent
/// to ±1 cells (surround cells count) take that sign, and those adjacent to both a seeded
/// pseudo-random one (a hash of the cell's index and options.seed: the same for any thread
/// count);
/// then −1 → 1, +1 → 0. The BIR surround is 1 when the TIR's is −1, else 0.
template <int n>
Bir<n> to_bir(const Tir<n>& tir, const ConvertOptions& options = {});

/// SPEC §6.4 [seed §7.4]: the CDR on another frame and quantisation, from the CDR alone. On the
/// same frame each claim carries over exactly (u′ = sign(u)·min(m′, ⌊rad(u)/γ′ + ½⌋), decided
/// exactly); on a new frame a cell claims the largest ball around its centre that one ball of the
/// CDR (surround included) holds, or that the union of its saturated cells holds. Consistent, and
/// correct for every shape the input is correct for. The surround keeps the input's sign; its
/// magnitude is min(m′, what the input certifies at every centre outside the new domain). Throws
/// cedar::Error when the input is found inconsistent or no surround value can be certified.
template <int n>
Cdr<n> resample(const Cdr<n>& cdr, const Frame<n>& frame, const Quant& quant,
                const ConvertOptions& options = {});

}  // namespace cedar
