// SPEC §5.1 consistency (intrinsic): for all cells p, q of ℤⁿ (surround included) with
// K[p] < 0 < K[q], σ‖p − q‖ ≥ rad(K[p]) + rad(K[q]) — in units of γ: σ‖p − q‖/γ ≥ |u_p| + |u_q| −
// 1, decided with integer offsets and a certified enclosure of σ‖o‖/γ per offset. Each negative
// cell of the domain is checked against the positive cells (domain or surround) within reach, and
// each positive cell against negative surround cells; tiles whose neighbourhood holds no value of
// the opposite sign are skipped (their cells are consistent by construction), so the cost
// follows the band.

#include "core/instantiate.hpp"
#include "neighbourhood.hpp"

namespace cedar {

namespace {

template <int n>
PropertyReport check_consistent_in_arena(const Cdr<n>& cdr, const CheckOptions& options) {
  using detail::Offsets;
  const Grid<n>& grid = cdr.grid;
  const std::int64_t reach = detail::reach_of<n>(cdr);
  const Offsets<n> offsets(reach, cdr.frame.sigma, cdr.quant.gamma);
  const detail::Apron<n> apron(reach, offsets);
  const std::vector<std::int64_t>& delta = apron.delta;
  const std::int32_t m = cdr.quant.m;

  PropertyReport report =
      detail::scan_chunks<n>(grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
        const Index<n> c = detail::unlinear<n>(chunk, grid.chunk_counts());
        std::int32_t all;
        if (detail::chunk_apron_uniform<n>(cdr, c, reach, all)) {
          // One value all around: consistent by construction. Count the claims.
          if (all != 0) out.report.checked += detail::chunk_cells<n>(cdr.frame, c);
          return;
        }
        std::vector<std::int32_t> block;
        detail::for_each_tile_of_chunk<n>(grid, c, [&](int, const Index<n>& t) {
          const std::uint8_t s = detail::tile_sign<n>(grid, t);
          const bool scan_negatives = (s & 1) && detail::sign_near<n>(cdr, t, reach, 2);
          const bool scan_positives =
              (s & 2) && cdr.surround < 0 && detail::sign_near<n>(cdr, t, reach, 1);
          Index<n> lo, hi;
          apron.bounds(t, lo, hi);
          if (!scan_negatives && !scan_positives) {
            // Consistent by construction: no opposite sign within reach. Count the claims.
            if (grid.tile_uniform(t)) {
              std::int64_t cells = grid.tile_value(t) != 0;
              for (int i = 0; i < n; ++i)
                cells *= std::min<std::int64_t>(Grid<n>::kTileSide,
                                                cdr.frame.size[i] - t[i] * Grid<n>::kTileSide);
              out.report.checked += cells;
            } else {
              std::array<std::int32_t, Grid<n>::kTileCells> values;
              grid.read_tile(t, values);
              for (const std::int32_t v : values) out.report.checked += v != 0;
            }
            return;
          }
          detail::read_block<n>(cdr, lo, hi, block);
          apron.for_each_cell(cdr.frame, t, lo, [&](const Index<n>& p, std::int64_t here) {
            const std::int32_t u = block[static_cast<std::size_t>(here)];
            if (u == 0) return;
            ++out.report.checked;
            const bool negative = u < 0;
            if (negative ? !scan_negatives : !scan_positives) return;
            const std::int64_t a = negative ? -static_cast<std::int64_t>(u) : u;
            bool violated = false, undecided = false;
            double worst = 0.0;
            std::size_t worst_offset = 0;
            for (std::size_t j = 0; j < delta.size(); ++j) {
              const Interval& dist = offsets.distance[j];
              if (dist.lo >= static_cast<double>(a + m - 1)) break;  // farther than any conflict
              if (!negative) {
                // positive cells: only against negative surround cells (domain pairs are found from
                // their negative side)
                bool outside = false;
                for (int i = 0; i < n; ++i) {
                  const std::int64_t qi = p[i] + offsets.offset[j][i];
                  outside = outside || qi < 0 || qi >= cdr.frame.size[i];
                }
                if (!outside) continue;
              }
              const std::int32_t b = block[static_cast<std::size_t>(here + delta[j])];
              if (negative ? b <= 0 : b >= 0) continue;
              const auto k =
                  static_cast<double>(a + (b < 0 ? -static_cast<std::int64_t>(b) : b) - 1);
              if (dist.lo >= k) continue;
              if (dist.hi < k) {
                if (!violated || dist.hi - k < worst) {
                  worst = dist.hi - k;
                  worst_offset = j;
                }
                violated = true;
              } else {
                undecided = true;
              }
            }
            if (violated) {
              ++out.report.violated;
              Index<n> q;
              for (int i = 0; i < n; ++i) q[i] = p[i] + offsets.offset[worst_offset][i];
              std::string with = "(";
              for (int i = 0; i < n; ++i) with += (i ? ", " : "") + std::to_string(q[i]);
              const std::int32_t b = block[static_cast<std::size_t>(here + delta[worst_offset])];
              out.add_worst(-worst,
                            detail::cell_report<n>(cdr.frame, p, u, worst,
                                                   "its ball overlaps the ball of cell " + with +
                                                       ") of value " + std::to_string(b)));
            } else if (undecided) {
              ++out.report.undecided;
            }
          });
        });
      });
  return report;
}

}  // namespace

template <int n>
PropertyReport check_consistent(const Cdr<n>& cdr, const CheckOptions& options) {
  return detail::in_arena(options.exec, [&] { return check_consistent_in_arena<n>(cdr, options); });
}

#define CEDAR_INSTANTIATE(n) \
  template PropertyReport check_consistent<n>(const Cdr<n>&, const CheckOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
