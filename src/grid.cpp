// DESIGN "Core types": the sparse tiled grid (see grid.hpp for the layout).

#include "cedar/grid.hpp"

#include <algorithm>
#include <array>
#include <cstring>

#include "cedar/error.hpp"
#include "core/index.hpp"
#include "core/window.hpp"

namespace cedar {
namespace {

template <int n>
std::int64_t linear(const Index<n>& p, const Index<n>& extent) noexcept {
  std::int64_t k = 0;
  for (int i = n - 1; i >= 0; --i) k = k * extent[i] + p[i];
  return k;
}

// Index of a cell inside its tile, or of a tile inside its chunk (8 per axis, axis 0 fastest).
template <int n>
int local8(const Index<n>& p, int shift) noexcept {
  int k = 0;
  for (int i = n - 1; i >= 0; --i) k = (k << 3) | static_cast<int>((p[i] >> shift) & 7);
  return k;
}

std::int32_t load(const std::byte* at, int width) noexcept {
  switch (width) {
    case 1: {
      std::int8_t x;
      std::memcpy(&x, at, 1);
      return x;
    }
    case 2: {
      std::int16_t x;
      std::memcpy(&x, at, 2);
      return x;
    }
    default: {
      std::int32_t x;
      std::memcpy(&x, at, 4);
      return x;
    }
  }
}

}  // namespace

// ---- ChunkBuilder ---------------------------------------------------------------------------

template <int n>
Grid<n>::ChunkBuilder::ChunkBuilder(int value_bytes, std::int32_t fill)
    : width_(value_bytes), entries_(static_cast<std::size_t>(kTilesPerChunk), -1), palette_{fill} {}

template <int n>
void Grid<n>::ChunkBuilder::set_uniform(int tile, std::int32_t value) {
  auto it = std::find(palette_.begin(), palette_.end(), value);
  if (it == palette_.end()) it = palette_.insert(palette_.end(), value);
  entries_[static_cast<std::size_t>(tile)] = -static_cast<std::int32_t>(it - palette_.begin()) - 1;
}

namespace {
template <class T>
void store_tile(std::byte* at, std::span<const std::int32_t> values,
                std::span<const std::uint8_t> in_grid) noexcept {
  for (std::size_t k = 0; k < values.size(); ++k) {
    const T v = static_cast<T>(in_grid[k] ? values[k] : 0);
    std::memcpy(at + k * sizeof(T), &v, sizeof(T));
  }
}

template <class T>
T load_as(const std::byte* at, std::size_t k) noexcept {
  T x;
  std::memcpy(&x, at + k * sizeof(T), sizeof(T));
  return x;
}

/// Zeroes the padding cells of a stored tile of `cells` values (in_grid empty: none) and tells
/// whether its in-grid cells are all equal, writing their value (0 when there are none) to v0.
template <class T>
bool stored_uniform(std::byte* at, std::size_t cells, std::span<const std::uint8_t> in_grid,
                    std::int32_t& v0) noexcept {
  if (in_grid.empty()) {
    const T first = load_as<T>(at, 0);
    v0 = first;
    // 8 bytes at a time against the first value repeated (a tile's bytes are a multiple of 8),
    // 64 bytes between exits.
    std::uint64_t pattern = 0;
    for (std::size_t k = 0; k < 8 / sizeof(T); ++k)
      std::memcpy(reinterpret_cast<unsigned char*>(&pattern) + k * sizeof(T), &first, sizeof(T));
    const std::size_t words = cells * sizeof(T) / 8;
    for (std::size_t b = 0; b < words; b += 8) {
      std::uint64_t diff = 0;
      const std::size_t end = std::min(words, b + 8);
      for (std::size_t k = b; k < end; ++k) {
        std::uint64_t w;
        std::memcpy(&w, at + 8 * k, 8);
        diff |= w ^ pattern;
      }
      if (diff != 0) return false;
    }
    return true;
  }
  std::size_t first = cells;
  for (std::size_t k = 0; k < cells; ++k) {
    if (!in_grid[k]) {
      const T zero = 0;
      std::memcpy(at + k * sizeof(T), &zero, sizeof(T));
    } else if (first == cells) {
      first = k;
    }
  }
  if (first == cells) {
    v0 = 0;
    return true;
  }
  const T v = load_as<T>(at, first);
  v0 = v;
  bool same = true;
  for (std::size_t k = first; k < cells; ++k) same &= !in_grid[k] || load_as<T>(at, k) == v;
  return same;
}

template <class T>
void decode_tile(const std::byte* at, std::span<std::int32_t> values) noexcept {
  for (std::size_t k = 0; k < values.size(); ++k) values[k] = load_as<T>(at, k);
}
}  // namespace

template <int n>
void Grid<n>::ChunkBuilder::set_values(int tile, std::span<const std::int32_t> values,
                                       std::span<const std::uint8_t> in_grid) {
  std::size_t first = 0;
  while (first < values.size() && !in_grid[first]) ++first;
  const std::int32_t v0 = first < values.size() ? values[first] : 0;
  bool same = true;
  for (std::size_t k = first; k < values.size() && same; ++k) same = !in_grid[k] || values[k] == v0;
  if (same) {
    set_uniform(tile, v0);
    return;
  }
  const std::size_t bytes = static_cast<std::size_t>(kTileCells) * static_cast<std::size_t>(width_);
  const std::size_t at = dense_.size();
  dense_.resize(at + bytes);
  switch (width_) {
    case 1:
      store_tile<std::int8_t>(dense_.data() + at, values, in_grid);
      break;
    case 2:
      store_tile<std::int16_t>(dense_.data() + at, values, in_grid);
      break;
    default:
      store_tile<std::int32_t>(dense_.data() + at, values, in_grid);
      break;
  }
  entries_[static_cast<std::size_t>(tile)] = static_cast<std::int32_t>(at / bytes);
}

static_assert(Grid<1>::kTileCells % 8 == 0, "stored_uniform compares whole 8-byte words");

template <int n>
std::byte* Grid<n>::ChunkBuilder::begin_stored(int) {
  const std::size_t bytes = static_cast<std::size_t>(kTileCells) * static_cast<std::size_t>(width_);
  const std::size_t at = dense_.size();
  if (dense_.capacity() < at + bytes) dense_.reserve(std::max(2 * dense_.capacity(), at + bytes));
  dense_.resize(at + bytes);
  return dense_.data() + at;
}

template <int n>
void Grid<n>::ChunkBuilder::end_stored(int tile, std::span<const std::uint8_t> in_grid) {
  const std::size_t bytes = static_cast<std::size_t>(kTileCells) * static_cast<std::size_t>(width_);
  const std::size_t at = dense_.size() - bytes;
  std::byte* values = dense_.data() + at;
  const auto cells = static_cast<std::size_t>(kTileCells);
  std::int32_t v0 = 0;
  bool same;
  switch (width_) {
    case 1:
      same = stored_uniform<std::int8_t>(values, cells, in_grid, v0);
      break;
    case 2:
      same = stored_uniform<std::int16_t>(values, cells, in_grid, v0);
      break;
    default:
      same = stored_uniform<std::int32_t>(values, cells, in_grid, v0);
      break;
  }
  if (same) {
    dense_.resize(at);
    set_uniform(tile, v0);
    return;
  }
  entries_[static_cast<std::size_t>(tile)] = static_cast<std::int32_t>(at / bytes);
}

template <int n>
void Grid<n>::ChunkBuilder::set_stored(int tile, const std::byte* values,
                                       std::span<const std::uint8_t> in_grid) {
  std::byte* at = begin_stored(tile);
  std::memcpy(at, values, static_cast<std::size_t>(kTileCells) * static_cast<std::size_t>(width_));
  end_stored(tile, in_grid);
}

template <int n>
void Grid<n>::ChunkBuilder::reserve_dense(int tiles) {
  dense_.reserve(static_cast<std::size_t>(tiles) * static_cast<std::size_t>(kTileCells) *
                 static_cast<std::size_t>(width_));
}

template <int n>
void Grid<n>::ChunkBuilder::clear(std::int32_t fill) {
  std::fill(entries_.begin(), entries_.end(), -1);
  palette_.assign(1, fill);
  dense_.clear();
}

template <int n>
bool Grid<n>::ChunkBuilder::uniform(std::int32_t& value) const noexcept {
  const std::int32_t e0 = entries_[0];
  if (e0 >= 0) return false;
  value = uniform_value(e0);
  for (const std::int32_t e : entries_) {
    if (e >= 0 || uniform_value(e) != value) return false;
  }
  return true;
}

template <int n>
std::int32_t Grid<n>::ChunkBuilder::dense_value(std::int32_t entry, int cell) const noexcept {
  const std::size_t at = (static_cast<std::size_t>(entry) * static_cast<std::size_t>(kTileCells) +
                          static_cast<std::size_t>(cell)) *
                         static_cast<std::size_t>(width_);
  return load(dense_.data() + at, width_);
}

// ---- Grid -----------------------------------------------------------------------------------

template <int n>
Grid<n>::Grid(const Index<n>& size, int value_bytes, std::int32_t fill)
    : size_(size), value_bytes_(value_bytes) {
  if (value_bytes != 1 && value_bytes != 2 && value_bytes != 4)
    throw Error("grid: value width must be 1, 2 or 4 bytes");
  std::int64_t count = 1;
  for (int i = 0; i < n; ++i) {
    if (size[i] < 1) throw Error("grid: size must be >= 1 on every axis");
    chunks_per_axis_[i] = (size[i] + kChunkSide - 1) / kChunkSide;
    count *= chunks_per_axis_[i];
  }
  chunks_.resize(static_cast<std::size_t>(count));
  for (Chunk& c : chunks_) c.uniform = fill;
}

template <int n>
Grid<n>::Grid(const Grid& other)
    : size_(other.size_),
      chunks_per_axis_(other.chunks_per_axis_),
      value_bytes_(other.value_bytes_),
      chunks_(other.chunks_.size()) {
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    chunks_[k].uniform = other.chunks_[k].uniform;
    if (other.chunks_[k].tiles)
      chunks_[k].tiles = std::make_unique<ChunkBuilder>(*other.chunks_[k].tiles);
  }
}

template <int n>
Grid<n>& Grid<n>::operator=(const Grid& other) {
  if (this != &other) *this = Grid(other);
  return *this;
}

template <int n>
int Grid<n>::width_for(std::int64_t max_magnitude) noexcept {
  if (max_magnitude <= 127) return 1;
  if (max_magnitude <= 32767) return 2;
  return 4;
}

template <int n>
std::int64_t Grid<n>::chunk_index(const Index<n>& c) const noexcept {
  return linear<n>(c, chunks_per_axis_);
}

template <int n>
const typename Grid<n>::Chunk& Grid<n>::chunk_of(const Index<n>& p, int& tile,
                                                 int& cell) const noexcept {
  Index<n> c;
  for (int i = 0; i < n; ++i) c[i] = p[i] >> 6;
  tile = local8<n>(p, 3);
  cell = local8<n>(p, 0);
  return chunks_[static_cast<std::size_t>(chunk_index(c))];
}

template <int n>
std::int32_t Grid<n>::get(const Index<n>& p) const noexcept {
  int tile, cell;
  const Chunk& c = chunk_of(p, tile, cell);
  if (!c.tiles) return c.uniform;
  const std::int32_t e = c.tiles->entry(tile);
  return e < 0 ? c.tiles->uniform_value(e) : c.tiles->dense_value(e, cell);
}

template <int n>
Index<n> Grid<n>::tile_counts() const noexcept {
  Index<n> t;
  for (int i = 0; i < n; ++i) t[i] = (size_[i] + kTileSide - 1) / kTileSide;
  return t;
}

template <int n>
std::int64_t Grid<n>::tile_count() const noexcept {
  std::int64_t k = 1;
  const Index<n> t = tile_counts();
  for (int i = 0; i < n; ++i) k *= t[i];
  return k;
}

template <int n>
Index<n> Grid<n>::chunk_counts() const noexcept {
  return chunks_per_axis_;
}

template <int n>
std::int64_t Grid<n>::chunk_count() const noexcept {
  return static_cast<std::int64_t>(chunks_.size());
}

template <int n>
bool Grid<n>::chunk_uniform(const Index<n>& c, std::int32_t& value) const noexcept {
  const Chunk& chunk = chunks_[static_cast<std::size_t>(chunk_index(c))];
  if (chunk.tiles) return false;
  value = chunk.uniform;
  return true;
}

template <int n>
bool Grid<n>::tile_uniform(const Index<n>& t) const noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) p[i] = t[i] * kTileSide;
  int tile, cell;
  const Chunk& c = chunk_of(p, tile, cell);
  return !c.tiles || c.tiles->entry(tile) < 0;
}

template <int n>
std::int32_t Grid<n>::tile_value(const Index<n>& t) const noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) p[i] = t[i] * kTileSide;
  return get(p);
}

template <int n>
void Grid<n>::read_tile(const Index<n>& t, std::span<std::int32_t> values) const noexcept {
  std::int32_t v;
  const std::byte* stored = stored_tile(t, v);
  if (stored) {
    switch (value_bytes_) {
      case 1:
        decode_tile<std::int8_t>(stored, values.first(kTileCells));
        break;
      case 2:
        decode_tile<std::int16_t>(stored, values.first(kTileCells));
        break;
      default:
        decode_tile<std::int32_t>(stored, values.first(kTileCells));
        break;
    }
    return;
  }
  // Padding cells read as 0 in uniform tiles too, so that tile reads are canonical; only a tile
  // reaching beyond the grid has any.
  bool partial = false;
  for (int i = 0; i < n; ++i) partial = partial || (t[i] + 1) * kTileSide > size_[i];
  if (!partial) {
    std::fill(values.begin(), values.begin() + kTileCells, v);
    return;
  }
  std::array<std::uint8_t, kTileCells> mask;
  Index<n> chunk;
  for (int i = 0; i < n; ++i) chunk[i] = t[i] / kChunkTiles;
  in_grid_mask(chunk, local8<n>(t, 0), mask);
  for (int k = 0; k < kTileCells; ++k)
    values[static_cast<std::size_t>(k)] = mask[static_cast<std::size_t>(k)] ? v : 0;
}

template <int n>
const std::byte* Grid<n>::stored_tile(const Index<n>& t, std::int32_t& value) const noexcept {
  Index<n> p;
  for (int i = 0; i < n; ++i) p[i] = t[i] * kTileSide;
  int tile, cell;
  const Chunk& c = chunk_of(p, tile, cell);
  if (!c.tiles) {
    value = c.uniform;
    return nullptr;
  }
  return c.tiles->stored_tile(tile, value);
}

namespace {
/// Grid::read_box for one value width T: the box's tiles one by one, each row along axis 0 of
/// the part of a tile in the box filled or decoded at once.
template <int n, class T, int side, class Stored>
void read_box_as(const Index<n>& lo, const Index<n>& hi, std::int32_t* out, const Index<n>& stride,
                 Stored&& stored) noexcept {
  Index<n> tlo, thi;
  for (int i = 0; i < n; ++i) {
    tlo[i] = lo[i] / side;
    thi[i] = (hi[i] - 1) / side + 1;
  }
  detail::for_each_index<n>(tlo, thi, [&](const Index<n>& t) {
    Index<n> a, b;
    for (int i = 0; i < n; ++i) {
      a[i] = std::max<std::int64_t>(lo[i], t[i] * side);
      b[i] = std::min<std::int64_t>(hi[i], (t[i] + 1) * side);
    }
    std::int32_t v = 0;
    const std::byte* values = stored(t, v);
    const std::int64_t run = b[0] - a[0];
    Index<n> q = a;
    for (;;) {
      std::int64_t at = 0;
      int cell = 0;
      for (int i = n - 1; i >= 0; --i) {
        at += (q[i] - lo[i]) * stride[i];
        cell = cell * side + static_cast<int>(q[i] % side);
      }
      std::int32_t* row = out + at;
      if (values) {
        const std::byte* from = values + static_cast<std::size_t>(cell) * sizeof(T);
        for (std::int64_t x = 0; x < run; ++x)
          row[x * stride[0]] = load_as<T>(from, static_cast<std::size_t>(x));
      } else {
        for (std::int64_t x = 0; x < run; ++x) row[x * stride[0]] = v;
      }
      int i = 1;
      for (; i < n; ++i) {
        if (++q[i] < b[i]) break;
        q[i] = a[i];
      }
      if (i == n) break;
    }
  });
}
}  // namespace

template <int n>
void Grid<n>::read_box(const Index<n>& lo, const Index<n>& hi, std::int32_t* out,
                       const Index<n>& stride) const noexcept {
  for (int i = 0; i < n; ++i)
    if (lo[i] >= hi[i]) return;
  const auto stored = [this](const Index<n>& t, std::int32_t& v) { return stored_tile(t, v); };
  switch (value_bytes_) {
    case 1:
      read_box_as<n, std::int8_t, kTileSide>(lo, hi, out, stride, stored);
      break;
    case 2:
      read_box_as<n, std::int16_t, kTileSide>(lo, hi, out, stride, stored);
      break;
    default:
      read_box_as<n, std::int32_t, kTileSide>(lo, hi, out, stride, stored);
      break;
  }
}

template <int n>
void Grid<n>::in_grid_mask(const Index<n>& c, int tile,
                           std::span<std::uint8_t> mask) const noexcept {
  Index<n> base;
  for (int i = 0; i < n; ++i) base[i] = c[i] * kChunkSide + ((tile >> (3 * i)) & 7) * kTileSide;
  for (int k = 0; k < kTileCells; ++k) {
    bool inside = true;
    for (int i = 0; i < n; ++i) inside = inside && base[i] + ((k >> (3 * i)) & 7) < size_[i];
    mask[static_cast<std::size_t>(k)] = inside ? 1 : 0;
  }
}

template <int n>
void Grid<n>::set_chunk(const Index<n>& c, ChunkBuilder&& chunk) {
  Chunk& slot = chunks_[static_cast<std::size_t>(chunk_index(c))];
  std::int32_t v;
  if (chunk.uniform(v)) {
    slot.uniform = v;
    slot.tiles.reset();
  } else {
    chunk.dense_.shrink_to_fit();  // growth by doubling would otherwise waste up to half
    chunk.palette_.shrink_to_fit();
    slot.tiles = std::make_unique<ChunkBuilder>(std::move(chunk));
  }
}

template <int n>
void Grid<n>::set_chunk(const Index<n>& c, const ChunkBuilder& chunk) {
  Chunk& slot = chunks_[static_cast<std::size_t>(chunk_index(c))];
  std::int32_t v;
  if (chunk.uniform(v)) {
    slot.uniform = v;
    slot.tiles.reset();
  } else {
    slot.tiles = std::make_unique<ChunkBuilder>(chunk);  // a vector's copy holds exactly its size
  }
}

template <int n>
void Grid<n>::set(const Index<n>& p, std::int32_t value) {
  Index<n> c, t;
  for (int i = 0; i < n; ++i) {
    c[i] = p[i] >> 6;
    t[i] = p[i] >> 3;
  }
  Chunk& slot = chunks_[static_cast<std::size_t>(chunk_index(c))];
  if (!slot.tiles) {
    if (slot.uniform == value) return;
    slot.tiles = std::make_unique<ChunkBuilder>(value_bytes_, slot.uniform);
  }
  const int tile = local8<n>(p, 3), cell = local8<n>(p, 0);
  std::array<std::int32_t, kTileCells> values;
  read_tile(t, values);
  values[static_cast<std::size_t>(cell)] = value;
  std::array<std::uint8_t, kTileCells> mask;
  in_grid_mask(c, tile, mask);
  slot.tiles->set_values(tile, values, mask);
  std::int32_t v;
  if (slot.tiles->uniform(v)) {
    slot.uniform = v;
    slot.tiles.reset();
  }
}

template <int n>
std::int64_t Grid<n>::dense_tiles() const noexcept {
  std::int64_t k = 0;
  for (const Chunk& c : chunks_) {
    if (!c.tiles) continue;
    for (const std::int32_t e : c.tiles->entries_) k += e >= 0;
  }
  return k;
}

template <int n>
std::int64_t Grid<n>::uniform_tiles() const noexcept {
  return tile_count() - dense_tiles();
}

template <int n>
std::size_t Grid<n>::memory_bytes() const noexcept {
  std::size_t bytes = sizeof(*this) + chunks_.capacity() * sizeof(Chunk);
  for (const Chunk& c : chunks_) {
    if (!c.tiles) continue;
    bytes += sizeof(ChunkBuilder) + c.tiles->entries_.capacity() * sizeof(std::int32_t) +
             c.tiles->palette_.capacity() * sizeof(std::int32_t) + c.tiles->dense_.capacity();
  }
  return bytes;
}

template <int n>
bool Grid<n>::operator==(const Grid& other) const noexcept {
  if (size_ != other.size_) return false;
  const Index<n> tiles = tile_counts();
  std::array<std::int32_t, kTileCells> a, b;
  Index<n> t{};
  const std::int64_t count = tile_count();
  for (std::int64_t k = 0; k < count; ++k) {
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      t[i] = rest % tiles[i];
      rest /= tiles[i];
    }
    if (tile_uniform(t) && other.tile_uniform(t)) {
      if (tile_value(t) != other.tile_value(t)) return false;
      continue;
    }
    read_tile(t, a);
    other.read_tile(t, b);
    if (a != b) return false;
  }
  return true;
}

template class Grid<1>;
template class Grid<2>;
template class Grid<3>;
template class Grid<4>;

template <int n>
std::map<std::int32_t, std::int64_t> value_histogram(const Grid<n>& grid) {
  std::map<std::int32_t, std::int64_t> h;
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  const Index<n> chunks = grid.chunk_counts();
  // Chunk by chunk: a uniform chunk counts at once (issue 11, bug 8: the 2·10⁹ tiles of a
  // 904-byte file took minutes one by one).
  for (std::int64_t k = 0; k < grid.chunk_count(); ++k) {
    const Index<n> c = detail::unlinear<n>(k, chunks);
    std::int32_t v;
    if (grid.chunk_uniform(c, v)) {
      std::int64_t inside = 1;
      for (int i = 0; i < n; ++i)
        inside *= std::min<std::int64_t>(Grid<n>::kChunkSide,
                                         grid.size()[i] - c[i] * Grid<n>::kChunkSide);
      h[v] += inside;
      continue;
    }
    detail::for_each_tile_of_chunk<n>(grid, c, [&](int, const Index<n>& t) {
      std::int64_t inside = 1;
      for (int i = 0; i < n; ++i)
        inside *=
            std::min<std::int64_t>(Grid<n>::kTileSide, grid.size()[i] - t[i] * Grid<n>::kTileSide);
      if (grid.tile_uniform(t)) {
        h[grid.tile_value(t)] += inside;
        return;
      }
      grid.read_tile(t, values);
      for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
        bool in = true;
        for (int i = 0; i < n; ++i)
          in = in && t[i] * Grid<n>::kTileSide + ((cell >> (3 * i)) & 7) < grid.size()[i];
        if (in) ++h[values[static_cast<std::size_t>(cell)]];
      }
    });
  }
  return h;
}

template std::map<std::int32_t, std::int64_t> value_histogram<1>(const Grid<1>&);
template std::map<std::int32_t, std::int64_t> value_histogram<2>(const Grid<2>&);
template std::map<std::int32_t, std::int64_t> value_histogram<3>(const Grid<3>&);
template std::map<std::int32_t, std::int64_t> value_histogram<4>(const Grid<4>&);

}  // namespace cedar
