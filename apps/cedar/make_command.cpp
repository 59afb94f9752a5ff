// cedar make SCENE -o OUT [--kind cdr|tir|bir] (--res R | --sigma S) [--delta D | --delta-cells C]
//            [--bits B] [--threads T]
// SPEC §4: rasterises a scene into an image file, format by extension (SPEC §9).

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/scene.hpp"
#include "commands.hpp"
#include "make_hook.hpp"
#include "make_mesh.hpp"
#include "output.hpp"
#include "progress.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct MakeArgs {
  std::string scene, output, kind = "cdr";
  double res = 0, sigma = 0, delta = 0, delta_cells = 0;
  int bits = 8, threads = 0;
  bool bits_given = false, json = false;
  double thicken = 0;          // meshes only (make_mesh.cpp)
  std::vector<double> domain;  // meshes only
};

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

template <int n, class Image>
void report(const MakeArgs& a, const Image& image, const ConvertStats& stats, double seconds,
            const std::string& what) {
  std::error_code ec;  // a FIFO or a device has no size (issue 11, bug 4)
  const std::uint64_t file_bytes =
      std::filesystem::is_regular_file(a.output, ec) ? std::filesystem::file_size(a.output, ec) : 0;
  if (a.json) {
    nlohmann::json j = {{"output", a.output},
                        {"kind", image_kind_name(Image::kind)},
                        {"dimension", n},
                        {"size", as_list(image.frame.size)},
                        {"sigma", image.frame.sigma},
                        {"origin", as_list(image.frame.origin)},
                        {"dense_tiles", image.grid.dense_tiles()},
                        {"bytes_in_memory", image.grid.memory_bytes()},
                        {"bytes_on_disk", file_bytes},
                        {"cell_evaluations", stats.cell_evaluations},
                        {"block_evaluations", stats.block_evaluations},
                        {"seconds", seconds}};
    if constexpr (Image::kind == ImageKind::cdr) {
      j["delta"] = image.quant.delta();
      j["gamma"] = image.quant.gamma;
      j["m"] = image.quant.m;
      j["bits"] = image.quant.bits;
    }
    summary_stream(a.output) << j.dump(2) << "\n";
    return;
  }
  summary_stream(a.output) << "wrote " << a.output << ": " << what << ", " << n << "-D, "
                           << size_text<n>(image.frame) << " cells, sigma "
                           << format_number(image.frame.sigma) << "\n"
                           << "  " << image.grid.dense_tiles() << " dense tiles, "
                           << megabytes(static_cast<double>(image.grid.memory_bytes()))
                           << " in memory, " << megabytes(static_cast<double>(file_bytes))
                           << " on disk; " << stats.cell_evaluations << " cells and "
                           << stats.block_evaluations << " blocks evaluated in "
                           << format_number(std::round(seconds * 1000) / 1000) << " s\n";
}

template <int n>
void make(const Scene<n>& scene, const MakeArgs& a) {
  const double sigma = a.sigma > 0 ? a.sigma : 1.0 / a.res;
  const double delta = a.delta > 0         ? a.delta
                       : a.delta_cells > 0 ? a.delta_cells * sigma
                                           : default_delta(a.output, sigma);
  const Frame<n> frame = frame_for<n>(scene, sigma, delta);
  ProgressBar bar("cedar make " + a.output);
  ConvertOptions options;
  options.exec.threads = threads_option(a.threads);
  options.exec.progress = [&bar](double f) { bar.update(f); };
  const auto t0 = std::chrono::steady_clock::now();
  const auto finish = [&](const auto& result, const std::string& what) {
    bar.finish();
    if (!result) return;  // cedar-mpi: another rank writes the image (make_hook.hpp)
    const auto& made = *result;
    write_image(a.output, made.image);
    warn_about_output(a.output, made.image);
    if constexpr (std::decay_t<decltype(made.image)>::kind == ImageKind::cdr) {
      // SPEC §7 saturation note, as `cedar mesh` warns (issue 11).
      bool thin = made.image.quant.delta() < sigma * std::sqrt(static_cast<double>(n));
      if constexpr (n == 2 || n == 3) thin = thin_band<n>(made.image);  // mesh's own test
      if (thin) {
        std::cerr << "cedar: warning: " << a.output << ": delta "
                  << format_number(made.image.quant.delta()) << " < sigma*sqrt(" << n
                  << ") = " << format_number(sigma * std::sqrt(static_cast<double>(n)))
                  << ": the image will not mesh watertight (saturated cells may hide boundary "
                     "crossings, SPEC §7); give --delta-cells 2 or more to mesh it\n";
      }
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    report<n>(a, made.image, made.stats, seconds, what);
  };
  if (a.kind == "cdr") {
    const Quant q = Quant::from_delta(delta, a.bits);
    finish(convert_for_make<Cdr<n>>(scene.shape, frame, q, options),
           "cdr, delta " + format_number(q.delta()) + " (gamma " + format_number(q.gamma) + ", m " +
               std::to_string(q.m) + ", " + std::to_string(q.bits) + " bits)");
  } else if (a.kind == "tir") {
    finish(convert_for_make<Tir<n>>(scene.shape, frame, Quant{}, options), "tir");
  } else {
    finish(convert_for_make<Bir<n>>(scene.shape, frame, Quant{}, options), "bir");
  }
}

}  // namespace

void add_make_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("make", "Rasterise a scene into a CDR, TIR or BIR image file");
  auto a = std::make_shared<MakeArgs>();
  cmd->add_option("SCENE", a->scene,
                  "Scene file (JSON, see docs/scene.md), or a mesh (.stl .obj .ply .3mf, "
                  "docs/mesh_import.md)")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Output image file, format by extension (.cedar, .nrrd, .mha, .mhd, .vdb)")
      ->required();
  cmd->add_option("--kind", a->kind, "Image kind")
      ->check(CLI::IsMember({"cdr", "tir", "bir"}))
      ->capture_default_str();
  auto* res = cmd->add_option("--res", a->res, "Resolution: cells per unit of length (1/sigma)")
                  ->check(positive_number());
  auto* sigma = cmd->add_option("--sigma", a->sigma, "Cell size sigma, in world units")
                    ->check(positive_number());
  res->excludes(sigma);
  auto* delta =
      cmd->add_option("--delta", a->delta,
                      "CDR clip distance delta, in world units (default 2 sigma; 3 sigma for .vdb)")
          ->check(positive_number());
  auto* cells =
      cmd->add_option("--delta-cells", a->delta_cells, "CDR clip distance delta, in cells")
          ->check(positive_number());
  delta->excludes(cells);
  cmd->add_option("--bits", a->bits, "CDR bits per value b (m = 2^(b-1) - 1)")
      ->check(CLI::Range(2, 32))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "Print what was written as one JSON object");
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--thicken", a->thicken,
                  "Mesh input: certify the solid within T of the triangles (open surfaces)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--domain", a->domain, "Mesh input: the domain x0,y0,z0,x1,y1,z1")
      ->delimiter(',')
      ->expected(6);
  cmd->callback([a, cmd] {
    if (a->res <= 0 && a->sigma <= 0) throw CLI::RequiredError("--res or --sigma");
    if (a->kind != "cdr" &&
        (cmd->count("--bits") || cmd->count("--delta") || cmd->count("--delta-cells"))) {
      throw CLI::ValidationError("--bits, --delta and --delta-cells apply to --kind cdr only");
    }
    refuse_output_over_input(a->output, {a->scene});  // before any work (issue 11, bug 7)
    check_image_output(a->output);
    if (is_mesh_path(a->scene)) {
      if (a->json) throw CLI::ValidationError("--json applies to scene inputs only (for now)");
      MeshMakeArgs m{a->scene,   a->output,      a->kind, a->sigma > 0 ? a->sigma : 1.0 / a->res,
                     a->delta,   a->delta_cells, a->bits, a->threads,
                     a->thicken, a->domain};
      if (!runs_unsplit_work()) return;  // cedar-mpi: rank 0 makes it alone (docs/mpi.md)
      return make_from_mesh(m);
    }
    if (cmd->count("--thicken") || cmd->count("--domain"))
      throw CLI::ValidationError("--thicken and --domain apply to mesh inputs only");
    const AnyScene scene = load_scene(a->scene);
    naming_file({a->scene, a->output},
                [&] { std::visit([&](const auto& s) { make(s, *a); }, scene); });
  });
}

}  // namespace cedar::cli
