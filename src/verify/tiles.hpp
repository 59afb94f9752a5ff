#pragma once
// src/verify: the tiles of a CDR as check_correct and check_tight read them — the 8ⁿ values of
// each tile of a chunk and which of them lie in the grid. Grid reading only: the shape is
// evaluated by tree_shape.hpp, never by the builders' rasteriser.

#include <algorithm>
#include <array>
#include <cstdint>

#include "cedar/grid.hpp"
#include "core/index.hpp"
#include "core/window.hpp"

namespace cedar::verify {

/// Calls visit(tile_index, values, in_grid) for every tile of chunk `c` inside the grid, with the
/// tile's 8ⁿ values (padding 0) and which of them lie in the grid.
template <int n, class F>
void for_tiles_of_chunk(const Grid<n>& grid, std::int64_t chunk, F&& visit) {
  const Index<n> c = detail::unlinear<n>(chunk, grid.chunk_counts());
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  std::array<std::uint8_t, Grid<n>::kTileCells> mask;
  detail::for_each_tile_of_chunk<n>(grid, c, [&](int t8, const Index<n>& t) {
    grid.read_tile(t, values);
    grid.in_grid_mask(c, t8, mask);
    visit(t, values, mask);
  });
}

/// The cells lo ≤ p < hi of tile t inside a grid of the given size.
template <int n>
void tile_cells(const Index<n>& t, const Index<n>& size, Index<n>& lo, Index<n>& hi) noexcept {
  for (int i = 0; i < n; ++i) {
    lo[i] = t[i] * Grid<n>::kTileSide;
    hi[i] = std::min<std::int64_t>(lo[i] + Grid<n>::kTileSide, size[i]);
  }
}

}  // namespace cedar::verify
