#pragma once
// SPEC §5: what the property checks share — the scan of a CDR tile by tile in parallel (reports
// merged in tile order, so they do not depend on the thread count), the values of a tile and of
// an apron around it as one dense block (surround outside the domain), per-tile signs (to skip
// tiles whose neighbourhood cannot conflict), integer neighbour offsets sorted by squared length
// with certified bounds of σ‖o‖/γ, and a report builder keeping the worst cells.

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cedar/cdr.hpp"
#include "cedar/properties.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/window.hpp"

namespace cedar::detail {

/// Collects counts and the worst cells of one part of a scan; merged in a fixed order.
struct ReportBuilder {
  PropertyReport report;
  double slack_sum = 0.0;
  std::int64_t slack_count = 0;
  // (severity, cell): larger severity is worse; ties broken by the index for determinism.
  std::vector<std::pair<double, CellReport>> worst;

  void add_worst(double severity, CellReport cell) {
    worst.emplace_back(severity, std::move(cell));
    if (worst.size() > 4 * PropertyReport::kWorst) trim();
  }
  void trim() {
    std::sort(worst.begin(), worst.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second.index < b.second.index;
    });
    if (worst.size() > PropertyReport::kWorst) worst.resize(PropertyReport::kWorst);
  }
  void merge(ReportBuilder&& o) {
    report.checked += o.report.checked;
    report.violated += o.report.violated;
    report.undecided += o.report.undecided;
    report.improvable += o.report.improvable;
    for (const auto& [k, v] : o.report.lost_steps) report.lost_steps[k] += v;
    slack_sum += o.slack_sum;
    slack_count += o.slack_count;
    for (auto& w : o.worst) worst.push_back(std::move(w));
    trim();
  }
  PropertyReport finish() {
    trim();
    for (auto& w : worst) report.worst.push_back(std::move(w.second));
    report.mean_slack = slack_count ? slack_sum / static_cast<double>(slack_count) : 0.0;
    return std::move(report);
  }
};

template <int n>
CellReport cell_report(const Frame<n>& frame, const Index<n>& p, std::int32_t value, double slack,
                       std::string what) {
  CellReport c;
  c.index.assign(p.c.begin(), p.c.end());
  const Vec<n> centre = frame.centre_point(p);
  c.centre.assign(centre.c.begin(), centre.c.end());
  c.value = value;
  c.slack = slack;
  c.what = std::move(what);
  return c;
}

/// Runs `per_chunk(chunk_index, builder)` for every chunk of the grid that options.chunk_filter
/// admits, in parallel (inside the caller's arena, with exec's progress and cancellation), and
/// merges the builders in chunk order — with the other processes' parts when
/// options.exchange_parts is set (CheckPart).
template <int n, class F>
PropertyReport scan_chunks(const Grid<n>& grid, const CheckOptions& options, F&& per_chunk) {
  // A chunk that found nothing but counts adds them at once (integers: the order does not
  // matter); the others keep their builders, merged in chunk order. (One builder per chunk took
  // 790 MB for the 4·10⁶ chunks of a 904-byte file: issue 11, bug 8.)
  const std::int64_t chunks = grid.chunk_count();
  std::vector<std::unique_ptr<ReportBuilder>> parts(static_cast<std::size_t>(chunks));
  std::atomic<std::int64_t> checked{0}, violated{0}, undecided{0}, improvable{0};
  parallel_chunks(chunks, options.exec, [&](std::int64_t k) {
    if (options.chunk_filter && !options.chunk_filter(k)) return;
    ReportBuilder part;
    per_chunk(k, part);
    if (part.worst.empty() && part.slack_count == 0 && part.report.lost_steps.empty()) {
      checked += part.report.checked;
      violated += part.report.violated;
      undecided += part.report.undecided;
      improvable += part.report.improvable;
    } else {
      parts[static_cast<std::size_t>(k)] = std::make_unique<ReportBuilder>(std::move(part));
    }
  });
  ReportBuilder all;
  if (options.exchange_parts) {
    std::vector<CheckPart> mine(1);
    mine[0].checked = checked;
    mine[0].violated = violated;
    mine[0].undecided = undecided;
    mine[0].improvable = improvable;
    for (std::int64_t k = 0; k < chunks; ++k) {
      ReportBuilder* b = parts[static_cast<std::size_t>(k)].get();
      if (!b) continue;
      mine.push_back({k, b->report.checked, b->report.violated, b->report.undecided,
                      b->report.improvable, std::move(b->report.lost_steps), b->slack_sum,
                      b->slack_count, std::move(b->worst)});
      parts[static_cast<std::size_t>(k)].reset();
    }
    std::vector<CheckPart> every = options.exchange_parts(std::move(mine));
    // The counts first, then the chunks in chunk order: the merges one process makes.
    std::stable_sort(every.begin(), every.end(),
                     [](const CheckPart& a, const CheckPart& b) { return a.chunk < b.chunk; });
    for (CheckPart& p : every) {
      ReportBuilder b;
      b.report.checked = p.checked;
      b.report.violated = p.violated;
      b.report.undecided = p.undecided;
      b.report.improvable = p.improvable;
      if (p.chunk < 0) {
        all.report.checked += p.checked;
        all.report.violated += p.violated;
        all.report.undecided += p.undecided;
        all.report.improvable += p.improvable;
        continue;
      }
      b.report.lost_steps = std::move(p.lost_steps);
      b.slack_sum = p.slack_sum;
      b.slack_count = p.slack_count;
      b.worst = std::move(p.worst);
      all.merge(std::move(b));
    }
    return all.finish();
  }
  all.report.checked = checked;
  all.report.violated = violated;
  all.report.undecided = undecided;
  all.report.improvable = improvable;
  for (std::unique_ptr<ReportBuilder>& part : parts) {
    if (part) all.merge(std::move(*part));
  }
  return all.finish();
}

/// The values of the cells lo ≤ p < hi (any cells of ℤⁿ: the surround outside the domain), as a
/// dense block, axis 0 fastest, read tile by tile.
template <int n>
void read_block(const ImageBase<n>& image, const Index<n>& lo, const Index<n>& hi,
                std::vector<std::int32_t>& out) {
  Index<n> extent;
  std::int64_t cells = 1;
  for (int i = 0; i < n; ++i) {
    extent[i] = hi[i] - lo[i];
    cells *= extent[i];
  }
  out.assign(static_cast<std::size_t>(cells), image.surround);
  const Grid<n>& grid = image.grid;
  // The tiles overlapping the block inside the domain.
  Index<n> tlo, thi;
  for (int i = 0; i < n; ++i) {
    const std::int64_t a = std::max<std::int64_t>(lo[i], 0),
                       b = std::min(hi[i], image.frame.size[i]);
    if (a >= b) return;  // the block lies wholly outside: all surround
    tlo[i] = a / Grid<n>::kTileSide;
    thi[i] = (b - 1) / Grid<n>::kTileSide + 1;
  }
  Index<n> tiles;
  std::int64_t count = 1;
  for (int i = 0; i < n; ++i) {
    tiles[i] = thi[i] - tlo[i];
    count *= tiles[i];
  }
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  for (std::int64_t k = 0; k < count; ++k) {
    Index<n> t = unlinear<n>(k, tiles);
    for (int i = 0; i < n; ++i) t[i] += tlo[i];
    const bool uniform = grid.tile_uniform(t);
    const std::int32_t v = uniform ? grid.tile_value(t) : 0;
    if (!uniform) grid.read_tile(t, values);
    for (int c = 0; c < Grid<n>::kTileCells; ++c) {
      Index<n> p;
      bool inside = true;
      std::int64_t at = 0;
      for (int i = n - 1; i >= 0; --i) {
        p[i] = t[i] * Grid<n>::kTileSide + ((c >> (3 * i)) & 7);
        inside = inside && p[i] >= lo[i] && p[i] < hi[i] && p[i] < image.frame.size[i];
        at = at * extent[i] + (p[i] - lo[i]);
      }
      if (inside)
        out[static_cast<std::size_t>(at)] = uniform ? v : values[static_cast<std::size_t>(c)];
    }
  }
}

/// Signs present in tile t: bit 0 some value < 0, bit 1 some value > 0. Computed when asked
/// (issue 11, bug 8: a table of every tile's signs took 2 GB for a 10¹²-cell image of 904 bytes).
template <int n>
std::uint8_t tile_sign(const Grid<n>& grid, const Index<n>& t) {
  if (grid.tile_uniform(t)) {
    const std::int32_t v = grid.tile_value(t);
    return static_cast<std::uint8_t>((v < 0 ? 1 : 0) | (v > 0 ? 2 : 0));
  }
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  grid.read_tile(t, values);  // padding reads as 0: no sign
  std::uint8_t s = 0;
  for (const std::int32_t v : values)
    s |= static_cast<std::uint8_t>((v < 0 ? 1 : 0) | (v > 0 ? 2 : 0));
  return s;
}

/// True (with the value) when chunk c and every cell within `reach` cells of it, surround
/// included, hold one value v: nothing there needs checking, the chunk costs nothing to certify
/// (issue 11, bug 8).
template <int n>
bool chunk_apron_uniform(const ImageBase<n>& image, const Index<n>& c, std::int64_t reach,
                         std::int32_t& v) {
  const Grid<n>& grid = image.grid;
  if (!grid.chunk_uniform(c, v)) return false;
  constexpr std::int64_t side = Grid<n>::kChunkSide;
  const Index<n> chunks = grid.chunk_counts();
  Index<n> lo, hi;
  bool outside = false;
  for (int i = 0; i < n; ++i) {
    const std::int64_t a = c[i] * side - reach, b = (c[i] + 1) * side + reach;
    outside = outside || a < 0 || b > image.frame.size[i];
    lo[i] = std::max<std::int64_t>(0, a) / side;
    hi[i] = std::min<std::int64_t>(chunks[i], (b - 1) / side + 1);
  }
  if (outside && image.surround != v) return false;
  bool uniform = true;
  for_each_index<n>(lo, hi, [&](const Index<n>& q) {
    std::int32_t w;
    uniform = uniform && grid.chunk_uniform(q, w) && w == v;
  });
  return uniform;
}

/// The cells of chunk c inside the domain.
template <int n>
std::int64_t chunk_cells(const Frame<n>& frame, const Index<n>& c) {
  std::int64_t cells = 1;
  for (int i = 0; i < n; ++i)
    cells *=
        std::min<std::int64_t>(Grid<n>::kChunkSide, frame.size[i] - c[i] * Grid<n>::kChunkSide);
  return cells;
}

/// Whether some cell within `reach` cells of tile t (surround included) has a sign in `mask`.
template <int n>
bool sign_near(const ImageBase<n>& image, const Index<n>& t, std::int64_t reach,
               std::uint8_t mask) {
  const Index<n> tiles = image.grid.tile_counts();
  const std::uint8_t surround =
      static_cast<std::uint8_t>((image.surround < 0 ? 1 : 0) | (image.surround > 0 ? 2 : 0));
  Index<n> lo, hi;
  bool outside = false;
  for (int i = 0; i < n; ++i) {
    const std::int64_t a = t[i] * Grid<n>::kTileSide - reach,
                       b = (t[i] + 1) * Grid<n>::kTileSide + reach;
    outside = outside || a < 0 || b > image.frame.size[i];
    lo[i] = std::max<std::int64_t>(0, a) / Grid<n>::kTileSide;
    hi[i] = std::min<std::int64_t>(tiles[i], (b - 1) / Grid<n>::kTileSide + 1);
  }
  if (outside && (surround & mask)) return true;
  Index<n> extent;
  std::int64_t count = 1;
  for (int i = 0; i < n; ++i) {
    extent[i] = hi[i] - lo[i];
    count *= extent[i];
  }
  for (std::int64_t k = 0; k < count; ++k) {
    Index<n> u = unlinear<n>(k, extent);
    for (int i = 0; i < n; ++i) u[i] += lo[i];
    if (tile_sign<n>(image.grid, u) & mask) return true;
  }
  return false;
}

/// Integer offsets o ≠ 0 with ‖o‖ ≤ reach, sorted by squared length, with an enclosure of
/// σ‖o‖/γ (the distance between centres in units of γ) for each.
template <int n>
struct Offsets {
  std::vector<Index<n>> offset;
  std::vector<std::int64_t> squared;
  std::vector<Interval> distance;  ///< σ‖o‖/γ

  Offsets(std::int64_t reach, double sigma, double gamma) {
    Index<n> o;
    for (int i = 0; i < n; ++i) o[i] = -reach;
    std::vector<std::pair<std::int64_t, Index<n>>> all;
    while (true) {
      std::int64_t d = 0;
      for (int i = 0; i < n; ++i) d += o[i] * o[i];
      if (d > 0 && d <= reach * reach) all.emplace_back(d, o);
      int i = 0;
      for (; i < n; ++i) {
        if (++o[i] <= reach) break;
        o[i] = -reach;
      }
      if (i == n) break;
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    const Interval scale = Interval(sigma) / Interval(gamma);
    for (const auto& [d, v] : all) {
      offset.push_back(v);
      squared.push_back(d);
      distance.push_back(scale * sqrt(Interval(static_cast<double>(d))));
    }
  }
};

/// A tile with an apron of `reach` cells on every side, read as one dense block of `side`ⁿ
/// cells (axis 0 fastest): the neighbourhood the intrinsic checks scan around each cell of a
/// tile. `delta[j]` is offset j as a step within the block.
template <int n>
struct Apron {
  std::int64_t side;
  std::vector<std::int64_t> delta;

  Apron(std::int64_t reach, const Offsets<n>& offsets) : side(Grid<n>::kTileSide + 2 * reach) {
    delta.resize(offsets.offset.size());
    for (std::size_t j = 0; j < delta.size(); ++j) {
      std::int64_t d = 0;
      for (int i = n - 1; i >= 0; --i) d = d * side + offsets.offset[j][i];
      delta[j] = d;
    }
  }

  /// The block [lo, hi) around tile t.
  void bounds(const Index<n>& t, Index<n>& lo, Index<n>& hi) const {
    const std::int64_t reach = (side - Grid<n>::kTileSide) / 2;
    for (int i = 0; i < n; ++i) {
      lo[i] = t[i] * Grid<n>::kTileSide - reach;
      hi[i] = lo[i] + side;
    }
  }

  /// Calls f(p, here) for each cell p of tile t inside the frame, `here` being its position in
  /// the block that starts at lo.
  template <class F>
  void for_each_cell(const Frame<n>& frame, const Index<n>& t, const Index<n>& lo, F&& f) const {
    for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
      const Index<n> p = tile_cell<n>(t, cell);
      bool in = true;
      std::int64_t here = 0;
      for (int i = n - 1; i >= 0; --i) {
        in = in && p[i] < frame.size[i];
        here = here * side + (p[i] - lo[i]);
      }
      if (in) f(p, here);
    }
  }
};

/// The neighbourhood reach of a CDR's intrinsic checks: pairs of cells farther apart than
/// 2·rad(m) (plus a step, for maximality) cannot conflict.
template <int n>
std::int64_t reach_of(const Cdr<n>& cdr) {
  const Interval two = Interval(2.0) * cdr.quant.rad(cdr.quant.m) + Interval(cdr.quant.gamma);
  return static_cast<std::int64_t>(std::ceil((two / Interval(cdr.frame.sigma)).hi)) + 1;
}

}  // namespace cedar::detail
