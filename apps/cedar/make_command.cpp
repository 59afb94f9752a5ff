// cedar make SCENE -o OUT [--kind cdr|tir|bir] (--res R | --sigma S) [--delta D | --delta-cells C]
//            [--bits B] [--threads T]
// SPEC §4: rasterises a scene into a native image file (SPEC §9).

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "cedar/scene.hpp"
#include "commands.hpp"
#include "progress.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct MakeArgs {
  std::string scene, output, kind = "cdr";
  double res = 0, sigma = 0, delta = 0, delta_cells = 0;
  int bits = 8, threads = 0;
  bool bits_given = false;
};

template <int n>
Frame<n> frame_for(const Scene<n>& scene, double sigma, double pad) {
  if (scene.domain) return frame_covering<n>(*scene.domain, sigma);
  if (scene.shape.bounds().kind == Bounds<n>::Kind::unbounded &&
      complement<n>(scene.shape).bounds().kind != Bounds<n>::Kind::unbounded) {
    return frame_around<n>(complement<n>(scene.shape), sigma, pad);  // a hole in all of space
  }
  return frame_around<n>(scene.shape, sigma, pad);
}

template <int n>
std::string size_text(const Frame<n>& f) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? " x " : "") + std::to_string(f.size[i]);
  return s;
}

std::string megabytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g MB", bytes / 1e6);
  return buf;
}

template <int n>
void make(const Scene<n>& scene, const MakeArgs& a) {
  const double sigma = a.sigma > 0 ? a.sigma : 1.0 / a.res;
  const double delta = a.delta > 0         ? a.delta
                       : a.delta_cells > 0 ? a.delta_cells * sigma
                                           : 2 * sigma;
  const Frame<n> frame = frame_for<n>(scene, sigma, delta + 2 * sigma);
  ProgressBar bar("cedar make " + a.output);
  ConvertOptions options;
  options.threads = a.threads;
  options.progress = [&bar](double f) { bar.update(f); };
  ConvertStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t memory = 0;
  std::int64_t dense = 0;
  std::string what;
  if (a.kind == "cdr") {
    const Quant q = Quant::from_delta(delta, a.bits);
    const Cdr<n> image = to_cdr<n>(scene.shape, frame, q, options, &stats);
    bar.finish();
    write_native(a.output, image);
    memory = image.grid.memory_bytes();
    dense = image.grid.dense_tiles();
    what = "cdr, delta " + format_number(q.delta()) + " (gamma " + format_number(q.gamma) + ", m " +
           std::to_string(q.m) + ", " + std::to_string(q.bits) + " bits)";
  } else if (a.kind == "tir") {
    const Tir<n> image = to_tir<n>(scene.shape, frame, options, &stats);
    bar.finish();
    write_native(a.output, image);
    memory = image.grid.memory_bytes();
    dense = image.grid.dense_tiles();
    what = "tir";
  } else {
    const Bir<n> image = to_bir<n>(scene.shape, frame, options, &stats);
    bar.finish();
    write_native(a.output, image);
    memory = image.grid.memory_bytes();
    dense = image.grid.dense_tiles();
    what = "bir";
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const NativeInfo info = read_native_info(a.output);
  std::cout << "wrote " << a.output << ": " << what << ", " << n << "-D, " << size_text<n>(frame)
            << " cells, sigma " << format_number(sigma) << "\n"
            << "  " << dense << " dense tiles, " << megabytes(static_cast<double>(memory))
            << " in memory, " << megabytes(static_cast<double>(info.file_bytes)) << " on disk; "
            << stats.cell_evaluations << " cells and " << stats.block_evaluations
            << " blocks evaluated in " << format_number(std::round(seconds * 1000) / 1000)
            << " s\n";
}

}  // namespace

void add_make_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("make", "Rasterise a scene into a CDR, TIR or BIR image file (.cedar)");
  auto a = std::make_shared<MakeArgs>();
  cmd->add_option("SCENE", a->scene, "Scene file (JSON, see docs/scene.md)")->required();
  cmd->add_option("-o,--output", a->output, "Output image file (.cedar)")->required();
  cmd->add_option("--kind", a->kind, "Image kind")
      ->check(CLI::IsMember({"cdr", "tir", "bir"}))
      ->capture_default_str();
  auto* res = cmd->add_option("--res", a->res, "Resolution: cells per unit of length (1/sigma)")
                  ->check(CLI::PositiveNumber);
  auto* sigma = cmd->add_option("--sigma", a->sigma, "Cell size sigma, in world units")
                    ->check(CLI::PositiveNumber);
  res->excludes(sigma);
  auto* delta = cmd->add_option("--delta", a->delta,
                                "CDR clip distance delta, in world units (default 2 sigma)")
                    ->check(CLI::PositiveNumber);
  auto* cells =
      cmd->add_option("--delta-cells", a->delta_cells, "CDR clip distance delta, in cells")
          ->check(CLI::PositiveNumber);
  delta->excludes(cells);
  cmd->add_option("--bits", a->bits, "CDR bits per value b (m = 2^(b-1) - 1)")
      ->check(CLI::Range(2, 32))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([a, cmd] {
    if (a->res <= 0 && a->sigma <= 0) throw CLI::RequiredError("--res or --sigma");
    if (a->kind != "cdr" &&
        (cmd->count("--bits") || cmd->count("--delta") || cmd->count("--delta-cells"))) {
      throw CLI::ValidationError("--bits, --delta and --delta-cells apply to --kind cdr only");
    }
    const AnyScene scene = load_scene(a->scene);
    std::visit([&](const auto& s) { make(s, *a); }, scene);
  });
}

}  // namespace cedar::cli
