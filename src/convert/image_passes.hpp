#pragma once
// Shared by the image → image conversions (cdr_to_tir.cpp, tir_to_bir.cpp, resample.cpp):
//   * parallel loops over chunks (oneTBB, ConvertOptions::threads and ::progress), each chunk
//     written by one task, so results do not depend on the number of threads;
//   * windows: the values of a box of cells of an image, surround cells included, read tile by
//     tile; and the test whether a box of cells holds one value, read chunk by chunk;
//   * the rounding-down quantisation of a certified distance bound (SPEC §3.1, quantize.hpp);
//   * the exact carry-over of a CDR claim to another quantum (SPEC §6.4).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cedar/convert.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "cedar/grid.hpp"
#include "cedar/image.hpp"
#include "quantize.hpp"

namespace cedar::detail {

/// Runs f() inside a task arena of options.threads workers (0: the default arena).
template <class F>
void in_arena(const ConvertOptions& options, F&& f) {
  if (options.threads > 0) {
    tbb::task_arena arena(options.threads);
    arena.execute(f);
  } else {
    f();
  }
}

/// Calls body(k) for every k in [0, count) in parallel (inside the caller's arena), and reports
/// progress as chunks finish. body must not throw (record failures and throw afterwards).
template <class Body>
void parallel_chunks(std::int64_t count, const ConvertOptions& options, Body&& body) {
  std::atomic<std::int64_t> done{0};
  std::mutex progress_lock;
  std::int64_t reported = -1;
  tbb::parallel_for(
      tbb::blocked_range<std::int64_t>(0, count, 1),
      [&](const tbb::blocked_range<std::int64_t>& r) {
        for (std::int64_t k = r.begin(); k < r.end(); ++k) {
          body(k);
          const std::int64_t finished = ++done;
          if (options.progress) {
            const std::int64_t percent = finished * 100 / count;
            const std::lock_guard<std::mutex> lock(progress_lock);
            if (percent > reported) {
              reported = percent;
              options.progress(static_cast<double>(finished) / static_cast<double>(count));
            }
          }
        }
      });
}

/// The index of item k of a box of `extent` items per axis (axis 0 fastest).
template <int n>
Index<n> unlinear(std::int64_t k, const Index<n>& extent) noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) {
    p[i] = k % extent[i];
    k /= extent[i];
  }
  return p;
}

/// Calls f(p) for every p with lo ≤ p < hi (axis 0 fastest). Nothing when the box is empty.
template <int n, class F>
void for_each_index(const Index<n>& lo, const Index<n>& hi, F&& f) {
  for (int i = 0; i < n; ++i) {
    if (lo[i] >= hi[i]) return;
  }
  Index<n> p = lo;
  while (true) {
    f(p);
    int i = 0;
    for (; i < n; ++i) {
      if (++p[i] < hi[i]) break;
      p[i] = lo[i];
    }
    if (i == n) return;
  }
}

/// ⌊a / b⌋ for b > 0.
inline std::int64_t floor_div(std::int64_t a, std::int64_t b) noexcept {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// The values of the cells lo ≤ q < lo + extent of an image (the surround outside its domain),
/// axis 0 fastest.
template <int n>
struct Window {
  Index<n> lo{};
  Index<n> extent{};
  Index<n> stride{};
  std::vector<std::int32_t> values;

  std::int64_t offset(const Index<n>& q) const noexcept {
    std::int64_t k = 0;
    for (int i = 0; i < n; ++i) k += (q[i] - lo[i]) * stride[i];
    return k;
  }
  std::int32_t at(const Index<n>& q) const noexcept {
    return values[static_cast<std::size_t>(offset(q))];
  }
};

template <int n>
void fill_window(const ImageBase<n>& image, const Index<n>& lo, const Index<n>& extent,
                 Window<n>& w) {
  using G = Grid<n>;
  w.lo = lo;
  w.extent = extent;
  std::int64_t total = 1;
  for (int i = 0; i < n; ++i) {
    w.stride[i] = total;
    total *= extent[i];
  }
  w.values.assign(static_cast<std::size_t>(total), image.surround);
  Index<n> a, b, tlo, thi;
  for (int i = 0; i < n; ++i) {
    a[i] = std::max<std::int64_t>(lo[i], 0);
    b[i] = std::min<std::int64_t>(lo[i] + extent[i], image.frame.size[i]);
    if (a[i] >= b[i]) return;  // the window lies outside the domain
    tlo[i] = a[i] / G::kTileSide;
    thi[i] = (b[i] - 1) / G::kTileSide + 1;
  }
  std::vector<std::int32_t> tile(static_cast<std::size_t>(G::kTileCells));
  for_each_index<n>(tlo, thi, [&](const Index<n>& t) {
    Index<n> clo, chi;
    for (int i = 0; i < n; ++i) {
      clo[i] = std::max<std::int64_t>(a[i], t[i] * G::kTileSide);
      chi[i] = std::min<std::int64_t>(b[i], (t[i] + 1) * G::kTileSide);
    }
    if (image.grid.tile_uniform(t)) {
      const std::int32_t v = image.grid.tile_value(t);
      for_each_index<n>(clo, chi, [&](const Index<n>& q) {
        w.values[static_cast<std::size_t>(w.offset(q))] = v;
      });
      return;
    }
    image.grid.read_tile(t, tile);
    for_each_index<n>(clo, chi, [&](const Index<n>& q) {
      int k = 0;
      for (int i = n - 1; i >= 0; --i) k = k * G::kTileSide + static_cast<int>(q[i] & 7);
      w.values[static_cast<std::size_t>(w.offset(q))] = tile[static_cast<std::size_t>(k)];
    });
  });
}

/// True when every cell lo ≤ q < hi (surround cells included) certainly holds `value`, judged
/// from uniform chunks and tiles (a dense tile in the box answers false).
template <int n>
bool window_uniform(const ImageBase<n>& image, const Index<n>& lo, const Index<n>& hi,
                    std::int32_t value) {
  using G = Grid<n>;
  Index<n> a, b;
  bool outside = false;
  for (int i = 0; i < n; ++i) {
    a[i] = std::max<std::int64_t>(lo[i], 0);
    b[i] = std::min<std::int64_t>(hi[i], image.frame.size[i]);
    outside = outside || lo[i] < 0 || hi[i] > image.frame.size[i];
    if (a[i] >= b[i]) return image.surround == value;
  }
  if (outside && image.surround != value) return false;
  Index<n> clo, chi;
  for (int i = 0; i < n; ++i) {
    clo[i] = a[i] / G::kChunkSide;
    chi[i] = (b[i] - 1) / G::kChunkSide + 1;
  }
  bool uniform = true;
  for_each_index<n>(clo, chi, [&](const Index<n>& c) {
    if (!uniform) return;
    std::int32_t v;
    if (image.grid.chunk_uniform(c, v)) {
      uniform = v == value;
      return;
    }
    Index<n> tlo, thi;
    for (int i = 0; i < n; ++i) {
      tlo[i] = std::max<std::int64_t>(a[i], c[i] * G::kChunkSide) / G::kTileSide;
      thi[i] = (std::min<std::int64_t>(b[i], (c[i] + 1) * G::kChunkSide) - 1) / G::kTileSide + 1;
    }
    for_each_index<n>(tlo, thi, [&](const Index<n>& t) {
      uniform = uniform && image.grid.tile_uniform(t) && image.grid.tile_value(t) == value;
    });
  });
  return uniform;
}

// ---- quantisation ----------------------------------------------------------------------------

/// SPEC §3.1 quantisation of a certified lower bound ℓ of a distance (quantize.hpp), 0 for ℓ ≤ 0.
/// PRECONDITION: inside RoundingScope(upward).
inline std::int32_t magnitude_down(double lower, double gamma, std::int32_t m) noexcept {
  return lower > 0.0 ? magnitude(lower, gamma, m) : 0;
}

/// Exact comparison x·(a − ½) ≤ y·(b − ½) of the radii of two quantisations (x, y > 0 finite;
/// a, b ≥ 1 integers < 2³¹): the products of a double and a half-integer have at most 86
/// significant bits, so they are exact in binary128 and the comparison decides exactly.
#if defined(__SIZEOF_FLOAT128__)
__extension__ typedef __float128 ExactProduct;
#define CEDAR_EXACT_PRODUCT 1
#endif
inline bool radius_at_most(double x, std::int64_t a, double y, std::int64_t b) noexcept {
#if CEDAR_EXACT_PRODUCT
  const ExactProduct left = static_cast<ExactProduct>(x) * (static_cast<double>(a) - 0.5);
  const ExactProduct right = static_cast<ExactProduct>(y) * (static_cast<double>(b) - 0.5);
  return left <= right;
#else
  // Certified but not exact: claims "at most" only when interval arithmetic proves it.
  const Interval left = Interval(x) * Interval(static_cast<double>(a) - 0.5);
  const Interval right = Interval(y) * Interval(static_cast<double>(b) - 0.5);
  return left.hi <= right.lo;
#endif
}

/// SPEC §6.4 carry-over of a claim: the largest v in 0..m′ with γ′(v − ½) ≤ γ(a − ½), decided
/// exactly (so γ′ = γ gives back min(a, m′)). a ≥ 1.
inline std::int32_t carry_magnitude(std::int32_t a, double gamma, double gamma2,
                                    std::int32_t m2) noexcept {
  double estimate = std::floor(gamma / gamma2 * (static_cast<double>(a) - 0.5) + 0.5);
  if (!(estimate >= 0.0)) estimate = 0.0;
  std::int64_t v = estimate >= static_cast<double>(m2) ? m2 : static_cast<std::int64_t>(estimate);
  while (v > 0 && !radius_at_most(gamma2, v, gamma, a)) --v;
  while (v < m2 && radius_at_most(gamma2, v + 1, gamma, a)) ++v;
  return static_cast<std::int32_t>(v);
}

/// "(i, j, k)".
template <int n>
std::string index_text(const Index<n>& p) {
  std::string s = "(";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(p[i]);
  return s + ")";
}

}  // namespace cedar::detail
