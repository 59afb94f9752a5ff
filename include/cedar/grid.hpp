#pragma once
// DESIGN "Core types": a sparse n-dimensional array of integer cell values.
//
// Cells are grouped in tiles of 8ⁿ cells and tiles in chunks of 8ⁿ tiles (64ⁿ cells). A chunk is
// either uniform (one value for all its cells) or holds a table of its tiles, each uniform or
// dense (8ⁿ values). Far from a shape's boundary whole chunks collapse to one value, so memory
// grows with the boundary's area, not with the volume. Dense values are stored in the narrowest
// of int8 / int16 / int32 that the image's value range needs.
//
// Chunks own their tiles, so different chunks can be written by different threads; results are
// the same for any thread count because every chunk's content depends only on its own cells.
// Cells of edge tiles beyond the grid's size are padding: stored as 0, never read.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "cedar/frame.hpp"

namespace cedar {

/// Cells per chunk per axis (Grid<n>::kChunkSide), and the most chunks a grid may have. The
/// chunk limit bounds what an image costs before it holds any detail: a grid keeps one 16-byte
/// record per chunk of 64ⁿ cells, so a file of a few bytes describing a uniform image can never
/// make a reader allocate more than 64 MiB. Frame::make checks it too.
inline constexpr std::int64_t kChunkSide = 64;
inline constexpr std::int64_t kMaxChunks = std::int64_t{1} << 22;

template <int n>
class Grid {
 public:
  static constexpr int kTileSide = 8;                         ///< cells per tile per axis
  static constexpr int kTileCells = 1 << (3 * n);             ///< 8ⁿ
  static constexpr int kChunkTiles = 8;                       ///< tiles per chunk per axis
  static constexpr int kChunkSide = kTileSide * kChunkTiles;  ///< 64 cells per chunk per axis
  static_assert(kChunkSide == cedar::kChunkSide);
  static constexpr int kTilesPerChunk = 1 << (3 * n);  ///< 8ⁿ

  Grid() = default;
  /// A grid of the given size whose every cell holds `fill`. value_bytes ∈ {1, 2, 4}.
  Grid(const Index<n>& size, int value_bytes, std::int32_t fill);
  Grid(const Grid& other);
  Grid& operator=(const Grid& other);
  Grid(Grid&&) noexcept = default;
  Grid& operator=(Grid&&) noexcept = default;

  const Index<n>& size() const noexcept { return size_; }
  int value_bytes() const noexcept { return value_bytes_; }
  /// The narrowest width that holds every value in [−max_magnitude, max_magnitude].
  static int width_for(std::int64_t max_magnitude) noexcept;

  /// The value of cell p. Precondition: 0 ≤ p < size().
  std::int32_t get(const Index<n>& p) const noexcept;
  /// Sets one cell (turning its tile dense if needed). Not for hot loops: use set_tile.
  void set(const Index<n>& p, std::int32_t value);

  // ---- tiles --------------------------------------------------------------------------------
  /// Tiles per axis: ⌈size / 8⌉.
  Index<n> tile_counts() const noexcept;
  std::int64_t tile_count() const noexcept;
  bool tile_uniform(const Index<n>& t) const noexcept;
  /// The value of a uniform tile (precondition: tile_uniform(t)).
  std::int32_t tile_value(const Index<n>& t) const noexcept;
  /// All 8ⁿ values of a tile, axis 0 fastest; padding cells read as 0.
  void read_tile(const Index<n>& t, std::span<std::int32_t> values) const noexcept;
  /// A tile in its stored form, with one lookup: a dense tile's 8ⁿ values of value_bytes() bytes
  /// each (little-endian two's complement as the machine stores int8/16/32, axis 0 fastest,
  /// padding cells 0), or null for a uniform tile, whose value is then written to `value`. The
  /// bytes stay valid until the tile's chunk is set again. For code that combines tiles without
  /// decoding them (src/operations/combine.hpp); ChunkBuilder::set_stored takes this form.
  const std::byte* stored_tile(const Index<n>& t, std::int32_t& value) const noexcept;
  /// The cells lo ≤ p < hi (0 ≤ lo, hi ≤ size()) written to out[Σᵢ (pᵢ − loᵢ)·strideᵢ], the
  /// other entries of `out` untouched: one lookup per tile, each row of a tile along axis 0
  /// filled (uniform tile) or decoded at the stored width. What windows onto an image are read
  /// with (core/window.hpp fill_window): the same values as get(p) for every p of the box.
  void read_box(const Index<n>& lo, const Index<n>& hi, std::int32_t* out,
                const Index<n>& stride) const noexcept;

  // ---- chunks (the unit of parallel work) ----------------------------------------------------
  /// Chunks per axis: ⌈size / 64⌉.
  Index<n> chunk_counts() const noexcept;
  std::int64_t chunk_count() const noexcept;
  /// True when chunk c is stored as one value, which is then written to `value`. (An edge chunk
  /// may be stored tiled although all its in-grid cells are equal: false says "look at the tiles".)
  bool chunk_uniform(const Index<n>& c, std::int32_t& value) const noexcept;

  /// The content of one chunk, built off the grid (e.g. by a worker thread) and then installed
  /// with set_chunk. Tiles are addressed by their index inside the chunk (axis 0 fastest).
  class ChunkBuilder {
   public:
    ChunkBuilder(int value_bytes, std::int32_t fill);
    void set_uniform(int tile, std::int32_t value);
    /// Stores a tile's 8ⁿ values (axis 0 fastest); `in_grid` marks the cells inside the grid,
    /// the others are padding and are stored as 0. A tile whose in-grid cells are all equal is
    /// stored uniform.
    void set_values(int tile, std::span<const std::int32_t> values,
                    std::span<const std::uint8_t> in_grid);
    /// Stores a tile given in the stored form of this builder's width (8ⁿ values, as
    /// Grid::stored_tile gives them; padding cells need not be 0): the same tile as set_values of
    /// those values gives — uniform when the in-grid cells are equal, else dense with padding 0.
    /// An empty `in_grid` means every cell of the tile lies in the grid.
    void set_stored(int tile, const std::byte* values, std::span<const std::uint8_t> in_grid);
    /// set_stored written in place: begin_stored appends room for tile `tile`'s 8ⁿ values in the
    /// stored form and returns it; the caller writes every value, then end_stored(tile, in_grid)
    /// stores the tile as set_stored would. Nothing else may be set in between.
    std::byte* begin_stored(int tile);
    void end_stored(int tile, std::span<const std::uint8_t> in_grid);
    /// Every tile back to uniform `fill`, keeping the storage, so that one builder can build
    /// chunk after chunk without growing again (install each with the copying set_chunk).
    void clear(std::int32_t fill);
    /// Room for `tiles` dense tiles: storing that many never grows the storage, and set_chunk
    /// installs a builder whose room is exactly used without copying it.
    void reserve_dense(int tiles);
    /// Tile `tile` in the stored form, as Grid::stored_tile gives it.
    const std::byte* stored_tile(int tile, std::int32_t& value) const noexcept {
      const std::int32_t e = entry(tile);
      if (e < 0) {
        value = uniform_value(e);
        return nullptr;
      }
      return dense_at(e);
    }
    int value_bytes() const noexcept { return width_; }
    /// True when every tile is uniform with the same value (the chunk collapses to it).
    bool uniform(std::int32_t& value) const noexcept;

   private:
    friend class Grid;
    std::int32_t entry(int tile) const noexcept { return entries_[static_cast<std::size_t>(tile)]; }
    std::int32_t uniform_value(std::int32_t entry) const noexcept {
      return palette_[static_cast<std::size_t>(-entry - 1)];
    }
    std::int32_t dense_value(std::int32_t entry, int cell) const noexcept;
    const std::byte* dense_at(std::int32_t entry) const noexcept {
      return dense_.data() + static_cast<std::size_t>(entry) *
                                 static_cast<std::size_t>(kTileCells) *
                                 static_cast<std::size_t>(width_);
    }

    int width_;
    // Per tile: ≥ 0 the index of its dense values; < 0 uniform, with value palette_[−entry − 1].
    std::vector<std::int32_t> entries_;
    std::vector<std::int32_t> palette_;  // the distinct uniform values of this chunk (usually 1–3)
    std::vector<std::byte> dense_;       // dense tiles, 8ⁿ values of width_ bytes each
  };
  ChunkBuilder chunk_builder(std::int32_t fill) const { return ChunkBuilder(value_bytes_, fill); }
  /// Chunk c as stored, with one lookup: its tiles (ChunkBuilder::stored_tile), or null for a
  /// uniform chunk, whose value is then written to `value`. Valid until the chunk is set again.
  const ChunkBuilder* stored_chunk(const Index<n>& c, std::int32_t& value) const noexcept {
    const Chunk& chunk = chunks_[static_cast<std::size_t>(chunk_index(c))];
    value = chunk.uniform;
    return chunk.tiles.get();
  }
  /// Which cells of tile `tile` of chunk `c` lie inside the grid (8ⁿ flags, axis 0 fastest).
  void in_grid_mask(const Index<n>& c, int tile, std::span<std::uint8_t> mask) const noexcept;
  /// Installs a chunk (replacing what was there). Different chunks may be set concurrently.
  void set_chunk(const Index<n>& c, ChunkBuilder&& chunk);
  /// Installs a copy of a chunk in storage of exactly its size; `chunk` keeps its storage for the
  /// next chunk (ChunkBuilder::clear).
  void set_chunk(const Index<n>& c, const ChunkBuilder& chunk);

  // ---- statistics ---------------------------------------------------------------------------
  std::int64_t uniform_tiles() const noexcept;
  std::int64_t dense_tiles() const noexcept;
  /// Bytes this grid holds in memory (tables, dense values, bookkeeping).
  std::size_t memory_bytes() const noexcept;

  /// Same size and the same value in every cell (the tiling may differ).
  bool operator==(const Grid& other) const noexcept;

 private:
  struct Chunk {
    std::int32_t uniform = 0;             // the value when `tiles` is null
    std::unique_ptr<ChunkBuilder> tiles;  // null: uniform chunk
  };
  std::int64_t chunk_index(const Index<n>& c) const noexcept;
  const Chunk& chunk_of(const Index<n>& p, int& tile, int& cell) const noexcept;

  Index<n> size_{};
  Index<n> chunks_per_axis_{};
  int value_bytes_ = 1;
  std::vector<Chunk> chunks_;
};

extern template class Grid<1>;
extern template class Grid<2>;
extern template class Grid<3>;
extern template class Grid<4>;

/// The number of cells of the grid holding each value (uniform tiles count at once; the padding
/// of edge tiles is not counted). `cedar info`'s histogram and the study's band counts.
template <int n>
std::map<std::int32_t, std::int64_t> value_histogram(const Grid<n>& grid);

}  // namespace cedar
