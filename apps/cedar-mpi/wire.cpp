// cedar-mpi's wire format (wire.hpp, docs/mpi.md "Wire format"): encoders and strict decoders.

#include "wire.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <string>
#include <utility>

#include "cedar/error.hpp"
#include "core/bytes.hpp"
#include "core/index.hpp"
#include "core/window.hpp"

namespace cedar::mpi {
namespace {

using detail::load_le;
using detail::store_le;

constexpr std::size_t kChunkHeader = 16;
constexpr std::array<char, 4> kChunkMagic = {'c', 'c', 'h', '1'};
constexpr std::array<char, 4> kDoneMagic = {'c', 'd', 'n', '1'};
constexpr std::array<char, 4> kEndMagic = {'c', 'e', 'n', '1'};
constexpr std::size_t kDoneBytes = 80;
constexpr std::size_t kEndHeader = 16;
constexpr std::array<char, 4> kBeginMagic = {'c', 'b', 'g', '1'};
constexpr std::array<char, 4> kFramesMagic = {'c', 'f', 'r', '1'};
constexpr std::array<char, 4> kWindowMagic = {'c', 'w', 'd', '1'};
constexpr std::size_t kBeginBytes = 8 + native_detail::kIdentityBytes;
constexpr std::size_t kFrameRecordBytes = 56;
constexpr std::size_t kWindowBytes = 40;
constexpr std::array<char, 4> kAssignMagic = {'c', 'a', 's', '1'};
constexpr std::size_t kAssignBytes = 24;
constexpr std::array<char, 4> kCheckMagic = {'c', 'c', 'k', '1'};
constexpr std::size_t kCheckNameMax = 16384, kWhatMax = 4096;
constexpr std::size_t kPartMinBytes = 8 * 7 + 4 + 4;  // the fixed fields of a part
constexpr std::size_t kCellMinBytes = 8 + 1 + 4 + 8 + 4;

void put_magic(std::vector<std::byte>& out, const std::array<char, 4>& magic) {
  for (const char c : magic) out.push_back(static_cast<std::byte>(c));
}
void put(std::vector<std::byte>& out, std::uint64_t x, int bytes) {
  const std::size_t at = out.size();
  out.resize(at + static_cast<std::size_t>(bytes));
  store_le(out.data() + at, x, bytes);
}
bool has_magic(std::span<const std::byte> m, const std::array<char, 4>& magic) {
  if (m.size() < 4) return false;
  for (std::size_t k = 0; k < 4; ++k) {
    if (m[k] != static_cast<std::byte>(magic[k])) return false;
  }
  return true;
}
std::int64_t as_signed(std::uint64_t x, int bytes) noexcept {
  const int shift = 64 - 8 * bytes;  // sign-extend a two's complement field of `bytes` bytes
  return static_cast<std::int64_t>(x << shift) >> shift;
}

// The in-grid values of a dense tile, W bytes each, into `values` (padding 0); returns false when
// one lies outside [range.lo, range.hi]; lo and hi become the least and greatest value.
template <int W, std::size_t cells>
bool read_cells(const std::byte* at, const std::array<std::uint8_t, cells>& mask,
                std::array<std::int32_t, cells>& values, detail::ValueRange range, std::int64_t& lo,
                std::int64_t& hi) noexcept {
  bool ok = true;
  for (std::size_t cell = 0; cell < cells; ++cell) {
    if (!mask[cell]) {
      values[cell] = 0;
      continue;
    }
    const std::int64_t v = as_signed(load_le(at, W), W);
    at += W;
    ok = ok && range.contains(v);
    values[cell] = static_cast<std::int32_t>(v);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return ok;
}

// Reads fields off a message, throwing "<what>: truncated …" at its end.
class Reader {
 public:
  Reader(std::span<const std::byte> m, const char* what) : m_(m), what_(what) {}
  std::uint64_t u(int bytes, const std::string& field) {
    need(static_cast<std::size_t>(bytes), field);
    const std::uint64_t x = load_le(m_.data() + at_, bytes);
    at_ += static_cast<std::size_t>(bytes);
    return x;
  }
  std::int64_t i(int bytes, const std::string& field) { return as_signed(u(bytes, field), bytes); }
  std::string text(std::size_t length, const std::string& field) {
    need(length, field);
    std::string s(reinterpret_cast<const char*>(m_.data() + at_), length);
    at_ += length;
    return s;
  }
  /// The next `bytes` bytes (a dense tile's values, read by the caller).
  const std::byte* take(std::size_t bytes, const std::string& field) {
    need(bytes, field);
    const std::byte* p = m_.data() + at_;
    at_ += bytes;
    return p;
  }
  void end() const {
    if (at_ != m_.size()) {
      throw Error(std::string(what_) + ": " + std::to_string(m_.size() - at_) +
                  " bytes after the end of the message");
    }
  }
  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(std::string(what_) + ": " + problem);
  }

 private:
  void need(std::size_t bytes, const std::string& field) const {
    if (m_.size() - at_ < bytes) {
      fail("truncated at " + field + " (" + std::to_string(m_.size()) + " bytes, " + field +
           " needs " + std::to_string(bytes) + " more at byte " + std::to_string(at_) + ")");
    }
  }
  std::span<const std::byte> m_;
  const char* what_;
  std::size_t at_ = 0;
};

// The in-grid cells of tile t of chunk c: all of them inside a chunk that lies wholly in the
// grid (most chunks; Grid::in_grid_mask tests every cell), else Grid's mask.
template <int n>
void tile_mask(const Grid<n>& grid, const Index<n>& c, bool whole, int t,
               std::array<std::uint8_t, Grid<n>::kTileCells>& mask) noexcept {
  if (whole) {
    mask.fill(1);
  } else {
    grid.in_grid_mask(c, t, mask);
  }
}

template <int n>
bool whole_chunk(const Grid<n>& grid, const Index<n>& c) noexcept {
  for (int i = 0; i < n; ++i) {
    if ((c[i] + 1) * Grid<n>::kChunkSide > grid.size()[i]) return false;
  }
  return true;
}

}  // namespace

// ---- chunks ---------------------------------------------------------------------------------

template <int n>
std::vector<std::byte> encode_chunk(const Grid<n>& grid, std::int64_t k) {
  const Index<n> c = detail::unlinear<n>(k, grid.chunk_counts());
  const int width = grid.value_bytes();
  std::vector<std::byte> out;
  put_magic(out, kChunkMagic);
  put(out, static_cast<std::uint64_t>(n), 1);
  put(out, static_cast<std::uint64_t>(width), 1);
  std::int32_t v;
  const bool uniform = grid.chunk_uniform(c, v);
  put(out, uniform ? 0 : 1, 1);
  put(out, 0, 1);  // reserved
  put(out, static_cast<std::uint64_t>(k), 8);
  if (uniform) {
    put(out, static_cast<std::uint32_t>(v), 4);
    return out;
  }
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  std::array<std::uint8_t, Grid<n>::kTileCells> mask;
  const bool whole = whole_chunk<n>(grid, c);
  detail::for_each_tile_of_chunk<n>(grid, c, [&](int t, const Index<n>& tile) {
    if (grid.tile_uniform(tile)) {
      put(out, 0, 1);
      put(out, static_cast<std::uint32_t>(grid.tile_value(tile)), 4);
      return;
    }
    put(out, 1, 1);
    grid.read_tile(tile, values);
    tile_mask<n>(grid, c, whole, t, mask);
    std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(Grid<n>::kTileCells * width));  // at most
    for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
      if (!mask[static_cast<std::size_t>(cell)]) continue;
      store_le(out.data() + at, static_cast<std::uint32_t>(values[static_cast<std::size_t>(cell)]),
               width);
      at += static_cast<std::size_t>(width);
    }
    out.resize(at);
  });
  return out;
}

template <int n>
DecodedChunk<n> decode_chunk(std::span<const std::byte> message, const Grid<n>& grid,
                             std::int32_t fill, detail::ValueRange range) {
  Reader r(message, "chunk message");
  if (!has_magic(message, kChunkMagic)) r.fail("not a chunk message (bad magic)");
  r.u(4, "magic");
  const std::uint64_t dimension = r.u(1, "dimension");
  if (dimension != static_cast<std::uint64_t>(n)) {
    r.fail("dimension: the image is " + std::to_string(n) + "-D, the message says " +
           std::to_string(dimension));
  }
  const std::uint64_t width = r.u(1, "value_bytes");
  if (width != static_cast<std::uint64_t>(grid.value_bytes())) {
    r.fail("value_bytes: the image stores " + std::to_string(grid.value_bytes()) +
           " bytes per value, the message " + std::to_string(width));
  }
  const std::uint64_t form = r.u(1, "form");
  if (form > 1) r.fail("form: must be 0 (uniform) or 1 (tiled), got " + std::to_string(form));
  const std::uint64_t reserved = r.u(1, "reserved");
  if (reserved != 0) r.fail("reserved: must be 0, got " + std::to_string(reserved));
  const std::int64_t k = r.i(8, "chunk");
  if (k < 0 || k >= grid.chunk_count()) {
    r.fail("chunk: " + std::to_string(k) + " is not one of the image's " +
           std::to_string(grid.chunk_count()) + " chunks");
  }
  const auto checked = [&](std::int64_t v, const std::string& where) {
    if (!range.contains(v)) {
      r.fail(where + " holds " + std::to_string(v) + ", outside the image's range " + range.text());
    }
    return static_cast<std::int32_t>(v);
  };
  DecodedChunk<n> out{k, grid.chunk_builder(fill)};
  const Index<n> c = detail::unlinear<n>(k, grid.chunk_counts());
  const std::string chunk_name = "chunk " + std::to_string(k);
  if (form == 0) {
    const std::int32_t v = checked(r.i(4, "value"), chunk_name);
    for (int t = 0; t < Grid<n>::kTilesPerChunk; ++t) out.chunk.set_uniform(t, v);
    r.end();
    return out;
  }
  std::array<std::int32_t, Grid<n>::kTileCells> values;
  std::array<std::uint8_t, Grid<n>::kTileCells> mask;
  const int w = static_cast<int>(width);  // 1, 2 or 4 (checked above)
  const bool whole = whole_chunk<n>(grid, c);
  detail::for_each_tile_of_chunk<n>(grid, c, [&](int t, const Index<n>&) {
    // Named only when something is wrong: this loop runs once per tile of the image.
    const auto tile_name = [&] { return chunk_name + " tile " + std::to_string(t); };
    const std::uint64_t kind = r.u(1, "tile kind");
    if (kind == 0) {
      const std::int64_t v = r.i(4, "tile value");
      out.chunk.set_uniform(
          t, range.contains(v) ? static_cast<std::int32_t>(v) : checked(v, tile_name()));
      return;
    }
    if (kind != 1) {
      r.fail(tile_name() + ": must be 0 (uniform) or 1 (dense), got " + std::to_string(kind));
    }
    tile_mask<n>(grid, c, whole, t, mask);
    std::size_t inside = 0;
    for (const std::uint8_t in : mask) inside += in;
    const std::byte* at = r.take(inside * width, "tile cells");
    std::int64_t lo = range.hi, hi = range.lo;  // of the tile's in-grid values
    const bool ok = w == 1   ? read_cells<1>(at, mask, values, range, lo, hi)
                    : w == 2 ? read_cells<2>(at, mask, values, range, lo, hi)
                             : read_cells<4>(at, mask, values, range, lo, hi);
    if (!ok) {
      for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
        if (mask[static_cast<std::size_t>(cell)])
          checked(values[static_cast<std::size_t>(cell)], tile_name());
      }
    }
    if (lo == hi) {
      r.fail(tile_name() + ": sent cell by cell but all its cells hold " + std::to_string(lo) +
             " (it must be sent as one value)");
    }
    out.chunk.set_values(t, values, mask);
  });
  r.end();
  std::int32_t v;
  if (out.chunk.uniform(v)) {
    r.fail(chunk_name + ": sent tile by tile but all its tiles hold " + std::to_string(v) +
           " (it must be sent as one value)");
  }
  return out;
}

// ---- summaries and ends -------------------------------------------------------------------

std::vector<std::byte> encode_chunks_done(const ChunksDone& done) {
  std::vector<std::byte> out;
  put_magic(out, kDoneMagic);
  put(out, 0, 4);  // reserved
  put(out, static_cast<std::uint64_t>(done.chunks_sent), 8);
  put(out, static_cast<std::uint64_t>(done.stats.block_evaluations), 8);
  put(out, static_cast<std::uint64_t>(done.stats.cell_evaluations), 8);
  put(out, static_cast<std::uint64_t>(done.stats.tape_prunings), 8);
  for (const std::int64_t s : done.size) put(out, static_cast<std::uint64_t>(s), 8);
  put(out, static_cast<std::uint32_t>(done.surround), 4);
  put(out, 0, 4);  // reserved
  return out;
}

ChunksDone decode_chunks_done(std::span<const std::byte> message) {
  Reader r(message, "chunks-done message");
  if (!has_magic(message, kDoneMagic)) r.fail("not a chunks-done message (bad magic)");
  if (message.size() != kDoneBytes) {
    r.fail("must be " + std::to_string(kDoneBytes) + " bytes, got " +
           std::to_string(message.size()));
  }
  r.u(4, "magic");
  if (r.u(4, "reserved") != 0) r.fail("reserved: must be 0");
  ChunksDone d;
  const auto count = [&](const char* field) {
    const std::int64_t x = r.i(8, field);
    if (x < 0) r.fail(std::string(field) + ": must be >= 0, got " + std::to_string(x));
    return x;
  };
  d.chunks_sent = count("chunks_sent");
  d.stats.block_evaluations = count("block_evaluations");
  d.stats.cell_evaluations = count("cell_evaluations");
  d.stats.tape_prunings = count("tape_prunings");
  for (std::int64_t& s : d.size) s = count("size");
  d.surround = static_cast<std::int32_t>(r.i(4, "surround"));
  if (r.u(4, "reserved") != 0) r.fail("reserved: must be 0");
  r.end();
  return d;
}

std::vector<std::byte> encode_begin(const Identity& identity) {
  std::vector<std::byte> out;
  put_magic(out, kBeginMagic);
  put(out, 0, 4);
  out.insert(out.end(), identity.begin(), identity.end());
  return out;
}

Identity decode_begin(std::span<const std::byte> message) {
  Reader r(message, "begin message");
  if (!has_magic(message, kBeginMagic)) r.fail("not a begin message (bad magic)");
  if (message.size() != kBeginBytes) {
    r.fail("must be " + std::to_string(kBeginBytes) + " bytes, got " +
           std::to_string(message.size()));
  }
  r.u(4, "magic");
  if (r.u(4, "reserved") != 0) r.fail("reserved: must be 0");
  Identity id;
  const std::byte* p = r.take(id.size(), "identity");
  std::copy(p, p + id.size(), id.begin());
  r.end();
  return id;
}

std::vector<std::byte> encode_frames(std::span<const CompressedChunk> frames) {
  std::vector<std::byte> out;
  std::size_t bytes = 8;
  for (const CompressedChunk& f : frames) bytes += kFrameRecordBytes + f.encoded.frame.size();
  out.reserve(bytes);
  put_magic(out, kFramesMagic);
  put(out, frames.size(), 4);
  for (const CompressedChunk& f : frames) {
    const native_detail::EncodedChunk& c = f.encoded;
    put(out, static_cast<std::uint64_t>(f.chunk), 8);
    put(out, c.uniform ? 0 : 1, 1);
    put(out, 0, 3);
    put(out, c.uniform ? c.stored : c.payload_bytes, 4);
    put(out, c.frame.size(), 4);
    put(out, 0, 4);
    put(out, c.frame_xxh64, 8);
    put(out, c.uniform_tiles, 8);
    put(out, c.dense_tiles, 8);
    put(out, c.dense_cells, 8);
    out.insert(out.end(), c.frame.begin(), c.frame.end());
  }
  return out;
}

std::vector<CompressedChunk> decode_frames(std::span<const std::byte> message) {
  Reader r(message, "frames message");
  if (!has_magic(message, kFramesMagic)) r.fail("not a frames message (bad magic)");
  r.u(4, "magic");
  const std::uint64_t count = r.u(4, "count");
  if (count < 1) r.fail("count: must be at least 1");
  // Every record takes kFrameRecordBytes: a count the message cannot hold allocates nothing.
  if (count > (message.size() - 8) / kFrameRecordBytes) {
    r.fail("count: " + std::to_string(count) + " records do not fit in " +
           std::to_string(message.size()) + " bytes");
  }
  std::vector<CompressedChunk> out(static_cast<std::size_t>(count));
  for (CompressedChunk& f : out) {
    const std::uint64_t chunk = r.u(8, "chunk");
    if (chunk >= static_cast<std::uint64_t>(kMaxChunks))
      r.fail("chunk: " + std::to_string(chunk) + " is beyond any grid's chunks");
    f.chunk = static_cast<std::int64_t>(chunk);
    const std::uint64_t form = r.u(1, "form");
    if (form > 1) r.fail("form: must be 0 (uniform) or 1 (tiled), got " + std::to_string(form));
    if (r.u(3, "reserved") != 0) r.fail("reserved: must be 0");
    native_detail::EncodedChunk& c = f.encoded;
    c.uniform = form == 0;
    const std::uint64_t word = r.u(4, "word");
    (c.uniform ? c.stored : c.payload_bytes) = static_cast<std::uint32_t>(word);
    const std::uint64_t frame_bytes = r.u(4, "frame_bytes");
    if (r.u(4, "reserved") != 0) r.fail("reserved: must be 0");
    c.frame_xxh64 = r.u(8, "frame_xxh64");
    c.uniform_tiles = r.u(8, "uniform_tiles");
    c.dense_tiles = r.u(8, "dense_tiles");
    c.dense_cells = r.u(8, "dense_cells");
    if (c.uniform && frame_bytes != 0) r.fail("frame_bytes: must be 0 for a uniform chunk");
    if (!c.uniform && frame_bytes == 0) r.fail("frame_bytes: must be at least 1 for a tiled chunk");
    const std::byte* p = r.take(static_cast<std::size_t>(frame_bytes), "frame");
    c.frame.assign(p, p + frame_bytes);
  }
  r.end();
  return out;
}

std::vector<std::byte> encode_window_done(const WindowDone& done) {
  std::vector<std::byte> out;
  put_magic(out, kWindowMagic);
  put(out, 0, 4);
  for (const std::int64_t x : {done.first, done.end, done.grid_bytes, done.dense_tiles})
    put(out, static_cast<std::uint64_t>(x), 8);
  return out;
}

WindowDone decode_window_done(std::span<const std::byte> message) {
  Reader r(message, "window-done message");
  if (!has_magic(message, kWindowMagic)) r.fail("not a window-done message (bad magic)");
  if (message.size() != kWindowBytes) {
    r.fail("must be " + std::to_string(kWindowBytes) + " bytes, got " +
           std::to_string(message.size()));
  }
  r.u(4, "magic");
  if (r.u(4, "reserved") != 0) r.fail("reserved: must be 0");
  WindowDone d;
  for (auto [x, field] :
       {std::pair{&d.first, "first"}, std::pair{&d.end, "end"},
        std::pair{&d.grid_bytes, "grid_bytes"}, std::pair{&d.dense_tiles, "dense_tiles"}}) {
    *x = r.i(8, field);
    if (*x < 0) r.fail(std::string(field) + ": must be >= 0, got " + std::to_string(*x));
  }
  if (d.end < d.first) r.fail("end: before first");
  r.end();
  return d;
}

std::vector<std::byte> encode_assign(const Assign& assign) {
  std::vector<std::byte> out;
  put_magic(out, kAssignMagic);
  put(out, static_cast<std::uint32_t>(assign.kind), 4);
  put(out, static_cast<std::uint64_t>(assign.first), 8);
  put(out, static_cast<std::uint64_t>(assign.end), 8);
  return out;
}

Assign decode_assign(std::span<const std::byte> message) {
  Reader r(message, "assign message");
  if (!has_magic(message, kAssignMagic)) r.fail("not an assign message (bad magic)");
  if (message.size() != kAssignBytes) {
    r.fail("must be " + std::to_string(kAssignBytes) + " bytes, got " +
           std::to_string(message.size()));
  }
  r.u(4, "magic");
  const std::uint64_t kind = r.u(4, "kind");
  if (kind > 2)
    r.fail("kind: must be 0 (unit), 1 (window over) or 2 (stop), got " + std::to_string(kind));
  Assign a;
  a.kind = static_cast<Assign::Kind>(kind);
  a.first = r.i(8, "first");
  if (a.first < 0) r.fail("first: must be >= 0, got " + std::to_string(a.first));
  a.end = r.i(8, "end");
  if (a.end < a.first) r.fail("end: before first");
  if (a.kind == Assign::Kind::unit && a.end == a.first) r.fail("end: a unit holds no chunk");
  r.end();
  return a;
}

std::vector<std::byte> encode_check_parts(const CheckParts& c) {
  std::vector<std::byte> out;
  put_magic(out, kCheckMagic);
  put(out, c.check.size(), 4);
  for (const char ch : c.check) out.push_back(static_cast<std::byte>(ch));
  put(out, c.parts.size(), 8);
  for (const CheckPart& p : c.parts) {
    for (const std::int64_t x : {p.chunk, p.checked, p.violated, p.undecided, p.improvable})
      put(out, static_cast<std::uint64_t>(x), 8);
    put(out, std::bit_cast<std::uint64_t>(p.slack_sum), 8);
    put(out, static_cast<std::uint64_t>(p.slack_count), 8);
    put(out, p.lost_steps.size(), 4);
    for (const auto& [k, v] : p.lost_steps) {
      put(out, static_cast<std::uint64_t>(k), 8);
      put(out, static_cast<std::uint64_t>(v), 8);
    }
    put(out, p.worst.size(), 4);
    for (const auto& [severity, cell] : p.worst) {
      put(out, std::bit_cast<std::uint64_t>(severity), 8);
      put(out, cell.index.size(), 1);
      for (const std::int64_t x : cell.index) put(out, static_cast<std::uint64_t>(x), 8);
      for (const double x : cell.centre) put(out, std::bit_cast<std::uint64_t>(x), 8);
      put(out, static_cast<std::uint32_t>(cell.value), 4);
      put(out, std::bit_cast<std::uint64_t>(cell.slack), 8);
      put(out, cell.what.size(), 4);
      for (const char ch : cell.what) out.push_back(static_cast<std::byte>(ch));
    }
  }
  return out;
}

CheckParts decode_check_parts(std::span<const std::byte> message) {
  Reader r(message, "check-parts message");
  if (!has_magic(message, kCheckMagic)) r.fail("not a check-parts message (bad magic)");
  r.u(4, "magic");
  CheckParts c;
  const std::uint64_t name = r.u(4, "check_bytes");
  if (name > kCheckNameMax)
    r.fail("check_bytes: at most " + std::to_string(kCheckNameMax) + ", got " +
           std::to_string(name));
  c.check = r.text(static_cast<std::size_t>(name), "check");
  const std::uint64_t count = r.u(8, "parts");
  if (count > message.size() / kPartMinBytes)
    r.fail("parts: " + std::to_string(count) + " parts cannot fit in " +
           std::to_string(message.size()) + " bytes");
  const auto count_field = [&](const char* field) {
    const std::int64_t x = r.i(8, field);
    if (x < 0) r.fail(std::string(field) + ": must be >= 0, got " + std::to_string(x));
    return x;
  };
  c.parts.resize(static_cast<std::size_t>(count));
  for (CheckPart& p : c.parts) {
    p.chunk = r.i(8, "chunk");
    if (p.chunk < -1) r.fail("chunk: must be >= -1, got " + std::to_string(p.chunk));
    p.checked = count_field("checked");
    p.violated = count_field("violated");
    p.undecided = count_field("undecided");
    p.improvable = count_field("improvable");
    p.slack_sum = std::bit_cast<double>(r.u(8, "slack_sum"));
    p.slack_count = count_field("slack_count");
    const std::uint64_t steps = r.u(4, "lost_steps");
    if (steps > message.size() / 16) r.fail("lost_steps: too many for the message");
    for (std::uint64_t j = 0; j < steps; ++j) {
      const std::int64_t k = count_field("lost_steps.steps");
      p.lost_steps[k] = count_field("lost_steps.cells");
    }
    if (p.lost_steps.size() != steps) r.fail("lost_steps: a step listed twice");
    const std::uint64_t worst = r.u(4, "worst");
    if (worst > 4 * PropertyReport::kWorst)
      r.fail("worst: at most " + std::to_string(4 * PropertyReport::kWorst) + " cells, got " +
             std::to_string(worst));
    if (worst > message.size() / kCellMinBytes) r.fail("worst: too many for the message");
    p.worst.resize(static_cast<std::size_t>(worst));
    for (auto& [severity, cell] : p.worst) {
      severity = std::bit_cast<double>(r.u(8, "worst.severity"));
      const std::uint64_t dims = r.u(1, "worst.dimension");
      if (dims < 1 || dims > 4)
        r.fail("worst.dimension: must be 1..4, got " + std::to_string(dims));
      cell.index.resize(static_cast<std::size_t>(dims));
      cell.centre.resize(static_cast<std::size_t>(dims));
      for (std::int64_t& x : cell.index) x = r.i(8, "worst.index");
      for (double& x : cell.centre) x = std::bit_cast<double>(r.u(8, "worst.centre"));
      cell.value = static_cast<std::int32_t>(r.i(4, "worst.value"));
      cell.slack = std::bit_cast<double>(r.u(8, "worst.slack"));
      const std::uint64_t what = r.u(4, "worst.what_bytes");
      if (what > kWhatMax)
        r.fail("worst.what_bytes: at most " + std::to_string(kWhatMax) + ", got " +
               std::to_string(what));
      cell.what = r.text(static_cast<std::size_t>(what), "worst.what");
    }
  }
  r.end();
  return c;
}

std::vector<std::byte> encode_end(const cli::Outcome& outcome) {
  std::vector<std::byte> out;
  put_magic(out, kEndMagic);
  put(out, static_cast<std::uint32_t>(outcome.status), 4);
  put(out, outcome.error.size(), 4);
  put(out, outcome.hint.size(), 4);
  for (const char ch : outcome.error) out.push_back(static_cast<std::byte>(ch));
  for (const char ch : outcome.hint) out.push_back(static_cast<std::byte>(ch));
  return out;
}

cli::Outcome decode_end(std::span<const std::byte> message) {
  Reader r(message, "end message");
  if (!has_magic(message, kEndMagic)) r.fail("not an end message (bad magic)");
  r.u(4, "magic");
  cli::Outcome o;
  const std::uint64_t status = r.u(4, "status");
  if (status > 255) r.fail("status: must be an exit status 0..255, got " + std::to_string(status));
  o.status = static_cast<int>(status);
  const std::uint64_t error_bytes = r.u(4, "error_bytes");
  const std::uint64_t hint_bytes = r.u(4, "hint_bytes");
  if (error_bytes + hint_bytes != message.size() - kEndHeader) {
    r.fail("error_bytes + hint_bytes: " + std::to_string(error_bytes + hint_bytes) +
           ", but the message has " + std::to_string(message.size() - kEndHeader) +
           " bytes of text");
  }
  o.error = r.text(error_bytes, "error");
  o.hint = r.text(hint_bytes, "hint");
  r.end();
  if (o.status == 0 && !o.error.empty()) r.fail("status 0 with an error message");
  return o;
}

#define CEDAR_MPI_WIRE(n)                                                              \
  template std::vector<std::byte> encode_chunk<n>(const Grid<n>&, std::int64_t);       \
  template DecodedChunk<n> decode_chunk<n>(std::span<const std::byte>, const Grid<n>&, \
                                           std::int32_t, detail::ValueRange);
CEDAR_MPI_WIRE(1)
CEDAR_MPI_WIRE(2)
CEDAR_MPI_WIRE(3)
CEDAR_MPI_WIRE(4)
#undef CEDAR_MPI_WIRE

}  // namespace cedar::mpi
