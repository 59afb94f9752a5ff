#pragma once
// Issue 16, docs/slices.md Lemma 3: how far a point of the plane is from a 2-D CDR's certified
// interior and exterior (the unions of its claimed discs, surround included), as upper bounds;
// and which certified disc, if any, holds a point. The contours' bounds and the PNG masks use
// them.

#include <cstdint>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/vec.hpp"

namespace cedar::detail {

/// Upper bounds of min over the interior (exterior) cells q of ‖p − ċ(q)‖ − rad(K[q]): negative
/// when p lies in a claimed disc, +∞ when the image has no claim of that sign.
struct DiscGaps {
  double interior;
  double exterior;
};
DiscGaps disc_gaps(const Cdr<2>& section, const Vec<2>& p);

/// disc_gaps for many points of one image: the window's cells nearest first, stopping when no
/// farther cell can lower either bound (the same bounds as disc_gaps, faster).
class DiscGapFinder {
 public:
  explicit DiscGapFinder(const Cdr<2>& section);
  DiscGaps operator()(const Vec<2>& p) const;

 private:
  struct Offset {
    std::int64_t du, dv;
    double lower;  // RD(σ‖D‖)
  };
  const Cdr<2>& section_;
  double reach_;  // RU(rad(m))
  std::vector<Offset> offsets_;
};

/// −1 when p certainly lies in an interior disc, +1 in an exterior disc, 0 when no disc near p is
/// certain to hold it.
int certified_side(const Cdr<2>& section, const Vec<2>& p);

}  // namespace cedar::detail
