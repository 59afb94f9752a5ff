// cedar dump FILE --json [--region LO,HI]: an image as one JSON object {kind, n, size, sigma,
// origin, surround, gamma, m, values, bytes_read, region?}, values the flat array of cell values,
// axis 0 varying fastest (for debugging and interop with small images; refuses images over 10⁷
// cells). --region dumps the cells LO ≤ p < HI only, reading only the chunks they touch from a
// version-2 .cedar (issue 17).

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/native.hpp"
#include "commands.hpp"

namespace cedar::cli {
namespace {

constexpr std::int64_t kDumpLimit = 10'000'000;

template <class Image>
void dump(const std::string& path, const Image& image, std::uint64_t bytes_read,
          const std::vector<std::int64_t>& region) {
  constexpr int n = decltype(image.frame.size)::size();
  const std::int64_t cells = image.frame.cell_count();
  if (cells > kDumpLimit) {
    throw Error(path + ": " + std::to_string(cells) + " cells; cedar dump refuses images over " +
                std::to_string(kDumpLimit) + " cells (use cedar info, or convert to .nrrd)");
  }
  nlohmann::json j;
  j["kind"] = image_kind_name(Image::kind);
  j["n"] = n;
  j["size"] = std::vector<std::int64_t>(image.frame.size.c.begin(), image.frame.size.c.end());
  j["sigma"] = image.frame.sigma;
  j["origin"] = std::vector<double>(image.frame.origin.c.begin(), image.frame.origin.c.end());
  j["surround"] = image.surround;
  if constexpr (Image::kind == ImageKind::cdr) {
    j["gamma"] = image.quant.gamma;
    j["m"] = image.quant.m;
  } else {
    j["gamma"] = nullptr;
    j["m"] = nullptr;
  }
  std::vector<std::int32_t> values;
  values.reserve(static_cast<std::size_t>(cells));
  Index<n> p{};
  for (std::int64_t k = 0; k < cells; ++k) {
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      p[i] = rest % image.frame.size[i];
      rest /= image.frame.size[i];
    }
    values.push_back(image.grid.get(p));
  }
  j["values"] = std::move(values);
  j["bytes_read"] = bytes_read;
  if (!region.empty()) {
    const auto half = static_cast<std::ptrdiff_t>(region.size() / 2);
    j["region"] = {{"lo", std::vector<std::int64_t>(region.begin(), region.begin() + half)},
                   {"hi", std::vector<std::int64_t>(region.begin() + half, region.end())}};
  }
  std::cout << j.dump() << "\n";
}

}  // namespace

void add_dump_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "dump", "Print an image's cell values as JSON (images of at most 10^7 cells)");
  auto path = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  auto region = std::make_shared<std::vector<std::int64_t>>();
  cmd->add_option("FILE", *path, "Image file")->required();
  cmd->add_option("--region", *region,
                  "Only the cells LO <= p < HI: x0,y0,...,x1,y1,... (2n cell indices; cells beyond "
                  "the domain hold the surround)")
      ->delimiter(',');
  cmd->add_flag("--json", *as_json, "Print one JSON object (the only output format)")->required();
  // The flag's storage must outlive parsing: the callback owns it (it is the only format).
  cmd->callback([path, as_json, region] {
    (void)as_json;
    // A native file's size is checked from its header, before anything is decoded.
    const bool native = image_format_of(*path).value_or(ImageFormat::native) == ImageFormat::native;
    const std::int64_t claimed = native ? read_native_info(*path).cells : 0;
    const auto refuse_large = [&](std::int64_t cells) {
      if (cells > kDumpLimit) {
        // kDumpLimit + 1 stands for "more" (a region's count is capped before it overflows).
        const std::string count = cells == kDumpLimit + 1
                                      ? "more than " + std::to_string(kDumpLimit)
                                      : std::to_string(cells);
        throw Error(*path + ": " + count + " cells; cedar dump refuses images over " +
                    std::to_string(kDumpLimit) + " cells (use cedar info)");
      }
    };
    if (!region->empty()) {
      if (!native) throw Error(*path + ": --region reads .cedar files only");
      const NativeInfo h = read_native_info(*path);
      if (region->size() != 2 * static_cast<std::size_t>(h.dimension)) {
        throw CLI::ValidationError("--region: needs " + std::to_string(2 * h.dimension) +
                                   " numbers (lo and hi of each axis) for a " +
                                   std::to_string(h.dimension) + "-D image, got " +
                                   std::to_string(region->size()));
      }
      const auto half = static_cast<std::ptrdiff_t>(region->size() / 2);
      CellBox box{std::vector<std::int64_t>(region->begin(), region->begin() + half),
                  std::vector<std::int64_t>(region->begin() + half, region->end())};
      std::int64_t cells = 1;
      for (std::size_t i = 0; i < box.lo.size(); ++i) {
        if (box.hi[i] <= box.lo[i]) break;  // read_region names the empty axis
        // In double: hi - lo of int64 extremes overflowed (undefined behaviour).
        const double extent = static_cast<double>(box.hi[i]) - static_cast<double>(box.lo[i]);
        cells = extent > static_cast<double>(kDumpLimit)
                    ? kDumpLimit + 1
                    : std::min(cells * static_cast<std::int64_t>(extent), kDumpLimit + 1);
      }
      refuse_large(cells);
      const RegionRead r = read_region(*path, box);
      std::visit([&](const auto& im) { dump(*path, im, r.bytes_read, *region); }, r.image);
      return;
    }
    refuse_large(claimed);
    const AnyImage image = read_image(*path);
    refuse_large(std::visit([](const auto& im) { return im.frame.cell_count(); }, image));
    std::error_code ec;
    const std::uint64_t bytes = std::filesystem::file_size(*path, ec);
    std::visit([&](const auto& im) { dump(*path, im, ec ? 0 : bytes, {}); }, image);
  });
}

}  // namespace cedar::cli
