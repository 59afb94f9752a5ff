#pragma once
// src/core: windows onto an image — the values of a box of cells, surround cells included, read
// tile by tile; and the test whether a box of cells holds one value, read chunk by chunk. Shared
// by the image → image conversions, the property checks and mesh extraction.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cedar/grid.hpp"
#include "cedar/image.hpp"
#include "index.hpp"

namespace cedar::detail {

/// Calls f(t, tile) for every tile of chunk c that lies in the grid: t its entry in the chunk
/// (Grid's order, axis 0 fastest), tile its tile index.
template <int n, class F>
void for_each_tile_of_chunk(const Grid<n>& grid, const Index<n>& c, F&& f) {
  const Index<n> tiles = grid.tile_counts();
  for (int t = 0; t < Grid<n>::kTilesPerChunk; ++t) {
    const Index<n> tile = chunk_tile<n>(c, t);
    bool inside = true;
    for (int i = 0; i < n; ++i) inside = inside && tile[i] < tiles[i];
    if (inside) f(t, tile);
  }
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
  w.lo = lo;
  w.extent = extent;
  std::int64_t total = 1;
  for (int i = 0; i < n; ++i) {
    w.stride[i] = total;
    total *= extent[i];
  }
  Index<n> a, b;
  bool inside = true, meets = true;
  for (int i = 0; i < n; ++i) {
    a[i] = std::max<std::int64_t>(lo[i], 0);
    b[i] = std::min<std::int64_t>(lo[i] + extent[i], image.frame.size[i]);
    inside = inside && a[i] == lo[i] && b[i] == lo[i] + extent[i];
    meets = meets && a[i] < b[i];
  }
  // Every value is written by read_box when the window lies in the domain; else the surround
  // first, and the part in the domain (if any) over it.
  if (inside) {
    w.values.resize(static_cast<std::size_t>(total));
  } else {
    w.values.assign(static_cast<std::size_t>(total), image.surround);
  }
  if (meets) image.grid.read_box(a, b, w.values.data() + w.offset(a), w.stride);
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

}  // namespace cedar::detail
