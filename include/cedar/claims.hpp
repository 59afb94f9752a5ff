#pragma once
// SPEC §3.2 [seed §6.2]: what a CDR certifies at any point of space, under the union-of-balls
// reading. Each cell p of ℤⁿ with K[p] ≠ 0 (surround cells included) claims the open ball
// β(p) = B°(ċ(p), rad(K[p])) inside (K[p] < 0) or outside (K[p] > 0) the shape. A point x in
// β(q) is then at least rad(K[q]) − ‖x − ċ(q)‖ from ∂A, on q's side.
//
// claim_at(cdr, x) is the largest such bound over all balls, with x's side as its sign: > 0
// outside, < 0 inside, 0 where no ball certainly holds x (x in ∂K, or too close to a ball's
// sphere for rounding to decide). It is the single-ball bound SPEC §6.4 uses for resampling; the
// distance from x to the complement of the union of the balls (seed appendix B) can be larger.
// Bounds are certified: rad(u) rounded down, ‖x − ċ(q)‖ rounded up, their difference down. The
// ball certified is the one whose bound, computed in round-to-nearest, is largest; another ball
// can beat it only by rounding, so the result is the largest bound up to a few ulps.

#include <span>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/vec.hpp"

namespace cedar {

struct ClaimsOptions {
  Exec exec;  ///< threads, progress, cancellation
};

/// The certified signed lower bound of the distance to ∂A at `point` (world coordinates): see
/// above. NaN where an interior and an exterior ball both hold the point — the image is
/// inconsistent there (check_consistent reports it). Throws cedar::Error naming the point when
/// a coordinate is not finite or lies more than 2^40 cells from the origin.
template <int n>
double claim_at(const Cdr<n>& cdr, const Vec<n>& point);

/// claim_at for every point, in parallel; the result is the same for any thread count.
template <int n>
std::vector<double> claims_at(const Cdr<n>& cdr, std::span<const Vec<n>> points,
                              const ClaimsOptions& options = {});

}  // namespace cedar
