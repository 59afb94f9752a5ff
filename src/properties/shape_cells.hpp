#pragma once
// SPEC §5.1–§5.2: what check_correct and check_tight share — evaluating the shape's IDR on the
// centres of a tile's cells (and on the hull of those centres), inside one RoundingScope(upward)
// per chunk, with the values of the tile.

#include <array>
#include <cstdint>

#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/tape_interpreter.hpp"
#include "neighbourhood.hpp"

namespace cedar::detail {

/// Calls visit(tile_index, values, in_grid) for every tile of chunk `c` inside the grid, with the
/// tile's 8ⁿ values (padding 0) and which of them lie in the grid.
template <int n, class F>
void for_tiles_of_chunk(const Grid<n>& grid, std::int64_t chunk, F&& visit) {
  const Index<n> c = unlinear<n>(chunk, grid.chunk_counts());
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  std::array<std::uint8_t, Grid<n>::kTileCells> mask;
  detail::for_each_tile_of_chunk<n>(grid, c, [&](int t8, const Index<n>& t) {
    grid.read_tile(t, values);
    grid.in_grid_mask(c, t8, mask);
    visit(t, values, mask);
  });
}

/// The hull of the centres of tile t's cells inside the grid (inside RoundingScope(upward)).
template <int n>
IBox<n> tile_centres(const Frame<n>& frame, const Index<n>& t) noexcept {
  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = t[i] * Grid<n>::kTileSide;
    hi[i] = std::min<std::int64_t>(lo[i] + Grid<n>::kTileSide, frame.size[i]);
  }
  return upward::centres_hull<n>(frame, lo, hi);
}

}  // namespace cedar::detail
