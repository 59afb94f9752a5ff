#pragma once
// Shared set-up of the tests of the cell-set distance kernel and of BIR / TIR → CDR (SPEC §6.1–
// §6.3): random fine images (blobs, thin lines, touching corners, noise, uniform images), a
// brute-force oracle of the distance from coarse centres to a union of closed cells, written
// independently of the kernel (every box against every centre, exact integers on the doubled
// lattice), and exact comparisons in MPFR.

#include <mpfr.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/frame.hpp"
#include "cedar/grid.hpp"
#include "cedar/tir.hpp"

namespace cedar::test {

/// A fine image held densely (axis 0 fastest) next to its surround; the oracle's view.
template <int n>
struct DenseImage {
  Index<n> size{};
  std::vector<std::int32_t> values;
  std::int32_t surround = 0;

  std::int64_t index(const Index<n>& p) const {
    std::int64_t k = 0;
    for (int i = n - 1; i >= 0; --i) k = k * size[i] + p[i];
    return k;
  }
  bool inside(const Index<n>& p) const {
    for (int i = 0; i < n; ++i) {
      if (p[i] < 0 || p[i] >= size[i]) return false;
    }
    return true;
  }
  std::int32_t at(const Index<n>& p) const {
    return inside(p) ? values[static_cast<std::size_t>(index(p))] : surround;
  }
  std::int64_t count() const {
    std::int64_t c = 1;
    for (int i = 0; i < n; ++i) c *= size[i];
    return c;
  }
};

template <int n, class F>
void for_box(const Index<n>& lo, const Index<n>& hi, F&& f) {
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

/// The sparse grid of a dense image (tile by tile, through the chunk builders).
template <int n>
Grid<n> grid_of(const DenseImage<n>& image, int value_bytes) {
  Grid<n> grid(image.size, value_bytes, image.surround);
  const Index<n> chunks = grid.chunk_counts();
  Index<n> zero{};
  for_box<n>(zero, chunks, [&](const Index<n>& c) {
    auto builder = grid.chunk_builder(image.surround);
    std::vector<std::int32_t> values(static_cast<std::size_t>(Grid<n>::kTileCells));
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(Grid<n>::kTileCells));
    for (int t = 0; t < Grid<n>::kTilesPerChunk; ++t) {
      grid.in_grid_mask(c, t, mask);
      for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
        Index<n> p;
        for (int i = 0; i < n; ++i) {
          p[i] = c[i] * Grid<n>::kChunkSide + ((t >> (3 * i)) & 7) * Grid<n>::kTileSide +
                 ((cell >> (3 * i)) & 7);
        }
        values[static_cast<std::size_t>(cell)] = image.inside(p) ? image.at(p) : 0;
      }
      builder.set_values(t, values, mask);
    }
    grid.set_chunk(c, std::move(builder));
  });
  return grid;
}

/// Random content with values from `palette` (e.g. {0, 1} or {−1, 0, 1}): a background, then
/// blobs (balls), thin lines (1 cell, some diagonal: their cells touch at corners only),
/// checkerboard patches (touching corners), or noise; `mode` < 0 picks one at random.
/// Cells closer than `margin` to the border are set to the surround.
template <int n>
DenseImage<n> random_image(std::mt19937_64& rng, const Index<n>& size,
                           const std::vector<std::int32_t>& palette, std::int32_t surround,
                           int margin, int mode = -1) {
  DenseImage<n> image;
  image.size = size;
  image.surround = surround;
  const auto pick = [&] { return palette[rng() % palette.size()]; };
  const auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1p-53;
  };
  image.values.assign(static_cast<std::size_t>(image.count()), pick());
  if (mode < 0) mode = static_cast<int>(rng() % 6);
  double extent = 1;
  for (int i = 0; i < n; ++i) extent = std::max(extent, static_cast<double>(size[i]));
  const Index<n> zero{};
  const auto draw = [&](const std::function<bool(const Index<n>&)>& in, std::int32_t v) {
    for_box<n>(zero, size, [&](const Index<n>& p) {
      if (in(p)) image.values[static_cast<std::size_t>(image.index(p))] = v;
    });
  };
  switch (mode) {
    case 0:  // blobs
      for (int b = 0, count = 1 + static_cast<int>(rng() % 5); b < count; ++b) {
        std::array<double, n> c;
        for (int i = 0; i < n; ++i) c[i] = uniform(-2, static_cast<double>(size[i]) + 2);
        const double r = uniform(0.3, extent / 3 + 0.5);
        const std::int32_t v = pick();
        draw(
            [&](const Index<n>& p) {
              double d = 0;
              for (int i = 0; i < n; ++i) d += std::pow(static_cast<double>(p[i]) + 0.5 - c[i], 2);
              return d <= r * r;
            },
            v);
      }
      break;
    case 1:  // thin lines, some diagonal
      for (int l = 0, count = 1 + static_cast<int>(rng() % 4); l < count; ++l) {
        std::array<double, n> a, d;
        for (int i = 0; i < n; ++i) {
          a[i] = uniform(0, static_cast<double>(size[i]));
          d[i] = rng() % 3 == 0 ? 0.0 : (rng() % 2 ? 1.0 : -1.0);
        }
        const std::int32_t v = pick();
        for (double s = -extent; s <= extent; s += 1.0) {
          Index<n> p;
          for (int i = 0; i < n; ++i) p[i] = static_cast<std::int64_t>(std::floor(a[i] + s * d[i]));
          if (image.inside(p)) image.values[static_cast<std::size_t>(image.index(p))] = v;
        }
      }
      break;
    case 2: {  // checkerboard patches: cells touching at corners
      const std::int32_t v = pick(), w = pick();
      for (int b = 0, count = 1 + static_cast<int>(rng() % 3); b < count; ++b) {
        Index<n> lo, hi;
        for (int i = 0; i < n; ++i) {
          lo[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i]));
          hi[i] = std::min<std::int64_t>(size[i], lo[i] + 1 + static_cast<std::int64_t>(rng() % 6));
        }
        for_box<n>(lo, hi, [&](const Index<n>& p) {
          std::int64_t parity = 0;
          for (int i = 0; i < n; ++i) parity += p[i];
          image.values[static_cast<std::size_t>(image.index(p))] = parity % 2 ? v : w;
        });
      }
      break;
    }
    case 3: {  // noise
      const double density = uniform(0.0, 0.3);
      for (auto& v : image.values) {
        if (uniform(0, 1) < density) v = pick();
      }
      break;
    }
    case 4:  // uniform
      break;
    default: {  // a few isolated cells
      for (int b = 0, count = 1 + static_cast<int>(rng() % 4); b < count; ++b) {
        Index<n> p;
        for (int i = 0; i < n; ++i)
          p[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i]));
        image.values[static_cast<std::size_t>(image.index(p))] = pick();
      }
      break;
    }
  }
  if (margin > 0) {
    for_box<n>(zero, size, [&](const Index<n>& p) {
      bool near = false;
      for (int i = 0; i < n; ++i) near = near || p[i] < margin || p[i] >= size[i] - margin;
      if (near) image.values[static_cast<std::size_t>(image.index(p))] = surround;
    });
  }
  return image;
}

/// Brute force (SPEC §6.1): the exact S = D²/(σ_f/2)² from the coarse centre q (coarsening k) to
/// the closed fine cells whose value satisfies `in_class`, surround cells included, searched
/// over every fine cell within `reach` fine cells of the centre's fine footprint (cells farther
/// away are at least `reach` − 1 fine cells away) — or `none` when no such cell is in the class.
/// The coarse centre is the doubled-lattice point X = k(2q + 1); the gap to cell p along an axis
/// is max(0, |X − (2p + 1)| − 1).
inline constexpr std::int64_t kNoCell = std::numeric_limits<std::int64_t>::max();

template <int n>
std::int64_t brute_force_squared(const DenseImage<n>& image,
                                 const std::function<bool(std::int32_t)>& in_class, int k,
                                 const Index<n>& q, std::int64_t reach) {
  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = k * q[i] - reach;
    hi[i] = k * (q[i] + 1) + reach;
  }
  std::int64_t best = kNoCell;
  for_box<n>(lo, hi, [&](const Index<n>& p) {
    if (best == 0 || !in_class(image.at(p))) return;
    std::int64_t s = 0;
    for (int i = 0; i < n; ++i) {
      const std::int64_t x = k * (2 * q[i] + 1);
      const std::int64_t gap = std::max<std::int64_t>(0, std::llabs(x - (2 * p[i] + 1)) - 1);
      s += gap * gap;
    }
    best = std::min(best, s);
  });
  return best;
}

/// Exactly (MPFR, no rounding: every product below fits 300 bits): a² ≤ b²·s.
inline bool square_at_most(double a, double b, std::int64_t s) {
  mpfr_t x, y;
  mpfr_init2(x, 300);
  mpfr_init2(y, 300);
  mpfr_set_d(x, a, MPFR_RNDN);
  mpfr_sqr(x, x, MPFR_RNDN);
  mpfr_set_d(y, b, MPFR_RNDN);
  mpfr_sqr(y, y, MPFR_RNDN);
  mpfr_mul_si(y, y, static_cast<long>(s), MPFR_RNDN);
  const bool r = mpfr_cmp(x, y) <= 0;
  mpfr_clear(x);
  mpfr_clear(y);
  return r;
}

/// Exactly: γ·(j − ½) ≤ h·√s, i.e. (γ(2j − 1))² ≤ (2h)²·s (j ≥ 1).
inline bool radius_at_most(double gamma, std::int64_t j, double h, std::int64_t s) {
  mpfr_t x, y;
  mpfr_init2(x, 300);
  mpfr_init2(y, 300);
  mpfr_set_d(x, gamma, MPFR_RNDN);
  mpfr_mul_si(x, x, static_cast<long>(2 * j - 1), MPFR_RNDN);
  mpfr_sqr(x, x, MPFR_RNDN);
  mpfr_set_d(y, h, MPFR_RNDN);
  mpfr_mul_2si(y, y, 1, MPFR_RNDN);
  mpfr_sqr(y, y, MPFR_RNDN);
  mpfr_mul_si(y, y, static_cast<long>(s), MPFR_RNDN);
  const bool r = mpfr_cmp(x, y) <= 0;
  mpfr_clear(x);
  mpfr_clear(y);
  return r;
}

/// ⌊√s⌋ when s is a perfect square, else −1.
inline std::int64_t exact_root(std::int64_t s) {
  const auto r = static_cast<std::int64_t>(std::llround(std::sqrt(static_cast<double>(s))));
  return r * r == s ? r : -1;
}

/// h·√s = γ(j − ½) for some 1 ≤ j ≤ m. Exact for h and γ powers of two (the dyadic cases): then
/// √s must be an integer r, and 2h·r and γ·(2j − 1) are exact doubles.
inline bool on_a_threshold(double gamma, std::int32_t m, double h, std::int64_t s) {
  const std::int64_t r = exact_root(s);
  if (r < 1) return false;
  const double odd = 2 * h * static_cast<double>(r) / gamma;
  return odd == std::floor(odd) && std::fmod(odd, 2.0) == 1.0 && odd < 2.0 * m;
}

}  // namespace cedar::test
