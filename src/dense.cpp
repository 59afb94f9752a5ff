// Images to and from dense arrays of cell values, axis 0 fastest (include/cedar/dense.hpp), chunk
// by chunk in parallel: each chunk reads or writes only its own cells, so the result is the same
// for any thread count. The grid built is canonical (a tile whose cells are equal is stored
// uniform, a chunk of equal uniform tiles as one value), so an image that goes out to an array
// and back writes the same bytes.

#include <string>

#include "cedar/dense.hpp"
#include "core/errors.hpp"
#include "core/index.hpp"
#include "core/instantiate.hpp"
#include "core/parallel.hpp"
#include "core/value_range.hpp"
#include "core/window.hpp"

namespace cedar {

namespace {

template <int n, class Image>
AnyImage make_image(const Frame<n>& frame, std::int32_t surround, Grid<n>&& grid) {
  Image image;
  image.frame = frame;
  image.surround = surround;
  image.grid = std::move(grid);
  return AnyImage(std::move(image));
}

}  // namespace

template <int n>
void dense_values(const ImageBase<n>& image, std::span<std::int32_t> out, const Exec& exec) {
  using G = Grid<n>;
  const Grid<n>& grid = image.grid;
  const Index<n> size = grid.size();
  if (out.size() != static_cast<std::size_t>(image.frame.cell_count()) ||
      size != image.frame.size) {
    throw Error("dense_values: the output holds " + std::to_string(out.size()) +
                " values, the image " + std::to_string(image.frame.cell_count()) + " cells");
  }
  detail::parallel_chunks_in_arena(grid.chunk_count(), exec, [&](std::int64_t chunk) {
    std::vector<std::int32_t> tile(static_cast<std::size_t>(G::kTileCells));
    const Index<n> c = detail::unlinear<n>(chunk, grid.chunk_counts());
    detail::for_each_tile_of_chunk<n>(grid, c, [&](int, const Index<n>& t) {
      grid.read_tile(t, tile);
      for (int k = 0; k < G::kTileCells; ++k) {
        const Index<n> p = detail::tile_cell<n>(t, k);
        bool inside = true;
        for (int i = 0; i < n; ++i) inside = inside && p[i] < size[i];
        if (inside) out[static_cast<std::size_t>(detail::linear<n>(p, size))] = tile[k];
      }
    });
  });
}

template <int n>
std::vector<std::int32_t> dense_values(const ImageBase<n>& image, const Exec& exec) {
  std::vector<std::int32_t> out(static_cast<std::size_t>(image.frame.cell_count()));
  dense_values<n>(image, out, exec);
  return out;
}

template <int n>
AnyImage image_from_dense(ImageKind kind, const Frame<n>& frame, std::int32_t surround,
                          const std::optional<Quant>& quant, std::span<const std::int32_t> values,
                          const std::string& source, const Exec& exec) {
  using G = Grid<n>;
  const Frame<n> checked = Frame<n>::make(frame.sigma, frame.origin, frame.size);
  if (kind == ImageKind::cdr && !quant) detail::fail(source, "gamma, m", "a cdr needs both");
  if (kind != ImageKind::cdr && quant) {
    detail::fail(source, "gamma, m", std::string("a ") + image_kind_name(kind) + " has neither");
  }
  if (quant) (void)Quant::make(quant->gamma, quant->m, quant->bits);
  const std::int32_t m = quant ? quant->m : 1;
  const detail::ValueRange range = detail::range_of(kind, m);
  const bool surround_ok = kind == ImageKind::cdr   ? surround == m || surround == -m
                           : kind == ImageKind::tir ? surround == -1 || surround == 1
                                                    : surround == 0 || surround == 1;
  if (!surround_ok) {
    detail::fail(source, "surround",
                 std::string("must be ") +
                     (kind == ImageKind::cdr ? "-m or +m for a cdr (" + std::to_string(-m) +
                                                   " or " + std::to_string(m) + ")"
                      : kind == ImageKind::tir ? std::string("-1 or +1 for a tir")
                                               : std::string("0 or 1 for a bir")) +
                     ", got " + std::to_string(surround));
  }
  if (values.size() != static_cast<std::size_t>(checked.cell_count())) {
    detail::fail(source, "values",
                 std::to_string(values.size()) + " values for " +
                     std::to_string(checked.cell_count()) + " cells " +
                     detail::index_text<n>(checked.size));
  }
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (values[k] < range.lo || values[k] > range.hi) {
      const Index<n> p = detail::unlinear<n>(static_cast<std::int64_t>(k), checked.size);
      detail::fail(source, "values",
                   "cell " + detail::index_text<n>(p) + " holds " + std::to_string(values[k]) +
                       ", outside the " + image_kind_name(kind) + " range " + range.text());
    }
  }
  Grid<n> grid(checked.size, G::width_for(range.hi), surround);
  detail::parallel_chunks_in_arena(grid.chunk_count(), exec, [&](std::int64_t chunk) {
    std::vector<std::int32_t> tile(static_cast<std::size_t>(G::kTileCells));
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(G::kTileCells));
    const Index<n> c = detail::unlinear<n>(chunk, grid.chunk_counts());
    typename G::ChunkBuilder builder = grid.chunk_builder(surround);
    detail::for_each_tile_of_chunk<n>(grid, c, [&](int entry, const Index<n>& t) {
      grid.in_grid_mask(c, entry, mask);
      for (int k = 0; k < G::kTileCells; ++k) {
        tile[k] = mask[k] ? values[static_cast<std::size_t>(
                                detail::linear<n>(detail::tile_cell<n>(t, k), checked.size))]
                          : 0;
      }
      builder.set_values(entry, tile, mask);
    });
    grid.set_chunk(c, std::move(builder));
  });
  switch (kind) {
    case ImageKind::bir:
      return make_image<n, Bir<n>>(checked, surround, std::move(grid));
    case ImageKind::tir:
      return make_image<n, Tir<n>>(checked, surround, std::move(grid));
    case ImageKind::cdr:
      break;
  }
  AnyImage image = make_image<n, Cdr<n>>(checked, surround, std::move(grid));
  std::get<Cdr<n>>(image).quant = *quant;
  return image;
}

#define CEDAR_INSTANTIATE_DENSE(n)                                                          \
  template void dense_values<n>(const ImageBase<n>&, std::span<std::int32_t>, const Exec&); \
  template std::vector<std::int32_t> dense_values<n>(const ImageBase<n>&, const Exec&);     \
  template AnyImage image_from_dense<n>(                                                    \
      ImageKind, const Frame<n>&, std::int32_t, const std::optional<Quant>&,                \
      std::span<const std::int32_t>, const std::string&, const Exec&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE_DENSE)
#undef CEDAR_INSTANTIATE_DENSE

}  // namespace cedar
