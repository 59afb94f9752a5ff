// cedar info FILE [--json] [--histogram]: what an image file holds (SPEC §9): kind, n, N, σ,
// origin, surround, γ, m, δ, b, tiles (uniform / dense), bytes in memory and on disk, and a value
// histogram. A large version-2 .cedar is described from its header alone (issue 17: an answer in
// well under a second, `bytes_read` 168) unless --histogram asks for the values.

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/native.hpp"
#include "commands.hpp"
#include "progress.hpp"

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
  int format_version = 0;        // .cedar: 1 or 2; 0: another format
  std::uint64_t bytes_read = 0;  // of the file, to answer
};

/// Payloads above this are not decoded for a histogram unless --histogram asks (about a second of
/// decoding on one core).
constexpr std::uint64_t kHistogramPayloadLimit = std::uint64_t{64} << 20;

Summary summary_of_header(const NativeInfo& h) {
  Summary s{h.kind, h.dimension, h.size,  h.sigma, h.origin,        h.surround,    h.gamma,
            h.m,    h.bits,      h.cells, h.tiles, h.uniform_tiles, h.dense_tiles, h.file_bytes};
  s.format_version = h.version;
  s.bytes_read = h.bytes_read;
  return s;
}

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

/// Prints the summary; `image` is null when only the header was read (no histogram then).
template <class Image>
void print_info(const std::string& path, const Summary& info, const Image* image, bool as_json) {
  const auto h = image ? value_histogram(image->grid) : std::map<std::int32_t, std::int64_t>{};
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
  j["bytes_in_memory"] =
      image ? nlohmann::json(image->grid.memory_bytes()) : nlohmann::json(nullptr);
  j["bytes_on_disk"] = info.file_bytes;
  j["format_version"] =
      info.format_version ? nlohmann::json(info.format_version) : nlohmann::json(nullptr);
  j["bytes_read"] = info.bytes_read;
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [v, count] : h) values[std::to_string(v)] = count;
  j["histogram"] = image ? values : nlohmann::json(nullptr);
  if (cdr) {
    std::int64_t band = 0;
    for (const auto& [v, count] : h) band += std::abs(v) < info.m ? count : 0;
    // |u| < m: the cells that carry distance
    j["band_cells"] = image ? nlohmann::json(band) : nlohmann::json(nullptr);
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
              << format_number(info.gamma * info.m) << ", " << info.bits << " bits\n";
    if (image) {
      std::cout << "band       " << j["band_cells"].get<std::int64_t>() << " cells with |u| < m\n";
    }
  }
  std::cout << "tiles      " << info.tiles << " (" << info.uniform_tiles << " uniform, "
            << info.dense_tiles << " dense)\n";
  if (info.format_version) {
    std::cout << "format     .cedar version " << info.format_version << "; " << info.bytes_read
              << " bytes read to answer\n";
  }
  if (!image) {
    std::cout << "bytes      " << info.file_bytes
              << " on disk (values not read: give --histogram to decode them)\n";
    return;
  }
  std::cout << "bytes      " << image->grid.memory_bytes() << " in memory, " << info.file_bytes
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
  auto histogram = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "Image file")->required();
  cmd->add_flag("--json", *as_json, "Print the result as one JSON object");
  cmd->add_flag("--histogram", *histogram,
                "Decode the values of a large .cedar too (histogram, band cells, memory)");
  cmd->callback([path, as_json, histogram] {
    const bool native = image_format_of(*path).value_or(ImageFormat::native) == ImageFormat::native;
    std::optional<NativeInfo> header;
    if (native) header = read_native_info(*path);
    if (header && header->version >= 2 && header->payload_bytes > kHistogramPayloadLimit &&
        !*histogram) {
      const Summary s = summary_of_header(*header);
      switch (s.kind) {  // the image type only picks the template: nothing is decoded
        case ImageKind::bir:
          return print_info<Bir<1>>(*path, s, nullptr, *as_json);
        case ImageKind::tir:
          return print_info<Tir<1>>(*path, s, nullptr, *as_json);
        case ImageKind::cdr:
          return print_info<Cdr<1>>(*path, s, nullptr, *as_json);
      }
    }
    ProgressBar bar("cedar info " + *path);  // on a terminal only
    Exec exec;
    exec.progress = [&bar](double f) { bar.update(f); };
    const AnyImage image = native ? read_native(*path, exec) : read_image(*path);
    bar.finish();
    const std::uint64_t bytes = std::filesystem::file_size(*path);
    std::visit(
        [&](const auto& im) {
          Summary s = summary_of(im, bytes);
          if (header) {
            s.format_version = header->version;
            s.bits = header->bits;
          }
          s.bytes_read = bytes;
          print_info(*path, s, &im, *as_json);
        },
        image);
  });
}

}  // namespace cedar::cli
