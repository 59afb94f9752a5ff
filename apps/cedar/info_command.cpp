// cedar info FILE [--json]: what an image file holds (SPEC §9): kind, n, N, σ, origin, surround,
// γ, m, δ, b, tiles (uniform / dense), bytes in memory and on disk, and a value histogram.

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/io/image_io.hpp"
#include "commands.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

/// What `info` prints of an image, whatever file it came from.
struct Summary {
  ImageKind kind;
  int dimension;
  std::vector<std::int64_t> size;
  double sigma;
  std::vector<double> origin;
  std::int32_t surround;
  double gamma = 0;
  std::int32_t m = 0;
  int bits;
  std::int64_t cells, tiles, uniform_tiles, dense_tiles;
  std::uint64_t file_bytes;
};

template <class Image>
Summary summary_of(const Image& image, std::uint64_t file_bytes) {
  constexpr int n = image_dimension<Image>;
  Summary s{Image::kind,
            n,
            {},
            image.frame.sigma,
            {},
            image.surround,
            0,
            0,
            Image::kind == ImageKind::bir ? 1 : 2,
            image.frame.cell_count(),
            image.grid.tile_count(),
            image.grid.uniform_tiles(),
            image.grid.dense_tiles(),
            file_bytes};
  for (int i = 0; i < n; ++i) {
    s.size.push_back(image.frame.size[i]);
    s.origin.push_back(image.frame.origin[i]);
  }
  if constexpr (Image::kind == ImageKind::cdr) {
    s.gamma = image.quant.gamma;
    s.m = image.quant.m;
    s.bits = image.quant.bits;
  }
  return s;
}

template <class Image>
void print_info(const std::string& path, const Summary& info, const Image& image, bool as_json) {
  const auto h = value_histogram(image.grid);
  const bool cdr = info.kind == ImageKind::cdr;
  nlohmann::json j;
  j["file"] = path;
  j["kind"] = image_kind_name(info.kind);
  j["n"] = info.dimension;
  j["size"] = info.size;
  j["sigma"] = info.sigma;
  j["origin"] = info.origin;
  j["surround"] = info.surround;
  j["gamma"] = cdr ? nlohmann::json(info.gamma) : nlohmann::json(nullptr);
  j["m"] = cdr ? nlohmann::json(info.m) : nlohmann::json(nullptr);
  j["delta"] = cdr ? nlohmann::json(info.gamma * info.m) : nlohmann::json(nullptr);
  j["bits"] = info.bits;
  j["cells"] = info.cells;
  j["tiles"] = {
      {"total", info.tiles}, {"uniform", info.uniform_tiles}, {"dense", info.dense_tiles}};
  j["bytes_in_memory"] = image.grid.memory_bytes();
  j["bytes_on_disk"] = info.file_bytes;
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [v, count] : h) values[std::to_string(v)] = count;
  j["histogram"] = values;
  if (cdr) {
    std::int64_t band = 0;
    for (const auto& [v, count] : h) band += std::abs(v) < info.m ? count : 0;
    j["band_cells"] = band;  // |u| < m: the cells that carry distance
  }
  if (as_json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << "file       " << path << "\n"
            << "kind       " << image_kind_name(info.kind) << ", " << info.dimension << "-D\n";
  std::string size, origin;
  for (int i = 0; i < info.dimension; ++i) {
    size += (i ? " x " : "") + std::to_string(info.size[static_cast<std::size_t>(i)]);
    origin += (i ? ", " : "") + format_number(info.origin[static_cast<std::size_t>(i)]);
  }
  std::cout << "size       " << size << " cells (" << info.cells << ")\n"
            << "sigma      " << format_number(info.sigma) << "\n"
            << "origin     (" << origin << ")\n"
            << "surround   " << info.surround << "\n";
  if (cdr) {
    std::cout << "quant      gamma " << format_number(info.gamma) << ", m " << info.m << ", delta "
              << format_number(info.gamma * info.m) << ", " << info.bits << " bits\n"
              << "band       " << j["band_cells"].get<std::int64_t>() << " cells with |u| < m\n";
  }
  std::cout << "tiles      " << info.tiles << " (" << info.uniform_tiles << " uniform, "
            << info.dense_tiles << " dense)\n"
            << "bytes      " << image.grid.memory_bytes() << " in memory, " << info.file_bytes
            << " on disk\n"
            << "values    ";
  // The extremes and the most frequent values.
  std::multimap<std::int64_t, std::int32_t, std::greater<>> by_count;
  for (const auto& [v, count] : h) by_count.emplace(count, v);
  int shown = 0;
  for (const auto& [count, v] : by_count) {
    if (shown++ == 6) {
      std::cout << " ... (" << h.size() << " distinct values, from " << h.begin()->first << " to "
                << h.rbegin()->first << ")";
      break;
    }
    std::cout << " " << v << ": " << count;
  }
  std::cout << "\n";
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("info", "Describe an image file (.cedar, .nrrd, .mha, .mhd, .vdb)");
  auto path = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "Image file")->required();
  cmd->add_flag("--json", *as_json, "Print the result as one JSON object");
  cmd->callback([path, as_json] {
    const AnyImage image = read_image(*path);
    const std::uint64_t bytes = std::filesystem::file_size(*path);
    std::visit([&](const auto& im) { print_info(*path, summary_of(im, bytes), im, *as_json); },
               image);
  });
}

}  // namespace cedar::cli
