#pragma once
// SPEC §5 [seed §6.3–§6.5]: properties of a CDR, each checked cell by cell with certified
// arithmetic and reported with counts and the worst offending cells — never just a boolean.
//
//   correct    every claim of SPEC §3.1 holds for the shape A (needs an IDR of A);
//   tight      no value could grow by one step and stay correct for A (needs an exact IDR);
//   consistent some shape exists for which K is correct — for all p, q (surround included) with
//              K[p] < 0 < K[q]: σ‖p − q‖ ≥ rad(K[p]) + rad(K[q]) (intrinsic);
//   maximal    no single value can grow by one step (0 → ±1 included) and keep K consistent.
//
// A decision the rounding cannot make is counted as undecided, never as a pass. Intrinsic checks
// scan a neighbourhood of ⌈2δ/σ⌉ cells with integer offsets and skip tiles whose neighbourhood
// holds no value of the opposite sign, so their cost follows the band, not the volume.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/shape.hpp"

namespace cedar {

/// One offending (or, for maximality, improvable) cell.
struct CellReport {
  std::vector<std::int64_t> index;  ///< p (may lie outside the domain: a surround cell)
  std::vector<double> centre;       ///< ċ(p), rounded to nearest
  std::int32_t value = 0;           ///< K[p]
  double slack = 0.0;  ///< in units of γ: < 0 by how much a claim fails; > 0 room left
  std::string what;    ///< a sentence: which claim, against which cell or bound
};

struct PropertyReport {
  std::int64_t checked = 0;       ///< claims (or cells) decided or attempted
  std::int64_t violated = 0;      ///< certainly failing
  std::int64_t undecided = 0;     ///< rounding could not decide
  std::vector<CellReport> worst;  ///< up to `kWorst` cells, most severe first
  std::string note;               ///< e.g. why a check could not be made
  /// check_tight: cells by how many steps they could still gain (0 = tight).
  std::map<std::int64_t, std::int64_t> lost_steps;
  /// check_maximal: cells that could grow, and the mean slack (units of γ) over all cells checked.
  std::int64_t improvable = 0;
  double mean_slack = 0.0;

  static constexpr std::size_t kWorst = 10;
  bool ok() const noexcept { return violated == 0 && undecided == 0; }
};

/// One chunk's findings in a check's scan of the chunks, as the check merges them in chunk order
/// (or, chunk = −1, the counts of chunks that found no cell to list and no slack): what a
/// process checking some chunks (CheckOptions::chunk_filter) hands the one that merges them, so
/// that a check split across processes (cedar-mpi) reports what one process does, to the bit.
struct CheckPart {
  std::int64_t chunk = -1;
  std::int64_t checked = 0, violated = 0, undecided = 0, improvable = 0;
  std::map<std::int64_t, std::int64_t> lost_steps;
  double slack_sum = 0.0;  ///< summed in cell order within the chunk
  std::int64_t slack_count = 0;
  std::vector<std::pair<double, CellReport>> worst;  ///< (severity, cell), as the chunk kept them
};

struct CheckOptions {
  Exec exec;  ///< threads, progress, cancellation
  /// Scan only the chunks k (Grid's linear order) for which this is true (every chunk when
  /// empty): the report counts and lists the cells of those chunks only.
  std::function<bool(std::int64_t chunk)> chunk_filter;
  /// When set, each scan of the chunks hands it this process's parts (the counts first, chunk
  /// −1, then every chunk with a cell to list or a slack, in chunk order) and merges the parts it
  /// returns — the counts, then the chunks in chunk order — into the scan's result, in place of
  /// its own parts. cedar-mpi: the ranks other than 0 send theirs to rank 0, which returns every
  /// rank's (docs/mpi.md "check").
  std::function<std::vector<CheckPart>(std::vector<CheckPart>)> exchange_parts;
};

/// SPEC §5.1: every non-zero cell's claim against the IDR `shape`: h̃ on the centre's enclosure
/// must give lo ≥ rad(u) (u > 0) or hi ≤ −rad(u) (u < 0). Violated when the opposite bound
/// certifies failure (a sign error always; a distance shortfall when the shape's interval bounds
/// the distance from that side), else undecided. Surround cells: certified from the shape's
/// bounding box as the conversions do, else undecided.
template <int n>
PropertyReport check_correct(const Cdr<n>& cdr, const Shape<n>& shape,
                             const CheckOptions& options = {});

/// SPEC §5.2: for |u| < m, d(ċ, ∂A) < γ(|u| + ½) (and for u = 0, |d| < γ/2). Needs an exact
/// shape; for a weak one every cell is undecided and the note says why.
template <int n>
PropertyReport check_tight(const Cdr<n>& cdr, const Shape<n>& shape,
                           const CheckOptions& options = {});

/// SPEC §5.1 consistency (intrinsic), surround cells included.
template <int n>
PropertyReport check_consistent(const Cdr<n>& cdr, const CheckOptions& options = {});

/// SPEC §5.2 maximality (intrinsic): counts improvable cells, their slack s_p =
/// min_q(σ‖p − q‖ − rad(K[q])) − rad(K[p]) over opposite-sign q, in units of γ. A violation here
/// means the image is not consistent to begin with.
template <int n>
PropertyReport check_maximal(const Cdr<n>& cdr, const CheckOptions& options = {});

}  // namespace cedar
