// SPEC §5.2 maximality (intrinsic): could a cell's value grow by one step (0 → ±1 included) and
// keep K consistent? Its slack is s_p = min_q (σ‖p − q‖ − rad(K[q])) − rad(K[p]) over cells q of
// the opposite sign (surround included), in units of γ; it can grow when s_p ≥ 1 (s_p ≥ ½ from
// 0, towards either sign). Only cells with |u| < m are checked; saturated cells cannot grow.

#include "core/instantiate.hpp"
#include "neighbourhood.hpp"

namespace cedar {

namespace {

template <int n>
PropertyReport check_maximal_in_arena(const Cdr<n>& cdr, const CheckOptions& options) {
  using detail::Offsets;
  const Grid<n>& grid = cdr.grid;
  const std::int64_t reach = detail::reach_of<n>(cdr);
  const Offsets<n> offsets(reach, cdr.frame.sigma, cdr.quant.gamma);
  const detail::Apron<n> apron(reach, offsets);
  const std::vector<std::int64_t>& delta = apron.delta;
  const std::int32_t m = cdr.quant.m;
  // Beyond the reach no opposite cell can limit the growth: the slack is at least this.
  const double unlimited =
      static_cast<double>(reach) * (Interval(cdr.frame.sigma) / Interval(cdr.quant.gamma)).lo - m;

  // The slack towards sign `s` (+1: the cell would claim outside) of a cell of magnitude a, as an
  // interval: min over cells q of the other sign of σ‖p − q‖/γ − (|u_q| − ½) − rad(a)/γ.
  const auto slack = [&](const std::vector<std::int32_t>& block, std::int64_t here, std::int64_t a,
                         int s) {
    Interval best(unlimited);
    const double own = a == 0 ? 0.0 : static_cast<double>(a) - 0.5;
    for (std::size_t j = 0; j < delta.size(); ++j) {
      const Interval& dist = offsets.distance[j];
      if (dist.lo - (m - 0.5) - own >= best.hi) break;  // no farther cell can lower it
      const std::int32_t b = block[static_cast<std::size_t>(here + delta[j])];
      if (s > 0 ? b >= 0 : b <= 0) continue;
      const double rad_q = std::abs(static_cast<double>(b)) - 0.5;
      const Interval v = dist - Interval(rad_q + own);
      best = Interval(std::min(best.lo, v.lo), std::min(best.hi, v.hi));
    }
    return best;
  };

  return detail::scan_chunks<n>(grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
    const Index<n> c = detail::unlinear<n>(chunk, grid.chunk_counts());
    std::int32_t all;
    if (grid.chunk_uniform(c, all) && std::abs(all) == m) return;  // saturated (issue 11, bug 8)
    std::vector<std::int32_t> block;
    detail::for_each_tile_of_chunk<n>(grid, c, [&](int, const Index<n>& t) {
      if (grid.tile_uniform(t) && std::abs(grid.tile_value(t)) == m) return;  // saturated
      Index<n> lo, hi;
      apron.bounds(t, lo, hi);
      detail::read_block<n>(cdr, lo, hi, block);
      apron.for_each_cell(cdr.frame, t, lo, [&](const Index<n>& p, std::int64_t here) {
        const std::int32_t u = block[static_cast<std::size_t>(here)];
        const std::int64_t a = u < 0 ? -static_cast<std::int64_t>(u) : u;
        if (a >= m) return;
        ++out.report.checked;
        // Growing from 0 may go either way; otherwise it keeps the sign.
        Interval s = u > 0   ? slack(block, here, a, +1)
                     : u < 0 ? slack(block, here, a, -1)
                             : Interval();
        if (u == 0) {
          const Interval up = slack(block, here, 0, +1), down = slack(block, here, 0, -1);
          s = up.lo >= down.lo ? up : down;
        }
        const double step = u == 0 ? 0.5 : 1.0;
        out.slack_sum += s.lo;
        ++out.slack_count;
        if (s.lo >= step) {
          ++out.report.improvable;
          ++out.report.violated;
          out.add_worst(s.lo,
                        detail::cell_report<n>(
                            cdr.frame, p, u, s.lo,
                            "could grow by " +
                                std::to_string(static_cast<std::int64_t>((s.lo - step) / 1.0) + 1) +
                                " step(s) and keep the image consistent"));
        } else if (s.hi >= step) {
          ++out.report.undecided;
        }
      });
    });
  });
}

}  // namespace

template <int n>
PropertyReport check_maximal(const Cdr<n>& cdr, const CheckOptions& options) {
  return detail::in_arena(options.exec, [&] { return check_maximal_in_arena<n>(cdr, options); });
}

#define CEDAR_INSTANTIATE(n) \
  template PropertyReport check_maximal<n>(const Cdr<n>&, const CheckOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
