#pragma once
// src/operations: what the operations share (internal) — the cell-wise combination of images on
// one frame, tile by tile in parallel (uniform tiles and chunks combine at once), the statistics
// every operation reports, and the per-kind rules of CSG (docs/operations.md "CSG").

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "cedar/image.hpp"
#include "cedar/operations.hpp"
#include "core/index.hpp"
#include "core/instantiate.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/window.hpp"

namespace cedar::detail {

/// The in-grid mask of tile t of chunk c (Grid::in_grid_mask), computed only for a tile that
/// reaches beyond the grid: a whole tile's mask is all ones.
template <int n>
void tile_mask(const Grid<n>& grid, const Index<n>& c, int t, const Index<n>& tile,
               std::span<std::uint8_t> mask) {
  bool partial = false;
  for (int i = 0; i < n; ++i)
    partial = partial || (tile[i] + 1) * Grid<n>::kTileSide > grid.size()[i];
  if (partial) {
    grid.in_grid_mask(c, t, mask);
  } else {
    std::fill(mask.begin(), mask.end(), std::uint8_t{1});
  }
}

/// What a uniform value v of one input decides about f, over every value y the other input's
/// grid can hold: f(v, y) the same for all y (constant: the result is uniform without reading the
/// other input), or f(v, y) = y for all y (identity: the result is the other input's cells). For
/// union = min on a CDR, v = −m is constant and v = +m the identity, so a band tile of one input
/// that lies in the other's saturated region costs one tile copy, not a combination. Decided by
/// trying every y (proof by exhaustion), hence only for grids of 1- and 2-byte values; cached per
/// value (the answer is a pure function of v, so racing threads store the same one).
template <class F>
class UniformDecides {
 public:
  enum : std::int8_t { unknown = 0, nothing = 1, constant = 2, identity = 3 };

  /// f_(v, y) when `first` (v from the first input), else f_(y, v); other_bytes: the other
  /// input's value width.
  UniformDecides(F& f, bool first, int other_bytes)
      : f_(f),
        first_(first),
        lo_(other_bytes <= 2 ? -(std::int32_t{1} << (8 * other_bytes - 1)) : 0),
        hi_(other_bytes <= 2 ? (std::int32_t{1} << (8 * other_bytes - 1)) - 1 : -1),
        table_(static_cast<std::size_t>(hi_ - lo_ + 1)) {}

  std::int8_t operator()(std::int32_t v) {
    if (v < lo_ || v > hi_) return nothing;  // also: wide grids, never decided here
    std::atomic<std::int8_t>& slot = table_[static_cast<std::size_t>(v - lo_)];
    std::int8_t d = slot.load(std::memory_order_relaxed);
    if (d == unknown) {
      d = classify(v);
      slot.store(d, std::memory_order_relaxed);
    }
    return d;
  }
  std::int32_t apply(std::int32_t v, std::int32_t y) const { return first_ ? f_(v, y) : f_(y, v); }

 private:
  std::int8_t classify(std::int32_t v) const {
    const std::int32_t c = apply(v, lo_);
    bool same = true, copy = true;
    for (std::int32_t y = lo_; y <= hi_ && (same || copy); ++y) {
      const std::int32_t r = apply(v, y);
      same = same && r == c;
      copy = copy && r == y;
    }
    return same ? constant : copy ? identity : nothing;
  }
  F& f_;
  bool first_;
  std::int32_t lo_, hi_;
  std::vector<std::atomic<std::int8_t>> table_;
};

/// One value of a tile in the stored form of width sizeof(T).
template <class T>
std::int32_t load_stored(const std::byte* at, int j) noexcept {
  T v;
  std::memcpy(&v, at + static_cast<std::size_t>(j) * sizeof(T), sizeof(T));
  return static_cast<std::int32_t>(v);
}
template <class T>
void store_stored(std::byte* at, int j, std::int32_t value) noexcept {
  const T v = static_cast<T>(value);
  std::memcpy(at + static_cast<std::size_t>(j) * sizeof(T), &v, sizeof(T));
}

/// f over two tiles in the stored form of width sizeof(T) (Grid::stored_tile), written to `out`
/// in that form; a null tile is uniform with value vx (vy). `out` overlaps neither input (a new
/// chunk's storage), which lets the compiler vectorise the loops.
template <class T, int cells, class F>
void combine_stored(F& f, const std::byte* __restrict x, std::int32_t vx,
                    const std::byte* __restrict y, std::int32_t vy, std::byte* __restrict out) {
  if (x && y) {
    for (int j = 0; j < cells; ++j)
      store_stored<T>(out, j, f(load_stored<T>(x, j), load_stored<T>(y, j)));
  } else if (x) {
    for (int j = 0; j < cells; ++j) store_stored<T>(out, j, f(load_stored<T>(x, j), vy));
  } else {
    for (int j = 0; j < cells; ++j) store_stored<T>(out, j, f(vx, load_stored<T>(y, j)));
  }
}

/// The grid of f(a[p], b[p]) over a's frame (a and b share it). f is applied to the surround
/// too by the caller. Uniform chunks / tiles of both give uniform results without visiting cells;
/// so do uniform chunks / tiles of one input whose value decides f (UniformDecides: constant),
/// and those whose value makes f the identity take the other input's tile as it is stored. The
/// other tiles are combined in their stored form when the widths agree (no decoding, no
/// re-encoding: ChunkBuilder::begin_stored), else cell by cell. The bytes are those of combining
/// every cell. A first pass over a chunk's tiles counts the dense tiles it can have, so that its
/// storage is allocated once and installed without a copy.
template <int n, class F>
Grid<n> combine_grids(const ImageBase<n>& a, const ImageBase<n>& b, int value_bytes,
                      std::int32_t fill, const Exec& exec, F&& f) {
  using G = Grid<n>;
  using Builder = typename G::ChunkBuilder;
  Grid<n> out(a.frame.size, value_bytes, fill);
  const Index<n> per_axis = out.chunk_counts();
  UniformDecides<F> by_a(f, true, b.grid.value_bytes()), by_b(f, false, a.grid.value_bytes());
  const bool stored = a.grid.value_bytes() == value_bytes && b.grid.value_bytes() == value_bytes;
  // What one tile of the result is: uniform `value`, a copy of one input's stored tile, or the
  // combination of both (sa, sb: the inputs' stored tiles, null when uniform ta, tb).
  enum class Kind : std::uint8_t { uniform, copy, combine };
  struct Tile {
    Kind kind;
    std::int32_t value, ta, tb;
    const std::byte *sa, *sb;
  };
  in_arena(exec, [&] {
    parallel_chunks(out.chunk_count(), exec, [&](std::int64_t k) {
      const Index<n> c = unlinear<n>(k, per_axis);
      std::int32_t va, vb;
      const Builder* ca = a.grid.stored_chunk(c, va);
      const Builder* cb = b.grid.stored_chunk(c, vb);
      if (!ca && !cb) {
        out.set_chunk(c, out.chunk_builder(f(va, vb)));
        return;
      }
      // A chunk decided by one input's uniform value is uniform, as its tiles one by one would
      // make it — unless tiles of it lie beyond the grid and keep `fill`: those chunks go tile
      // by tile below, so the result is the same chunk either way.
      bool inside = true;
      for (int i = 0; i < n; ++i) inside = inside && (c[i] + 1) * G::kChunkSide <= a.frame.size[i];
      for (const bool first : {true, false}) {
        UniformDecides<F>& by = first ? by_a : by_b;
        const std::int32_t v = first ? va : vb;
        if ((first ? ca : cb) || by(v) != by.constant) continue;
        const std::int32_t value = by.apply(v, 0);
        if (inside || value == fill) {
          out.set_chunk(c, out.chunk_builder(value));
          return;
        }
      }
      const auto plan = [&](int t) {
        Tile p{Kind::combine, 0, va, vb, nullptr, nullptr};
        if (ca) p.sa = ca->stored_tile(t, p.ta);
        if (cb) p.sb = cb->stored_tile(t, p.tb);
        if (!p.sa && !p.sb) {
          p.kind = Kind::uniform;
          p.value = f(p.ta, p.tb);
        } else if (!p.sa || !p.sb) {
          // One input uniform: its value may decide the tile, or hand it the other's cells.
          UniformDecides<F>& by = !p.sa ? by_a : by_b;
          const std::int32_t v = !p.sa ? p.ta : p.tb;
          const std::int8_t d = by(v);
          if (d == by.constant) {
            p.kind = Kind::uniform;
            p.value = by.apply(v, 0);
          } else if (d == by.identity && stored) {
            p.kind = Kind::copy;
          }
        }
        return p;
      };
      int dense = 0;
      for_each_tile_of_chunk<n>(
          out, c, [&](int t, const Index<n>&) { dense += plan(t).kind != Kind::uniform; });
      Builder builder = out.chunk_builder(fill);
      builder.reserve_dense(dense);
      std::vector<std::int32_t> x, y;
      std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
      for_each_tile_of_chunk<n>(out, c, [&](int t, const Index<n>& tile) {
        const Tile p = plan(t);
        if (p.kind == Kind::uniform) {
          builder.set_uniform(t, p.value);
          return;
        }
        bool partial = false;
        for (int i = 0; i < n; ++i)
          partial = partial || (tile[i] + 1) * G::kTileSide > out.size()[i];
        if (partial) out.in_grid_mask(c, t, mask);
        const std::span<const std::uint8_t> in_grid =
            partial ? std::span<const std::uint8_t>(mask) : std::span<const std::uint8_t>();
        if (p.kind == Kind::copy) {
          builder.set_stored(t, p.sa ? p.sa : p.sb, in_grid);
          return;
        }
        if (stored) {
          std::byte* o = builder.begin_stored(t);
          switch (value_bytes) {
            case 1:
              combine_stored<std::int8_t, G::kTileCells>(f, p.sa, p.ta, p.sb, p.tb, o);
              break;
            case 2:
              combine_stored<std::int16_t, G::kTileCells>(f, p.sa, p.ta, p.sb, p.tb, o);
              break;
            default:
              combine_stored<std::int32_t, G::kTileCells>(f, p.sa, p.ta, p.sb, p.tb, o);
              break;
          }
          builder.end_stored(t, in_grid);
          return;
        }
        // Different widths: decode, combine cell by cell, encode.
        x.resize(static_cast<std::size_t>(G::kTileCells));
        y.resize(x.size());
        a.grid.read_tile(tile, x);
        b.grid.read_tile(tile, y);
        for (std::size_t j = 0; j < x.size(); ++j) x[j] = f(x[j], y[j]);
        if (!partial) mask.fill(1);
        builder.set_values(t, x, mask);
      });
      out.set_chunk(c, std::move(builder));
    });
  });
  return out;
}

/// The grid of f(a[p]) over a's frame.
template <int n, class F>
Grid<n> map_grid(const ImageBase<n>& a, int value_bytes, std::int32_t fill, const Exec& exec,
                 F&& f) {
  return combine_grids<n>(a, a, value_bytes, fill, exec,
                          [&](std::int32_t u, std::int32_t) { return f(u); });
}

/// The image on a larger frame of the same lattice: cell p of the result is the input's cell
/// p − shift, its surround beyond the input's domain. Exact: every centre keeps its claim (the
/// surround cells of the input claim the surround value at the same centres).
template <class Image>
Image embed_image(const Image& image, const Frame<image_dimension<Image>>& frame,
                  const Index<image_dimension<Image>>& shift, const Exec& exec) {
  constexpr int n = image_dimension<Image>;
  using G = Grid<n>;
  Image wide;
  wide.frame = frame;
  if constexpr (Image::kind == ImageKind::cdr) wide.quant = image.quant;
  wide.surround = image.surround;
  wide.grid = Grid<n>(frame.size, image.grid.value_bytes(), image.surround);
  const Index<n> per_axis = wide.grid.chunk_counts();
  in_arena(exec, [&] {
    tbb::parallel_for(
        tbb::blocked_range<std::int64_t>(0, wide.grid.chunk_count(), 1),
        [&](const tbb::blocked_range<std::int64_t>& range) {
          Window<n> w;
          std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
          for (std::int64_t k = range.begin(); k < range.end(); ++k) {
            const Index<n> c = unlinear<n>(k, per_axis);
            typename G::ChunkBuilder builder = wide.grid.chunk_builder(image.surround);
            for_each_tile_of_chunk<n>(wide.grid, c, [&](int t, const Index<n>& tile) {
              Index<n> lo, hi, extent;
              for (int i = 0; i < n; ++i) {
                lo[i] = tile[i] * G::kTileSide - shift[i];
                extent[i] = G::kTileSide;
                hi[i] = lo[i] + extent[i];
              }
              if (window_uniform<n>(image, lo, hi, image.surround)) return;
              fill_window<n>(image, lo, extent, w);  // the window's order is the tile's
              tile_mask<n>(wide.grid, c, t, tile, mask);
              builder.set_values(t, w.values, mask);
            });
            wide.grid.set_chunk(c, std::move(builder));
          }
        });
  });
  return wide;
}

/// Whether `outer` holds `inner` on the same lattice (same σ, origins a whole number of cells
/// apart, exactly); then `shift` is inner's cell 0 in outer's indices.
template <int n>
bool same_lattice_inside(const Frame<n>& inner, const Frame<n>& outer, Index<n>& shift) {
  if (inner.sigma != outer.sigma) return false;
  for (int i = 0; i < n; ++i) {
    const double k = std::nearbyint((inner.origin[i] - outer.origin[i]) / outer.sigma);
    if (!(std::abs(k) < 4503599627370496.0)) return false;
    if (outer.origin[i] + k * outer.sigma != inner.origin[i]) return false;
      // The frame's centres are o + σ(p + ½) exactly (reals); o_outer + kσ = o_inner must hold
      // exactly too: checked in binary128 where available, else refused unless both are exact.
#if CEDAR_EXACT_PRODUCT
    if (static_cast<ExactProduct>(outer.origin[i]) +
            static_cast<ExactProduct>(k) * static_cast<ExactProduct>(outer.sigma) !=
        static_cast<ExactProduct>(inner.origin[i]))
      return false;
#else
    return false;
#endif
    shift[i] = static_cast<std::int64_t>(k);
    if (shift[i] < 0 || shift[i] + inner.size[i] > outer.size[i]) return false;
  }
  return true;
}

/// OperationStats of `out` against `reference`, the reference's cell p − shift compared with the
/// output's cell p (shift: how many cells the output's frame grew by on every side). Zeros count
/// as uncertified unless `zeros_claim` (a BIR's 0 is a claim: exterior).
template <int n>
OperationStats operation_stats(const ImageBase<n>& out, const ImageBase<n>& reference,
                               std::int64_t shift, bool zeros_claim, const Exec& exec) {
  using G = Grid<n>;
  const Index<n> per_axis = out.grid.chunk_counts();
  std::vector<std::int64_t> changed(static_cast<std::size_t>(out.grid.chunk_count()), 0),
      zeros(changed.size(), 0);
  in_arena(exec, [&] {
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, out.grid.chunk_count(), 1),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        std::vector<std::int32_t> values(static_cast<std::size_t>(G::kTileCells));
                        std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
                        Window<n> w;
                        for (std::int64_t k = r.begin(); k < r.end(); ++k) {
                          const Index<n> c = unlinear<n>(k, per_axis);
                          std::int64_t ch = 0, z = 0;
                          for_each_tile_of_chunk<n>(out.grid, c, [&](int t, const Index<n>& tile) {
                            // The tile's cells inside the grid, [first, last) per axis; lo and hi:
                            // the same cells in the reference's indices.
                            Index<n> lo, hi, extent;
                            bool partial = false;
                            std::int64_t in_grid = 1;
                            for (int i = 0; i < n; ++i) {
                              const std::int64_t first = tile[i] * G::kTileSide;
                              const std::int64_t last =
                                  std::min<std::int64_t>(first + G::kTileSide, out.frame.size[i]);
                              partial = partial || last - first < G::kTileSide;
                              in_grid *= last - first;
                              lo[i] = first - shift;
                              hi[i] = last - shift;
                              extent[i] = G::kTileSide;
                            }
                            if (partial) out.grid.in_grid_mask(c, t, mask);
                            if (out.grid.tile_uniform(tile)) {
                              const std::int32_t v = out.grid.tile_value(tile);
                              if (!zeros_claim && v == 0) z += in_grid;
                              if (window_uniform<n>(reference, lo, hi, v)) return;
                              values.assign(values.size(), v);
                            } else {
                              out.grid.read_tile(tile, values);
                              if (!zeros_claim) {
                                for (std::size_t j = 0; j < values.size(); ++j)
                                  z += (!partial || mask[j]) && values[j] == 0;
                              }
                            }
                            fill_window<n>(reference, lo, extent, w);
                            for (std::size_t j = 0; j < values.size(); ++j) {
                              if (partial && !mask[j]) continue;
                              ch += w.values[j] != values[j];
                            }
                          });
                          changed[static_cast<std::size_t>(k)] = ch;
                          zeros[static_cast<std::size_t>(k)] = z;
                        }
                      });
  });
  OperationStats s;
  s.cells = out.frame.cell_count();
  for (std::size_t k = 0; k < changed.size(); ++k) {
    s.cells_changed += changed[k];
    s.cells_uncertified += zeros[k];
  }
  return s;
}

// ---- the cell-wise rules of CSG (docs/operations.md "CSG"), per image kind -----------------
// CDR and TIR: interior negative, so union = min, intersection = max, complement = −u,
// difference = max(a, −b). BIR: 1 interior, so union = OR = max, intersection = AND = min,
// complement = 1 − b, difference = min(a, 1 − b).

template <class Image>
constexpr bool is_bir = Image::kind == ImageKind::bir;

template <class Image>
std::int32_t unite_value(std::int32_t a, std::int32_t b) noexcept {
  return is_bir<Image> ? std::max(a, b) : std::min(a, b);
}
template <class Image>
std::int32_t intersect_value(std::int32_t a, std::int32_t b) noexcept {
  return is_bir<Image> ? std::min(a, b) : std::max(a, b);
}
template <class Image>
std::int32_t complement_value(std::int32_t a) noexcept {
  return is_bir<Image> ? 1 - a : -a;
}
template <class Image>
std::int32_t subtract_value(std::int32_t a, std::int32_t b) noexcept {
  return intersect_value<Image>(a, complement_value<Image>(b));
}

/// The image of rule(a[p], b[p]) cell by cell, surround included (a and b on one frame; a CDR's
/// quantisation is a's, which b shares).
template <class Image, class Rule>
Image combine_images(const Image& a, const Image& b, const Exec& exec, Rule rule) {
  constexpr int n = image_dimension<Image>;
  Image out;
  out.frame = a.frame;
  if constexpr (Image::kind == ImageKind::cdr) out.quant = a.quant;
  out.surround = rule(a.surround, b.surround);
  out.grid = combine_grids<n>(a, b, a.grid.value_bytes(), out.surround, exec, rule);
  return out;
}

/// The per-kind pair operations (src/operations/unite.cpp, intersect.cpp, subtract.cpp).
template <class Image>
Image unite_pair(const Image& a, const Image& b, const Exec& exec);
template <class Image>
Image intersect_pair(const Image& a, const Image& b, const Exec& exec);
template <class Image>
Image subtract_pair(const Image& a, const Image& b, const Exec& exec);

}  // namespace cedar::detail
