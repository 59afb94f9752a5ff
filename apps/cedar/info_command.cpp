// cedar info FILE [--json]: what an image file holds (SPEC §9): kind, n, N, σ, origin, surround,
// γ, m, δ, b, tiles (uniform / dense), bytes in memory and on disk, and a value histogram.

#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/io/native.hpp"
#include "commands.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

template <class Image>
void print_info(const std::string& path, const NativeInfo& info, const Image& image, bool as_json) {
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
  auto* cmd = app.add_subcommand("info", "Describe an image file (.cedar)");
  auto path = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "Image file")->required();
  cmd->add_flag("--json", *as_json, "Print the result as one JSON object");
  cmd->callback([path, as_json] {
    const NativeInfo info = read_native_info(*path);
    const AnyImage image = read_native(*path);
    std::visit([&](const auto& im) { print_info(*path, info, im, *as_json); }, image);
  });
}

}  // namespace cedar::cli
