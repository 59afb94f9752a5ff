// SPEC §3, §3.1, §9: the mapping between cedar's images and the dense sample arrays of the
// interchange formats (src/io/volume.hpp; conventions in include/cedar/io/nrrd.hpp and
// docs/format.md "Interchange"). Shared by NRRD, MetaImage and OpenVDB.

#include "volume.hpp"

#include <unistd.h>

#include <xxhash.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "core/atomic_file.hpp"
#include "core/bytes.hpp"
#include "core/errors.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"

namespace cedar {

double volume_tolerance(const VolumeReadOptions& options, double sigma) noexcept {
  return options.tolerance >= 0.0 ? options.tolerance : sigma / 256.0;
}

namespace io_detail {
namespace {

using detail::fail;
using detail::format_number;
using detail::load_le;
using detail::store_le;

/// An integer sample, saturated to the int64 range (only uint64 can exceed it). Each case
/// loads a constant width (unrolled; this runs once per cell of an import).
std::int64_t integer_sample(const std::byte* d, SampleType type, std::int64_t k) noexcept {
  switch (type) {
    case SampleType::int8:
      return static_cast<std::int8_t>(load_le(d + k, 1));
    case SampleType::uint8:
      return static_cast<std::int64_t>(load_le(d + k, 1));
    case SampleType::int16:
      return static_cast<std::int16_t>(load_le(d + 2 * k, 2));
    case SampleType::uint16:
      return static_cast<std::int64_t>(load_le(d + 2 * k, 2));
    case SampleType::int32:
      return static_cast<std::int32_t>(load_le(d + 4 * k, 4));
    case SampleType::uint32:
      return static_cast<std::int64_t>(load_le(d + 4 * k, 4));
    case SampleType::int64:
      return static_cast<std::int64_t>(load_le(d + 8 * k, 8));
    case SampleType::uint64: {
      const std::uint64_t x = load_le(d + 8 * k, 8);
      return x > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                 ? std::numeric_limits<std::int64_t>::max()
                 : static_cast<std::int64_t>(x);
    }
    default:  // a float type: not an integer sample (callers check is_float first)
      return static_cast<std::int64_t>(load_le(d + k * sample_bytes(type), sample_bytes(type)));
  }
}

double float_sample(const std::byte* d, SampleType type, std::int64_t k) noexcept {
  if (type == SampleType::float32)
    return std::bit_cast<float>(static_cast<std::uint32_t>(load_le(d + k * 4, 4)));
  return std::bit_cast<double>(load_le(d + k * 8, 8));
}

std::int64_t integer_sample(const Volume& v, std::int64_t k) noexcept {
  return integer_sample(v.data.data(), v.type, k);
}
double float_sample(const Volume& v, std::int64_t k) noexcept {
  return float_sample(v.data.data(), v.type, k);
}

template <int n>
std::string cell_name(const Index<n>& size, std::int64_t k) {
  std::string s = "sample " + std::to_string(k) + " (cell (";
  for (int i = 0; i < n; ++i) {
    s += (i ? ", " : "") + std::to_string(k % size[i]);
    k /= size[i];
  }
  return s + "))";
}

template <int n>
bool on_border(const Index<n>& size, std::int64_t k) noexcept {
  for (int i = 0; i < n; ++i) {
    const std::int64_t p = k % size[i];
    if (p == 0 || p == size[i] - 1) return true;
    k /= size[i];
  }
  return false;
}

/// Calls f(k) for every sample k in [0, count), in parallel blocks (in the caller's arena). f
/// throws cedar::Error for a bad sample; the error of the smallest such k is the one thrown
/// (f(k) is called again for it), whatever the threads.
template <class F>
void for_samples(std::int64_t count, F&& f) {
  std::atomic<std::int64_t> first_bad{count};
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, count, std::int64_t{1} << 16),
                    [&](const tbb::blocked_range<std::int64_t>& r) {
                      if (r.begin() > first_bad.load(std::memory_order_relaxed)) return;
                      for (std::int64_t k = r.begin(); k < r.end(); ++k) {
                        try {
                          f(k);
                        } catch (const Error&) {
                          std::int64_t seen = first_bad.load();
                          while (k < seen && !first_bad.compare_exchange_weak(seen, k)) {
                          }
                          return;
                        }
                      }
                    });
  if (const std::int64_t k = first_bad.load(); k < count) {
    f(k);  // throws the message of the first bad sample
    throw Error("internal: sample " + std::to_string(k) + " failed once only");
  }
}

/// Samples decoded to cell values, not zeroed first (every one is written).
using CellValues = std::unique_ptr<std::int32_t[]>;
inline CellValues cell_values(std::int64_t count) {
  return CellValues(new std::int32_t[static_cast<std::size_t>(count)]);
}

// A dense export holds every cell's sample in memory (twice, with the encoded file): refused
// before anything is allocated when that exceeds half the machine's memory, with the numbers.
void check_dense_size(const std::string& name, std::int64_t cells, int sample_bytes) {
  const double bytes = static_cast<double>(cells) * sample_bytes;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  const double memory = pages > 0 && page > 0 ? static_cast<double>(pages) * page : 0.0;
  if (memory > 0 && !(2 * bytes <= memory)) {
    char text[160];
    std::snprintf(text, sizeof text, "%.3g GB (this machine has %.3g GB of memory)", bytes / 1e9,
                  memory / 1e9);
    throw Error(name + ": " + std::to_string(cells) + " cells, dense output needs " + text +
                "; write a .cedar (sparse) or a .vdb instead, or coarsen the image first");
  }
}

// ---- grids from and to dense arrays ---------------------------------------------------------
/// The slabs an import reads (image_of): whole tile layers of the last axis, about 2^23 cells,
/// and within one chunk layer (8, 16 or 32 planes) or whole chunk layers (a multiple of 64), so
/// that every chunk's tiles arrive in the order of its tile index.
inline std::int64_t read_slab_planes(std::int64_t plane) noexcept {
  const std::int64_t target =
      test_read_slab_cells > 0 ? test_read_slab_cells : std::int64_t{1} << 23;
  const std::int64_t p = std::max<std::int64_t>(1, target / plane);
  if (p >= kChunkSide) return p - p % kChunkSide;
  return p >= 32 ? 32 : p >= 16 ? 16 : 8;
}

/// The tile t of chunk c: its first cell and whether it starts inside the grid.
template <int n>
bool tile_base(const Index<n>& size, const Index<n>& c, int t, Index<n>& base) noexcept {
  using G = Grid<n>;
  bool inside = true;
  for (int i = 0; i < n; ++i) {
    base[i] = c[i] * G::kChunkSide + ((t >> (3 * i)) & 7) * G::kTileSide;
    inside = inside && base[i] < size[i];
  }
  return inside;
}

/// The grid of a volume whose samples come from `data` slab by slab (read_slab_planes): each slab
/// is read (byte-swapped when `big`), decoded by decode(samples, first, cells, u) into the cell
/// values u of samples [first, first + cells) (which throws for a bad sample, and is called for
/// the slabs in order), and its tiles are stored in the builders of their chunks; a chunk is
/// installed when its last tile layer is read. Every chunk gets the calls grid_from of the whole
/// volume would make — the same tiles in the same order — so the grid is the same.
template <int n, class Decode>
Grid<n> grid_streamed(const Index<n>& size, int width, std::int32_t fill, SampleType type,
                      SampleSource& data, bool big, Decode&& decode) {
  using G = Grid<n>;
  Grid<n> grid(size, width, fill);
  const Index<n> per_axis = grid.chunk_counts();
  std::array<std::int64_t, n> stride{};
  stride[0] = 1;
  for (int i = 1; i < n; ++i) stride[i] = stride[i - 1] * size[i - 1];
  const std::int64_t plane = stride[n - 1];  // cells per unit of the last axis
  const std::int64_t depth = size[n - 1];
  const std::int64_t planes = std::min(depth, read_slab_planes(plane));
  std::int64_t layer_chunks = 1;  // chunks per chunk layer of the last axis
  for (int i = 0; i + 1 < n; ++i) layer_chunks *= per_axis[i];
  Index<n> layer_axis = per_axis;  // the chunks of one layer
  layer_axis[n - 1] = 1;
  const auto b = static_cast<std::size_t>(sample_bytes(type));
  std::vector<std::byte> buffer;
  const CellValues u = cell_values(planes * plane);
  std::vector<typename G::ChunkBuilder> builders;
  constexpr int kLayerShift = 3 * (n - 1);  // tile index >> this: its tile layer in the chunk
  for (std::int64_t z0 = 0; z0 < depth; z0 += planes) {
    const std::int64_t z1 = std::min(depth, z0 + planes);
    const std::int64_t first = z0 * plane, cells = (z1 - z0) * plane;
    std::span<const std::byte> samples = data.next(static_cast<std::size_t>(cells) * b, buffer);
    if (big && b > 1) {
      if (samples.data() != buffer.data()) buffer.assign(samples.begin(), samples.end());
      for (std::size_t k = 0; k < buffer.size(); k += b)
        std::reverse(buffer.begin() + static_cast<std::ptrdiff_t>(k),
                     buffer.begin() + static_cast<std::ptrdiff_t>(k + b));
      samples = buffer;
    }
    decode(samples.data(), first, cells, u.get());
    for (std::int64_t cz = z0 / G::kChunkSide; cz * G::kChunkSide < z1; ++cz) {
      const std::int64_t c0 = cz * G::kChunkSide;
      if (c0 >= z0) {
        builders.clear();
        for (std::int64_t j = 0; j < layer_chunks; ++j)
          builders.push_back(grid.chunk_builder(fill));
      }
      // The tile layers of this chunk layer in the slab, and whether the layer ends in it.
      const int ta = static_cast<int>((std::max(z0, c0) - c0) / G::kTileSide);
      const int tb = static_cast<int>((std::min(z1, c0 + G::kChunkSide) - c0 + G::kTileSide - 1) /
                                      G::kTileSide);
      const bool ends = std::min(depth, c0 + G::kChunkSide) <= z1;
      tbb::parallel_for(
          tbb::blocked_range<std::int64_t>(0, layer_chunks, 1),
          [&](const tbb::blocked_range<std::int64_t>& r) {
            std::array<std::int32_t, G::kTileCells> values{};
            std::array<std::uint8_t, G::kTileCells> mask{};
            for (std::int64_t j = r.begin(); j < r.end(); ++j) {
              Index<n> c = detail::unlinear<n>(j, layer_axis);
              c[n - 1] = cz;
              typename G::ChunkBuilder& builder = builders[static_cast<std::size_t>(j)];
              for (int t = ta << kLayerShift; t < (tb << kLayerShift); ++t) {
                Index<n> base;
                if (!tile_base<n>(size, c, t, base))
                  continue;  // beyond the grid: stays the uniform fill, never read
                grid.in_grid_mask(c, t, mask);
                for (int q = 0; q < G::kTileCells; ++q) {
                  if (!mask[static_cast<std::size_t>(q)]) {
                    values[static_cast<std::size_t>(q)] = 0;
                    continue;
                  }
                  std::int64_t k = -first;
                  for (int i = 0; i < n; ++i) k += (base[i] + ((q >> (3 * i)) & 7)) * stride[i];
                  values[static_cast<std::size_t>(q)] = u[static_cast<std::size_t>(k)];
                }
                builder.set_values(t, values, mask);
              }
              if (ends) grid.set_chunk(c, std::move(builder));
            }
          });
    }
  }
  data.finish();
  return grid;
}

/// The edge chunks of `grid` (those with tiles beyond its size) rebuilt with builders of fill
/// `fill`: the grid grid_streamed would have built with that fill (the tiles beyond the grid are
/// the only ones the fill reaches), for an import that learns its surround at the end.
template <int n>
void refill_edges(Grid<n>& grid, std::int32_t fill) {
  using G = Grid<n>;
  const Index<n> size = grid.size(), per_axis = grid.chunk_counts();
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, grid.chunk_count(), 1),
                    [&](const tbb::blocked_range<std::int64_t>& r) {
                      std::array<std::int32_t, G::kTileCells> values{};
                      std::array<std::uint8_t, G::kTileCells> mask{};
                      for (std::int64_t kc = r.begin(); kc < r.end(); ++kc) {
                        const Index<n> c = detail::unlinear<n>(kc, per_axis);
                        bool edge = false;
                        for (int i = 0; i < n; ++i)
                          edge = edge || (c[i] + 1) * G::kChunkSide > size[i];
                        if (!edge) continue;
                        typename G::ChunkBuilder builder = grid.chunk_builder(fill);
                        for (int t = 0; t < G::kTilesPerChunk; ++t) {
                          Index<n> base;
                          if (!tile_base<n>(size, c, t, base)) continue;
                          grid.in_grid_mask(c, t, mask);
                          Index<n> tile;
                          for (int i = 0; i < n; ++i) tile[i] = base[i] / G::kTileSide;
                          grid.read_tile(tile, values);  // padding cells read as 0
                          builder.set_values(t, values, mask);
                        }
                        grid.set_chunk(c, std::move(builder));
                      }
                    });
}

template <int n>
std::string join_numbers(const Vec<n>& v) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? " " : "") + format_number(v[i]);
  return s;
}
template <int n>
std::string join_numbers(const Index<n>& v) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? " " : "") + std::to_string(v[i]);
  return s;
}

// ---- export ---------------------------------------------------------------------------------
template <class Image>
Volume export_header(const Image& image, VolumeValues values, const std::string& name,
                     double& gamma) {
  constexpr int n = image_dimension<std::decay_t<decltype(image)>>;
  Volume v;
  v.dimension = n;
  v.sigma = image.frame.sigma;
  for (int i = 0; i < n; ++i) {
    v.size.push_back(image.frame.size[i]);
    // SPEC §0: the sample of cell 0 is its centre o + σ/2 (rounded to nearest; the exact o is
    // in cedar_origin).
    v.first_sample.push_back(image.frame.origin[i] + 0.5 * image.frame.sigma);
  }
  v.keys["kind"] = image_kind_name(Image::kind);
  v.keys["n"] = std::to_string(n);
  v.keys["size"] = join_numbers<n>(image.frame.size);
  v.keys["sigma"] = format_number(image.frame.sigma);
  v.keys["origin"] = join_numbers<n>(image.frame.origin);
  v.keys["surround"] = std::to_string(image.surround);
  gamma = 0.0;
  std::int64_t m = 1;
  if constexpr (Image::kind == ImageKind::cdr) {
    Quant q;
    try {
      q = Quant::make(image.quant.gamma, image.quant.m, image.quant.bits);
    } catch (const Error& err) {
      throw Error(name + ": image.quant." + err.what());
    }
    gamma = q.gamma;
    m = q.m;
    v.keys["gamma"] = format_number(q.gamma);
    v.keys["m"] = std::to_string(q.m);
    v.keys["delta"] = format_number(q.delta());
    v.keys["bits"] = std::to_string(q.bits);
    v.type = m <= 127 ? SampleType::int8 : m <= 32767 ? SampleType::int16 : SampleType::int32;
  } else {
    if (values == VolumeValues::distance) {
      throw Error(name + ": --as distance: only a cdr has distances; this is " +
                  std::string(image_kind_name(Image::kind)));
    }
    v.type = SampleType::int8;
  }
  if (values == VolumeValues::distance) v.type = SampleType::float32;
  v.keys["values"] = values == VolumeValues::distance ? "distance" : "integers";
  check_dense_size(name, v.count(), sample_bytes(v.type));  // before any allocation (issue 11)
  v.keys["checksum"] = std::string(16, '0');  // the length of the real one (checksum_of)
  return v;
}

/// The sample of value u in type T (the low bytes of u for an integer type, float32 γ·u), and
/// the value checksum_of reads back from it (u, or the nearest integer to the float over γ).
template <class T>
struct SampleCodec {
  double gamma;
  T sample(std::int32_t u) const noexcept {
    if constexpr (std::is_same_v<T, float>) {
      return static_cast<float>(gamma * u);
    } else {
      return static_cast<T>(u);
    }
  }
  std::int32_t check_value(T s) const noexcept {
    if constexpr (std::is_same_v<T, float>) {
      const double r = std::nearbyint(static_cast<double>(s) / gamma);
      return std::fabs(r) <= 2147483647.0 ? static_cast<std::int32_t>(r) : 0;  // NaN: 0
    } else {
      return static_cast<std::int32_t>(s);
    }
  }
};

/// The samples (and their checksum values) of the cells whose last coordinate is in [z0, z1),
/// in sample order (axis 0 fastest), tile by tile; a uniform tile is one value.
template <int n, class T>
void fill_slab(const Grid<n>& grid, const SampleCodec<T>& codec, std::int64_t z0, std::int64_t z1,
               T* samples, std::int32_t* sums) {
  using G = Grid<n>;
  constexpr int side = G::kTileSide;
  const Index<n> size = grid.size();
  const Index<n> tiles = grid.tile_counts();
  std::array<std::int64_t, n> stride{};
  stride[0] = 1;
  for (int i = 1; i < n; ++i) stride[i] = stride[i - 1] * size[i - 1];
  const std::int64_t first = z0 * stride[n - 1];  // the slab's first sample
  std::int64_t layer = 1;                         // tiles per layer of the last axis
  for (int i = 0; i + 1 < n; ++i) layer *= tiles[i];
  std::array<std::int32_t, G::kTileCells> values{};
  for (std::int64_t tz = z0 / side; tz * side < z1; ++tz) {
    for (std::int64_t j = 0; j < layer; ++j) {
      Index<n> t;
      std::int64_t rest = j;
      for (int i = 0; i + 1 < n; ++i) {
        t[i] = rest % tiles[i];
        rest /= tiles[i];
      }
      t[n - 1] = tz;
      const bool uniform = grid.tile_uniform(t);
      const std::int32_t fill = uniform ? grid.tile_value(t) : 0;
      if (!uniform) grid.read_tile(t, values);
      const T fill_sample = codec.sample(fill);
      const std::int32_t fill_sum = codec.check_value(fill_sample);
      // Rows of the tile along axis 0: the cells of a row are consecutive samples.
      std::int64_t xa = t[0] * side, xb = std::min<std::int64_t>(xa + side, size[0]);
      if constexpr (n == 1) {
        xa = std::max(xa, z0);
        xb = std::min(xb, z1);
      }
      constexpr int rows = G::kTileCells / side;
      for (int r = 0; r < rows; ++r) {
        std::int64_t k = 0;
        bool inside = true;
        for (int i = 1; i < n; ++i) {
          const std::int64_t p = t[i] * side + ((r >> (3 * (i - 1))) & 7);
          inside = inside && p < size[i];
          if (i == n - 1) inside = inside && p >= z0 && p < z1;
          k += p * stride[i];
        }
        if (!inside) continue;
        k -= first;
        T* out = samples + k;
        std::int32_t* sum = sums + k;
        if (uniform) {
          for (std::int64_t x = xa; x < xb; ++x) {
            out[x] = fill_sample;
            sum[x] = fill_sum;
          }
        } else {
          const std::int32_t* row = values.data() + r * side - t[0] * side;
          for (std::int64_t x = xa; x < xb; ++x) {
            const T s = codec.sample(row[x]);
            out[x] = s;
            sum[x] = codec.check_value(s);
          }
        }
      }
    }
  }
}

/// stream_samples for one dimension and sample type: slabs along the last axis, filled on the
/// workers of a pipeline, checksummed and handed to the sink in order on one thread at a time.
/// A ring of `tokens` buffers bounds the memory: slab i uses buffer i mod tokens, free again once
/// slab i left the last (in-order) stage, before slab i + tokens can enter the first.
template <int n, class T>
std::string stream_typed(const Grid<n>& grid, const Volume& header, double gamma,
                         const SampleStreamOptions& options, const SampleSink& sink) {
  const SampleCodec<T> codec{gamma};
  const Index<n> size = grid.size();
  std::int64_t plane = 1;  // cells per unit of the last axis
  for (int i = 0; i + 1 < n; ++i) plane *= size[i];
  const std::int64_t depth = size[n - 1];
  std::int64_t planes = std::max<std::int64_t>(1, options.slab_cells / plane);
  if (planes >= Grid<n>::kTileSide) planes -= planes % Grid<n>::kTileSide;  // whole tiles
  planes = std::min(planes, depth);
  const std::int64_t slabs = (depth + planes - 1) / planes;
  const int threads = options.exec.effective_threads() > 0
                          ? options.exec.effective_threads()
                          : tbb::this_task_arena::max_concurrency();
  const auto tokens =
      static_cast<std::size_t>(std::min<std::int64_t>(slabs, std::max(1, threads) + 1));
  struct Slab {
    // Not zeroed (fill_slab writes every cell of a slab): allocated once per ring slot, at the
    // largest slab's size.
    std::unique_ptr<T[]> samples;
    std::unique_ptr<std::int32_t[]> sums;
    std::int64_t z0 = 0, z1 = 0;
  };
  std::vector<Slab> ring(tokens);
  Checksum sum(header.keys);
  std::int64_t next = 0;
  bool stopped = false;
  detail::in_arena(options.exec, [&] {
    tbb::parallel_pipeline(
        tokens,
        tbb::make_filter<void, Slab*>(tbb::filter_mode::serial_in_order,
                                      [&](tbb::flow_control& fc) -> Slab* {
                                        if (next == slabs || options.exec.cancelled()) {
                                          stopped = next != slabs;
                                          fc.stop();
                                          return nullptr;
                                        }
                                        Slab* s = &ring[static_cast<std::size_t>(next) % tokens];
                                        s->z0 = next * planes;
                                        s->z1 = std::min(depth, s->z0 + planes);
                                        ++next;
                                        return s;
                                      }) &
            tbb::make_filter<Slab*, Slab*>(
                tbb::filter_mode::parallel,
                [&](Slab* s) {
                  const auto cells = static_cast<std::size_t>((s->z1 - s->z0) * plane);
                  if (!s->samples) {
                    s->samples.reset(new T[static_cast<std::size_t>(planes * plane)]);
                    s->sums.reset(new std::int32_t[static_cast<std::size_t>(planes * plane)]);
                  }
                  fill_slab<n, T>(grid, codec, s->z0, s->z1, s->samples.get(), s->sums.get());
                  if constexpr (std::endian::native != std::endian::little && sizeof(T) > 1) {
                    auto* b = reinterpret_cast<std::byte*>(s->samples.get());
                    for (std::size_t k = 0; k < cells; ++k)
                      std::reverse(b + k * sizeof(T), b + (k + 1) * sizeof(T));
                  }
                  return s;
                }) &
            tbb::make_filter<Slab*, void>(tbb::filter_mode::serial_in_order, [&](Slab* s) {
              const auto cells = static_cast<std::size_t>((s->z1 - s->z0) * plane);
              sum.add(std::span<const std::int32_t>(s->sums.get(), cells));
              sink(std::as_bytes(std::span<const T>(s->samples.get(), cells)), s->z1 == depth);
            }));
  });
  if (stopped) throw Cancelled();
  return sum.hex();
}

template <class Image>
std::string stream_image(const Image& image, const Volume& header, const SampleStreamOptions& o,
                         const SampleSink& sink) {
  constexpr int n = image_dimension<Image>;
  double gamma = 0.0;
  if constexpr (Image::kind == ImageKind::cdr) {
    // The γ export_header wrote (Quant::make succeeded there).
    gamma = Quant::make(image.quant.gamma, image.quant.m, image.quant.bits).gamma;
  }
  switch (header.type) {
    case SampleType::float32:
      return stream_typed<n, float>(image.grid, header, gamma, o, sink);
    case SampleType::int8:
      return stream_typed<n, std::int8_t>(image.grid, header, gamma, o, sink);
    case SampleType::int16:
      return stream_typed<n, std::int16_t>(image.grid, header, gamma, o, sink);
    default:
      return stream_typed<n, std::int32_t>(image.grid, header, gamma, o, sink);
  }
}

// ---- import ---------------------------------------------------------------------------------
struct Keys {
  const Volume& v;
  const std::string& source;

  const std::string& text(const std::string& key) const {
    const auto it = v.keys.find(key);
    if (it == v.keys.end()) fail(source, "cedar_" + key, "missing (cedar_kind is present)");
    return it->second;
  }
  std::int64_t integer(const std::string& key) const {
    std::int64_t x = 0;
    if (!parse_int(text(key), x))
      fail(source, "cedar_" + key, "must be an integer, got '" + text(key) + "'");
    return x;
  }
  double number(const std::string& key) const {
    double x = 0;
    if (!parse_double(text(key), x) || !std::isfinite(x))
      fail(source, "cedar_" + key, "must be a finite number, got '" + text(key) + "'");
    return x;
  }
  std::vector<std::string> words(const std::string& key, int count) const {
    std::vector<std::string> w = split_words(text(key));
    if (static_cast<int>(w.size()) != count) {
      fail(source, "cedar_" + key,
           "must hold " + std::to_string(count) + " numbers, got '" + text(key) + "'");
    }
    return w;
  }
};

template <int n>
Frame<n> frame_of(const Volume& v, double sigma, const Vec<n>& origin, const std::string& source) {
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = v.size[static_cast<std::size_t>(i)];
  try {
    return Frame<n>::make(sigma, origin, size);
  } catch (const Error& err) {
    throw Error(source + ": " + err.what());
  }
}

/// The cedar keys an export writes (docs/format.md); `cdr`: written for a CDR only.
struct KnownKey {
  const char* name;
  bool cdr;
};
constexpr KnownKey kKnownKeys[] = {
    {"bits", true},   {"checksum", false}, {"delta", true},     {"gamma", true},
    {"kind", false},  {"m", true},         {"n", false},        {"origin", false},
    {"sigma", false}, {"size", false},     {"surround", false}, {"values", false},
};

std::string known_key_list() {
  std::string s;
  for (const KnownKey& k : kKnownKeys)
    s += (s.empty() ? "cedar_" : ", cedar_") + std::string(k.name);
  return s;
}

/// Issue 11: a cedar key cedar does not write is refused (a misspelt key would otherwise be
/// ignored and the file read as something else), and so is a CDR key on a BIR or TIR.
void check_key_names(const Volume& v, const std::string& kind, const std::string& source) {
  for (const auto& [name, value] : v.keys) {
    const KnownKey* known = nullptr;
    for (const KnownKey& k : kKnownKeys)
      if (name == k.name) known = &k;
    if (!known) {
      fail(source, "cedar_" + name,
           "unknown cedar key (cedar writes " + known_key_list() +
               "); remove it, or remove every cedar_ key to import the volume as a foreign one");
    }
    if (known->cdr && (kind == "bir" || kind == "tir"))
      fail(source, "cedar_" + name, "applies to a cdr only, and cedar_kind is " + kind);
  }
}

template <int n>
AnyImage import_cedar(const Volume& v, SampleSource& data, bool big, const std::string& source) {
  const Keys keys{v, source};
  const std::string& kind = keys.text("kind");
  check_key_names(v, kind, source);
  if (kind != "bir" && kind != "tir" && kind != "cdr")
    fail(source, "cedar_kind", "must be bir, tir or cdr, got '" + kind + "'");
  if (keys.integer("n") != n) {
    fail(source, "cedar_n",
         keys.text("n") + " disagrees with the volume's dimension " + std::to_string(n));
  }
  const std::vector<std::string> size_words = keys.words("size", n);
  for (int i = 0; i < n; ++i) {
    std::int64_t s = 0;
    if (!parse_int(size_words[static_cast<std::size_t>(i)], s) ||
        s != v.size[static_cast<std::size_t>(i)]) {
      fail(source, "cedar_size",
           "'" + keys.text("size") +
               "' disagrees with the volume's sizes; remove the cedar_ keys "
               "to import it as a foreign volume");
    }
  }
  const double sigma = keys.number("sigma");
  if (!(sigma > 0) || std::fabs(sigma - v.sigma) > 1e-9 * sigma) {
    fail(source, "cedar_sigma",
         keys.text("sigma") + " disagrees with the volume's spacing " + format_number(v.sigma));
  }
  Vec<n> origin;
  const std::vector<std::string> origin_words = keys.words("origin", n);
  for (int i = 0; i < n; ++i) {
    double o = 0;
    if (!parse_double(origin_words[static_cast<std::size_t>(i)], o) || !std::isfinite(o))
      fail(source, "cedar_origin", "must hold finite numbers, got '" + keys.text("origin") + "'");
    origin[i] = o;
    // The file's origin is the centre of cell 0 (SPEC §0), rounded to nearest by the writer.
    const double expect = o + 0.5 * sigma;
    const double slack = 1e-6 * sigma + 1e-12 * std::fabs(o);
    if (std::fabs(v.first_sample[static_cast<std::size_t>(i)] - expect) > slack) {
      fail(
          source, "cedar_origin",
          "'" + keys.text("origin") +
              "' disagrees with the volume's origin (the centre of cell "
              "0 must be cedar_origin + sigma/2); remove the cedar_ keys to import it as a foreign "
              "volume");
    }
  }
  const Frame<n> frame = frame_of<n>(v, sigma, origin, source);
  const std::int64_t surround = keys.integer("surround");
  const std::string& values = keys.text("values");
  if (values != "integers" && values != "distance")
    fail(source, "cedar_values", "must be integers or distance, got '" + values + "'");
  if (values == "integers" && is_float(v.type))
    fail(source, "cedar_values", "says integers, but the samples are floating point");
  if (values == "distance" && (!is_float(v.type) || kind != "cdr"))
    fail(source, "cedar_values", "distance needs a cdr with floating-point samples");

  std::int64_t lo = 0, hi = 1;
  Quant q;
  if (kind == "tir") lo = -1;
  if (kind == "cdr") {
    const double gamma = keys.number("gamma");
    const std::int64_t m = keys.integer("m");
    const std::int64_t bits = keys.integer("bits");
    if (bits < 2 || bits > 32)
      fail(source, "cedar_bits", "must be from 2 to 32, got " + keys.text("bits"));
    try {
      q = Quant::make(gamma, m, static_cast<int>(bits));
    } catch (const Error& err) {
      throw Error(source + ": cedar_" + err.what());
    }
    lo = -m;
    hi = m;
  }
  const bool surround_ok = kind == "bir"   ? (surround == 0 || surround == 1)
                           : kind == "tir" ? (surround == -1 || surround == 1)
                                           : (surround == lo || surround == hi);
  if (!surround_ok) {
    fail(source, "cedar_surround",
         keys.text("surround") + " is not a valid surround for a " + kind +
             (kind == "cdr" ? " (must be -m or +m)" : ""));
  }
  if (kind == "cdr") {
    // δ = γ·m is informative, but a changed δ is a changed file.
    const double delta = keys.number("delta");
    if (std::fabs(delta - q.delta()) > 1e-9 * q.delta()) {
      fail(source, "cedar_delta",
           keys.text("delta") +
               " disagrees with cedar_gamma * cedar_m = " + format_number(q.delta()));
    }
  }

  const bool integers = values == "integers";
  // Issue 11: the checksum over the keys and the decoded values, taken slab by slab in sample
  // order. Exports of cedar before it have none and are read as before (docs/decisions.md
  // "Interchange checksums").
  const auto stored = v.keys.find("checksum");
  std::optional<Checksum> sum;
  if (stored != v.keys.end()) sum.emplace(v.keys);
  const auto decode = [&](const std::byte* d, std::int64_t first, std::int64_t cells,
                          std::int32_t* u) {
    for_samples(cells, [&](std::int64_t j) {
      const std::int64_t k = first + j;  // the sample's index in the volume
      std::int64_t x = 0;
      if (integers) {
        x = integer_sample(d, v.type, j);
      } else {
        // A distance export holds float32 γ·u: u is the nearest integer to x/γ, which must be
        // unambiguous (within ¼ step), else the file was not written by cedar or was edited.
        const double dist = float_sample(d, v.type, j);
        const double r = std::nearbyint(dist / q.gamma);
        if (!std::isfinite(dist) || std::fabs(dist / q.gamma - r) > 0.25 ||
            std::fabs(r) > 2147483647.0) {
          fail(source, cell_name<n>(frame.size, k),
               format_number(dist) +
                   " is not gamma * an integer; remove the cedar_ keys to import "
                   "it as a foreign distance volume");
        }
        x = static_cast<std::int64_t>(r);
      }
      if (x < lo || x > hi) {
        fail(source, cell_name<n>(frame.size, k),
             std::to_string(x) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi) +
                 " for a " + kind);
      }
      u[j] = static_cast<std::int32_t>(x);
    });
    if (sum) sum->add(std::span<const std::int32_t>(u, static_cast<std::size_t>(cells)));
  };
  const auto s32 = static_cast<std::int32_t>(surround);
  const auto made = [&](auto im, std::int32_t m) {
    im.frame = frame;
    im.surround = s32;
    im.grid = grid_streamed<n>(frame.size, Grid<n>::width_for(m), s32, v.type, data, big, decode);
    if (sum) {
      const std::string computed = sum->hex();
      if (stored->second != computed) {
        fail(source, "cedar_checksum",
             "mismatch (stored '" + stored->second + "', computed " + computed +
                 " over the cedar_ keys and the values): the file was changed after cedar wrote "
                 "it; remove every cedar_ key to import it as a foreign volume");
      }
    }
    return AnyImage(std::move(im));
  };
  if (kind == "bir") return made(Bir<n>{}, 1);
  if (kind == "tir") return made(Tir<n>{}, 1);
  Cdr<n> cdr;
  cdr.quant = q;
  return made(std::move(cdr), q.m);
}

/// SPEC §3.1: the largest magnitude u ≤ m with rad(u) ≤ ℓ, certified by the enclosure of rad.
std::int32_t magnitude_for(const Quant& q, double lower_bound) noexcept {
  if (!(lower_bound > 0)) return 0;
  const double guess = std::floor(lower_bound / q.gamma + 0.5);
  std::int64_t u = guess >= static_cast<double>(q.m) ? q.m : static_cast<std::int64_t>(guess);
  while (u > 0 && q.rad(static_cast<std::int32_t>(u)).hi > lower_bound) --u;
  while (u < q.m && q.rad(static_cast<std::int32_t>(u + 1)).hi <= lower_bound) ++u;
  return static_cast<std::int32_t>(u);
}

template <int n>
AnyImage import_foreign(const Volume& v, SampleSource& data, bool big,
                        const VolumeReadOptions& options, const std::string& source) {
  Vec<n> origin;
  double extent = 0;  // the largest coordinate magnitude of a sample
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    origin[i] = v.first_sample[ui] - 0.5 * v.sigma;
    extent = std::max(
        extent, std::fabs(v.first_sample[ui]) + v.sigma * static_cast<double>(v.size[ui] + 1));
  }
  const Frame<n> frame = frame_of<n>(v, v.sigma, origin, source);
  std::atomic<bool> border_all{true};  // every border sample inside (an AND: any order)
  // The surround (the grid builders' fill) is known only after the last sample: the grid is
  // built with the outside value and its edge chunks rebuilt in the rare case every border
  // sample is inside (refill_edges).
  if (!is_float(v.type)) {
    // A binary or label volume: every non-zero sample is interior (docs/decisions.md).
    const auto decode = [&](const std::byte* d, std::int64_t first, std::int64_t cells,
                            std::int32_t* u) {
      for_samples(cells, [&](std::int64_t j) {
        const bool inside = integer_sample(d, v.type, j) != 0;
        u[j] = inside ? 1 : 0;
        if (!inside && on_border<n>(frame.size, first + j))
          border_all.store(false, std::memory_order_relaxed);
      });
    };
    Bir<n> im;
    im.frame = frame;
    im.grid = grid_streamed<n>(frame.size, Grid<n>::width_for(1), 0, v.type, data, big, decode);
    im.surround = border_all ? 1 : 0;
    if (im.surround != 0) refill_edges<n>(im.grid, im.surround);
    return im;
  }
  // A distance volume (SPEC §3.1 under the stated assumption: signed distances in world units,
  // negative inside, each within `tolerance` of the truth at the sample's position).
  Quant q;
  try {
    q = Quant::from_delta(options.delta > 0 ? options.delta : 2.0 * v.sigma,
                          options.bits > 0 ? options.bits : 8);
  } catch (const Error& err) {
    throw Error(source + ": --" + err.what());
  }
  const double tolerance = volume_tolerance(options, v.sigma);
  if (!std::isfinite(tolerance)) fail(source, "--tolerance", "must be a finite number >= 0");
  // ½ ulp of the sample type (the value was rounded to it), and the gap between the file's sample
  // positions and cedar's rounded centre enclosures (a few ulp of the largest coordinate).
  const double type_rounding = v.type == SampleType::float32 ? 0x1p-24 : 0x1p-53;
  const double position = extent * 0x1p-50 * n;
  const auto decode = [&](const std::byte* samples, std::int64_t first, std::int64_t cells,
                          std::int32_t* u) {
    for_samples(cells, [&](std::int64_t j) {
      const std::int64_t k = first + j;
      const double d = float_sample(samples, v.type, j);
      if (!std::isfinite(d))
        fail(source, cell_name<n>(frame.size, k), "is " + format_number(d) + ", not a distance");
      const double error = tolerance + std::fabs(d) * type_rounding + position;
      // ℓ = |d| − ε rounded down (one step below the nearest), a lower bound of the true distance.
      const double lower = std::nextafter(std::fabs(d) - error, 0.0);
      const std::int32_t mag = lower > 0 ? magnitude_for(q, lower) : 0;
      u[j] = d < 0 ? -mag : mag;
      if (!(d < 0) && on_border<n>(frame.size, k))
        border_all.store(false, std::memory_order_relaxed);
    });
  };
  Cdr<n> im;
  im.frame = frame;
  im.quant = q;
  im.grid = grid_streamed<n>(frame.size, Grid<n>::width_for(q.m), q.m, v.type, data, big, decode);
  im.surround = border_all ? -q.m : q.m;
  if (im.surround != q.m) refill_edges<n>(im.grid, im.surround);
  return im;
}

template <int n>
AnyImage import_volume(const Volume& v, SampleSource& data, bool big,
                       const VolumeReadOptions& options, const std::string& source) {
  if (v.keys.count("kind")) return import_cedar<n>(v, data, big, source);
  if (!v.keys.empty()) {
    // cedar keys without cedar_kind: a damaged or misspelt export, never a foreign volume. A
    // misspelt key is named first.
    check_key_names(v, "", source);
    fail(source, "cedar_kind",
         "missing, but the file has cedar_" + v.keys.begin()->first +
             "; remove every cedar_ key to import the volume as a foreign one");
  }
  return import_foreign<n>(v, data, big, options, source);
}

}  // namespace

Checksum::Checksum(const std::map<std::string, std::string>& keys) : state_(XXH64_createState()) {
  if (!state_) throw std::bad_alloc();
  auto* st = static_cast<XXH64_state_t*>(state_);
  XXH64_reset(st, 0);
  for (const auto& [key, value] : keys) {
    if (key == "checksum") continue;
    const std::string line = "cedar_" + key + "=" + value + "\n";
    XXH64_update(st, line.data(), line.size());
  }
}

Checksum::~Checksum() {
  XXH64_freeState(static_cast<XXH64_state_t*>(state_));
}

void Checksum::add(std::span<const std::int32_t> u) {
  if constexpr (std::endian::native == std::endian::little) {
    flush();  // the values so far, in order
    XXH64_update(static_cast<XXH64_state_t*>(state_), u.data(), u.size_bytes());
  } else {
    for (const std::int32_t x : u) add(x);
  }
}

void Checksum::flush() {
  XXH64_update(static_cast<XXH64_state_t*>(state_), buffer_, used_);
  used_ = 0;
}

std::string Checksum::hex() {
  flush();
  char text[17];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(XXH64_digest(static_cast<XXH64_state_t*>(state_))));
  return text;
}

std::string checksum_of(const Volume& v, double gamma) {
  Checksum sum(v.keys);
  const std::int64_t count = v.count();
  for (std::int64_t k = 0; k < count; ++k) {
    if (is_float(v.type)) {
      const double r = std::nearbyint(float_sample(v, k) / gamma);
      sum.add(std::fabs(r) <= 2147483647.0 ? static_cast<std::int32_t>(r) : 0);  // NaN: 0
    } else {
      sum.add(static_cast<std::int32_t>(integer_sample(v, k)));
    }
  }
  return sum.hex();
}

const char* sample_type_name(std::span<const SampleTypeName> table, SampleType type) noexcept {
  for (const SampleTypeName& t : table)
    if (t.type == type) return t.name;
  return "?";
}

bool sample_type_of(std::span<const SampleTypeName> table, std::string_view name,
                    SampleType& type) noexcept {
  for (const SampleTypeName& t : table) {
    if (name == t.name) {
      type = t.type;
      return true;
    }
  }
  return false;
}

int sample_bytes(SampleType type) noexcept {
  switch (type) {
    case SampleType::int8:
    case SampleType::uint8:
      return 1;
    case SampleType::int16:
    case SampleType::uint16:
      return 2;
    case SampleType::int32:
    case SampleType::uint32:
    case SampleType::float32:
      return 4;
    default:
      return 8;
  }
}

bool is_float(SampleType type) noexcept {
  return type == SampleType::float32 || type == SampleType::float64;
}

std::int64_t Volume::count() const noexcept {
  std::int64_t c = 1;
  for (const std::int64_t s : size) c *= s;
  return c;
}

std::uint64_t data_bytes(const Volume& volume) noexcept {
  return static_cast<std::uint64_t>(volume.count()) *
         static_cast<std::uint64_t>(sample_bytes(volume.type));
}

Volume volume_header_of(const AnyImage& image, VolumeValues values, const std::string& name) {
  return std::visit(
      [&](const auto& im) {
        double gamma = 0.0;
        return export_header(im, values, name, gamma);
      },
      image);
}

std::string stream_samples(const AnyImage& image, const Volume& header,
                           const SampleStreamOptions& options, const SampleSink& sink) {
  return std::visit([&](const auto& im) { return stream_image(im, header, options, sink); }, image);
}

Volume volume_of(const AnyImage& image, VolumeValues values, const std::string& name,
                 const SampleStreamOptions& options) {
  Volume v = volume_header_of(image, values, name);
  v.data.resize(static_cast<std::size_t>(data_bytes(v)));
  std::size_t at = 0;
  v.keys["checksum"] =
      stream_samples(image, v, options, [&](std::span<const std::byte> bytes, bool) {
        std::memcpy(v.data.data() + at, bytes.data(), bytes.size());
        at += bytes.size();
      });
  return v;
}

AnyImage image_of(const Volume& volume, const VolumeReadOptions& options,
                  const std::string& source) {
  Exec exec;
  exec.threads = options.threads;  // decoding and checking samples, building the grid
  return detail::in_arena(exec, [&] { return image_in_arena(volume, options, source); });
}

namespace {
AnyImage import_in_arena(const Volume& volume, SampleSource& data, bool big,
                         const VolumeReadOptions& options, const std::string& source) {
  switch (volume.dimension) {
    case 1:
      return import_volume<1>(volume, data, big, options, source);
    case 2:
      return import_volume<2>(volume, data, big, options, source);
    case 3:
      return import_volume<3>(volume, data, big, options, source);
    case 4:
      return import_volume<4>(volume, data, big, options, source);
    default:
      fail(source, "dimension", "must be from 1 to 4, got " + std::to_string(volume.dimension));
  }
}
}  // namespace

AnyImage image_in_arena(const Volume& volume, const VolumeReadOptions& options,
                        const std::string& source) {
  if (volume.data.size() != data_bytes(volume))
    fail(source, "data", "internal: the samples do not match the sizes");
  const std::unique_ptr<SampleSource> data = memory_source(volume.data);
  return import_in_arena(volume, *data, false, options, source);
}

AnyImage image_of(const Volume& header, SampleSource& data, bool big_endian,
                  const VolumeReadOptions& options, const std::string& source) {
  Exec exec;
  exec.threads = options.threads;  // decoding and checking samples, building the grid
  return detail::in_arena(
      exec, [&] { return import_in_arena(header, data, big_endian, options, source); });
}

void check_geometry(const Volume& v, const std::string& source, const std::string& size_field,
                    const std::string& spacing_field, const std::string& origin_field) {
  const auto n = static_cast<std::size_t>(v.dimension);
  if (v.size.size() != n) fail(source, size_field, "must hold " + std::to_string(n) + " sizes");
  std::int64_t cells = 1, chunks = 1;
  for (const std::int64_t s : v.size) {
    if (s < 1 || s > kMaxCellsPerAxis) {
      fail(source, size_field,
           "each size must be from 1 to " + std::to_string(kMaxCellsPerAxis) + ", got " +
               std::to_string(s));
    }
    if (cells > kMaxCells / s)
      fail(source, size_field, "more than " + std::to_string(kMaxCells) + " samples");
    cells *= s;
    chunks *= (s + kChunkSide - 1) / kChunkSide;
    if (chunks > kMaxChunks) {
      fail(source, size_field,
           "more than " + std::to_string(kMaxChunks) + " chunks of 64^n cells: too large");
    }
  }
  if (!std::isfinite(v.sigma) || !(v.sigma > 0))
    fail(source, spacing_field, "must be a finite number > 0, got " + format_number(v.sigma));
  if (v.first_sample.size() != n)
    fail(source, origin_field, "must hold " + std::to_string(n) + " numbers");
  for (const double o : v.first_sample) {
    if (!std::isfinite(o)) fail(source, origin_field, "must be finite, got " + format_number(o));
  }
}

// ---- sample sources -------------------------------------------------------------------------
namespace {

class MemorySource final : public SampleSource {
 public:
  explicit MemorySource(std::span<const std::byte> data) : data_(data) {}
  std::span<const std::byte> next(std::size_t bytes, std::vector<std::byte>&) override {
    if (bytes > data_.size() - at_) throw Error("internal: read past the end of the samples");
    const std::span<const std::byte> piece = data_.subspan(at_, bytes);
    at_ += bytes;
    return piece;
  }

 private:
  std::span<const std::byte> data_;
  std::size_t at_ = 0;
};

class FileSource final : public SampleSource {
 public:
  FileSource(const std::string& path, std::uint64_t offset, std::uint64_t size)
      : path_(path), at_(offset), end_(offset + size) {
    std::uint64_t bytes = 0;
    fd_.emplace(open_regular_file(path, bytes));
  }
  std::span<const std::byte> next(std::size_t bytes, std::vector<std::byte>& buffer) override {
    if (bytes > end_ - at_) throw Error("internal: read past the end of " + path_);
    buffer.resize(bytes);
    read_exact(fd_->get(), buffer.data(), bytes, at_, path_);
    at_ += bytes;
    return buffer;
  }

 private:
  std::string path_;
  std::optional<Fd> fd_;
  std::uint64_t at_, end_;
};

/// A zlib or gzip stream inflated piece by piece (exact size checked), at most kPiece bytes of
/// input held at a time.
class InflateSource final : public SampleSource {
 public:
  static constexpr std::size_t kPiece = std::size_t{1} << 20;

  InflateSource(std::unique_ptr<SampleSource> in, std::uint64_t in_size, std::uint64_t expected,
                const std::string& source, const std::string& field)
      : in_(std::move(in)), in_left_(in_size), expected_(expected), source_(source), field_(field) {
    if (inflateInit2(&z_, 15 + 32) != Z_OK) fail(source, field, "cannot start zlib");  // zlib/gzip
  }
  ~InflateSource() override { inflateEnd(&z_); }
  InflateSource(const InflateSource&) = delete;
  InflateSource& operator=(const InflateSource&) = delete;

  std::span<const std::byte> next(std::size_t bytes, std::vector<std::byte>& buffer) override {
    buffer.resize(bytes);
    std::size_t got = 0;
    while (got < bytes) {
      if (ended_) {
        fail(source_, field_,
             "the compressed data decode to " + std::to_string(out_done_) +
                 " bytes, the header declares " + std::to_string(expected_));
      }
      const std::size_t want = std::min<std::size_t>(bytes - got, std::size_t{1} << 30);
      step(reinterpret_cast<Bytef*>(buffer.data() + got), want);
      got += produced_;
    }
    return std::span<const std::byte>(buffer.data(), bytes);
  }

  void finish() override {
    // With the output complete, one spare byte tells a longer stream from one that just ends.
    while (!ended_) {
      Bytef spare = 0;
      step(&spare, 1);
      if (produced_) {
        fail(source_, field_,
             "the compressed data decode to more than the " + std::to_string(expected_) +
                 " bytes the header declares");
      }
    }
    if (out_done_ != expected_) {
      fail(source_, field_,
           "the compressed data decode to " + std::to_string(out_done_) +
               " bytes, the header declares " + std::to_string(expected_));
    }
    const std::uint64_t trailing = z_.avail_in + in_left_;
    if (trailing) {
      fail(source_, field_,
           std::to_string(trailing) + " bytes follow the end of the compressed stream");
    }
  }

 private:
  /// One call of inflate into out[0, room): sets produced_, ended_; throws on a corrupt stream
  /// or one that ends early.
  void step(Bytef* out, std::size_t room) {
    if (z_.avail_in == 0 && in_left_ > 0) {
      const auto piece = static_cast<std::size_t>(std::min<std::uint64_t>(in_left_, kPiece));
      const std::span<const std::byte> in = in_->next(piece, in_buffer_);
      in_left_ -= piece;
      z_.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
      z_.avail_in = static_cast<uInt>(in.size());
    }
    z_.next_out = out;
    z_.avail_out = static_cast<uInt>(room);
    const int rc = inflate(&z_, Z_NO_FLUSH);
    produced_ = room - z_.avail_out;
    out_done_ += produced_;
    if (rc == Z_STREAM_END) {
      ended_ = true;
      return;
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR)
      fail(source_, field_,
           std::string("corrupt compressed data: ") + (z_.msg ? z_.msg : "corrupt data"));
    if (rc == Z_BUF_ERROR && z_.avail_in == 0 && in_left_ == 0 && produced_ == 0) {
      fail(source_, field_,
           "the compressed data end early (" +
               std::to_string(out_done_ > expected_ ? expected_ : out_done_) + " of " +
               std::to_string(expected_) + " bytes)");
    }
  }

  std::unique_ptr<SampleSource> in_;
  std::uint64_t in_left_;  // input bytes not yet taken from in_
  std::uint64_t expected_, out_done_ = 0;
  std::size_t produced_ = 0;
  bool ended_ = false;
  std::string source_, field_;
  std::vector<std::byte> in_buffer_;
  z_stream z_{};
};

}  // namespace

std::vector<std::byte> read_file_head(const std::string& path, std::size_t max_bytes,
                                      std::uint64_t& size) {
  const Fd file(open_regular_file(path, size));
  std::vector<std::byte> head(static_cast<std::size_t>(std::min<std::uint64_t>(size, max_bytes)));
  read_exact(file.get(), head.data(), head.size(), 0, path);
  return head;
}

std::unique_ptr<SampleSource> memory_source(std::span<const std::byte> data) {
  return std::make_unique<MemorySource>(data);
}

std::unique_ptr<SampleSource> file_source(const std::string& path, std::uint64_t offset,
                                          std::uint64_t size) {
  return std::make_unique<FileSource>(path, offset, size);
}

std::unique_ptr<SampleSource> inflate_source(std::unique_ptr<SampleSource> compressed,
                                             std::uint64_t compressed_size, std::uint64_t expected,
                                             const std::string& source, const std::string& field) {
  return std::make_unique<InflateSource>(std::move(compressed), compressed_size, expected, source,
                                         field);
}

// ---- deflate --------------------------------------------------------------------------------
Deflater::Deflater(bool gzip) : state_(new z_stream{}), buffer_(std::size_t{1} << 20) {
  auto* z = static_cast<z_stream*>(state_);
  // Fixed level, window and memory level: the same image gives the same bytes (with one zlib).
  if (deflateInit2(z, 6, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    delete z;
    throw Error("cannot start zlib");
  }
}

Deflater::~Deflater() {
  auto* z = static_cast<z_stream*>(state_);
  deflateEnd(z);
  delete z;
}

void Deflater::add(std::span<const std::byte> raw, bool last,
                   const std::function<void(std::span<const std::byte>)>& out) {
  auto* z = static_cast<z_stream*>(state_);
  constexpr std::size_t kStep = std::size_t{1} << 24;  // avail_in is 32 bits
  std::size_t in_done = 0;
  do {
    const std::size_t in_now = std::min(kStep, raw.size() - in_done);
    z->next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(raw.data() + in_done));
    z->avail_in = static_cast<uInt>(in_now);
    const bool finish = last && in_done + in_now == raw.size();
    int rc = Z_OK;
    do {
      z->next_out = reinterpret_cast<Bytef*>(buffer_.data());
      z->avail_out = static_cast<uInt>(buffer_.size());
      rc = deflate(z, finish ? Z_FINISH : Z_NO_FLUSH);
      if (rc == Z_STREAM_ERROR) throw Error("zlib: deflate failed");
      const std::size_t made = buffer_.size() - z->avail_out;
      if (made) out(std::span<const std::byte>(buffer_.data(), made));
    } while (z->avail_out == 0 || (finish && rc != Z_STREAM_END));
    in_done += in_now - z->avail_in;
  } while (in_done < raw.size());
}

std::vector<std::byte> deflate_bytes(std::span<const std::byte> raw, bool gzip) {
  std::vector<std::byte> out;
  Deflater d(gzip);
  d.add(raw, true, [&](std::span<const std::byte> piece) {
    out.insert(out.end(), piece.begin(), piece.end());
  });
  return out;
}

// ---- text -----------------------------------------------------------------------------------
bool parse_double(std::string_view text, double& out) noexcept {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

bool parse_int(std::string_view text, std::int64_t& out) noexcept {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::size_t k = 0;
  while (k < text.size()) {
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    std::size_t e = k;
    while (e < text.size() && text[e] != ' ' && text[e] != '\t') ++e;
    if (e > k) words.emplace_back(text.substr(k, e - k));
    k = e;
  }
  return words;
}

std::string trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t' || text.front() == '\r'))
    text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  return std::string(text);
}

}  // namespace io_detail
}  // namespace cedar
