// cedar make SCENE -o OUT [--kind cdr|tir|bir] (--res R | --sigma S) [--delta D | --delta-cells C]
//            [--bits B] [--threads T] [--stream] [--memory-limit BYTES] [--format-version V]
// SPEC §4: rasterises a scene into an image file, format by extension (SPEC §9). With --stream
// (or when the image may not fit in --memory-limit) a .cedar is built window by window of chunks
// and each window is written as soon as it is done (issue 17): the same bytes in bounded memory.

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
#include "cedar/io/native.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/scene.hpp"
#include "commands.hpp"
#include "make_hook.hpp"
#include "make_mesh.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "stream_make.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct MakeArgs {
  std::string scene, output, kind = "cdr";
  double res = 0, sigma = 0, delta = 0, delta_cells = 0;
  int bits = 8, threads = 0;
  bool bits_given = false, json = false;
  bool stream = false;             // --stream
  std::string memory_limit;        // --memory-limit (e.g. 2G); empty: none
  std::uint64_t memory_bytes = 0;  // parsed
  double thicken = 0;              // meshes only (make_mesh.cpp)
  std::vector<double> domain;      // meshes only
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

/// SPEC §7 saturation note, as `cedar mesh` warns (issue 11).
template <int n, class Image>
void warn_about_made(const MakeArgs& a, const Image& image) {
  if constexpr (Image::kind == ImageKind::cdr) {
    const double sigma = image.frame.sigma;
    bool thin = image.quant.delta() < sigma * std::sqrt(static_cast<double>(n));
    if constexpr (n == 2 || n == 3) thin = thin_band<n>(image);  // mesh's own test
    if (thin) {
      std::cerr << "cedar: warning: " << a.output << ": delta "
                << format_number(image.quant.delta()) << " < sigma*sqrt(" << n
                << ") = " << format_number(sigma * std::sqrt(static_cast<double>(n)))
                << ": the image will not mesh watertight (saturated cells may hide boundary "
                   "crossings, SPEC §7); give --delta-cells 2 or more to mesh it\n";
    }
  }
}

/// What a streamed make did (report() prints it instead of the whole image's memory).
struct StreamReport {
  bool streamed = false;
  std::int64_t windows = 0, chunks_per_window = 0, dense_tiles = 0;
  std::size_t largest_window_bytes = 0;  // Grid::memory_bytes of the largest window
};

template <int n, class Image>
void report(const MakeArgs& a, const Image& image, const ConvertStats& stats, double seconds,
            const std::string& what, const StreamReport& streamed = {}) {
  const bool chunked = streamed.windows > 0;  // made by make_chunks: the grid is not at hand
  const std::int64_t dense_tiles = chunked ? streamed.dense_tiles : image.grid.dense_tiles();
  const std::size_t memory = chunked ? streamed.largest_window_bytes : image.grid.memory_bytes();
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
                        {"dense_tiles", dense_tiles},
                        {"bytes_in_memory", memory},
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
    j["streamed"] = streamed.streamed;
    if (streamed.streamed) {
      j["windows"] = streamed.windows;
      j["chunks_per_window"] = streamed.chunks_per_window;
    }
    summary_stream(a.output) << j.dump(2) << "\n";
    return;
  }
  summary_stream(a.output) << "wrote " << a.output << ": " << what << ", " << n << "-D, "
                           << size_text<n>(image.frame) << " cells, sigma "
                           << format_number(image.frame.sigma) << "\n"
                           << "  " << dense_tiles << " dense tiles, "
                           << megabytes(static_cast<double>(memory))
                           << (streamed.streamed
                                   ? " in memory at most (streamed in " +
                                         std::to_string(streamed.windows) + " windows)"
                                   : std::string(" in memory"))
                           << ", " << megabytes(static_cast<double>(file_bytes)) << " on disk; "
                           << stats.cell_evaluations << " cells and " << stats.block_evaluations
                           << " blocks evaluated in "
                           << format_number(std::round(seconds * 1000) / 1000) << " s\n";
}

/// Builds a .cedar window by window of chunks and appends each window as soon as it is done
/// (make_chunked): the bytes of the in-memory path, with at most one window of chunks in memory.
/// Unstreamed (cedar-mpi's one window), the report is the in-memory path's.
template <class Image, int n>
void make_chunks(const MakeArgs& a, const Shape<n>& shape, const Frame<n>& frame,
                 const Quant& quant, const StreamPlan& plan, const ConvertOptions& options,
                 ProgressBar& bar, const std::chrono::steady_clock::time_point t0,
                 const std::string& what) {
  const std::optional<ChunkedMake<Image>> made = make_chunked<Image, n>(
      shape, frame, quant, options, a.output, plan.stream ? plan.window : plan.chunks);
  bar.finish();
  if (!made) return;  // cedar-mpi: rank 0 writes the file (make_hook.hpp)
  StreamReport s;
  s.streamed = plan.stream;
  s.windows = made->windows;
  s.chunks_per_window = plan.window;
  s.dense_tiles = made->dense_tiles;
  s.largest_window_bytes = made->largest_window_bytes;
  warn_about_made<n>(a, made->model);  // streamed too: the test needs only δ and σ
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report<n>(a, made->model, made->stats, seconds, what, s);
}

template <int n>
void make(const Scene<n>& scene, const MakeArgs& a) {
  const double sigma = a.sigma > 0 ? a.sigma : 1.0 / a.res;
  const double delta = make_delta(a.output, sigma, a.delta, a.delta_cells, a.kind == "cdr");
  const Frame<n> frame = frame_for<n>(scene, sigma, delta);
  ProgressBar bar("cedar make " + a.output);
  ConvertOptions options;
  options.exec.threads = threads_option(a.threads);
  options.exec.progress = [&bar](double f) { bar.update(f); };
  const auto t0 = std::chrono::steady_clock::now();
  const int width = a.kind == "cdr" ? Grid<n>::width_for(Quant::from_delta(delta, a.bits).m) : 1;
  const StreamPlan plan =
      plan_stream<n>(a.stream, a.memory_bytes, a.output, frame, width,
                     options.exec.effective_threads() > 0 ? options.exec.effective_threads() : 2);
  // Streamed, or (cedar-mpi) a version-2 .cedar whose chunks the ranks compress themselves.
  const bool v2 = image_format_of(a.output).value_or(ImageFormat::native) == ImageFormat::native &&
                  image_write_options().native_version != 1;  // 0: the default, 2
  if (plan.stream || (v2 && makes_native_by_chunks())) {
    if (a.kind == "cdr") {
      const Quant q = Quant::from_delta(delta, a.bits);
      make_chunks<Cdr<n>, n>(a, scene.shape, frame, q, plan, options, bar, t0,
                             "cdr, delta " + format_number(q.delta()) + " (gamma " +
                                 format_number(q.gamma) + ", m " + std::to_string(q.m) + ", " +
                                 std::to_string(q.bits) + " bits)");
    } else if (a.kind == "tir") {
      make_chunks<Tir<n>, n>(a, scene.shape, frame, Quant{}, plan, options, bar, t0, "tir");
    } else {
      make_chunks<Bir<n>, n>(a, scene.shape, frame, Quant{}, plan, options, bar, t0, "bir");
    }
    return;
  }
  const auto finish = [&](auto&& result, const std::string& what) {
    bar.finish();
    if (!result) return;  // cedar-mpi: another rank writes the image (make_hook.hpp)
    using Image = std::decay_t<decltype(result->image)>;
    const AnyImage held = write_image_moved(a.output, std::move(result->image),
                                            image_write_options(options.exec.threads));
    const Image& image = std::get<Image>(held);
    warn_about_output(a.output, image);
    warn_about_made<n>(a, image);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    report<n>(a, image, result->stats, seconds, what);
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

/// "2G", "512M", "64K", "1000" (bytes; K, M, G, T are powers of 1024) → bytes.
std::uint64_t parse_byte_size(const std::string& text) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  double scale = 1;
  if (unit == "K" || unit == "k")
    scale = 1024.0;
  else if (unit == "M" || unit == "m")
    scale = 1024.0 * 1024;
  else if (unit == "G" || unit == "g")
    scale = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "t")
    scale = 1024.0 * 1024 * 1024 * 1024;
  else if (!unit.empty())
    used = 0;
  if (used == 0 || !std::isfinite(x) || x <= 0 || x * scale > 1e18) {
    throw CLI::ValidationError(
        "--memory-limit: must be a size such as 2G, 512M or 1000000 (bytes), got " + text);
  }
  return static_cast<std::uint64_t>(x * scale);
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
  cmd->add_flag("--stream", a->stream,
                "Build and write a .cedar window by window of chunks, in bounded memory (the same "
                "bytes)");
  cmd->add_option("--memory-limit", a->memory_limit,
                  "Memory budget, e.g. 2G or 512M: stream when the image may not fit; the size "
                  "of --stream's windows");
  add_format_version_option(cmd);
  cmd->add_option("--thicken", a->thicken,
                  "Mesh input: certify the solid within T of the triangles (open surfaces)")
      ->check(non_negative_number());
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
    if (!a->memory_limit.empty()) a->memory_bytes = parse_byte_size(a->memory_limit);
    const bool native =
        image_format_of(a->output).value_or(ImageFormat::native) == ImageFormat::native;
    if (a->stream && !native)
      throw CLI::ValidationError("--stream writes .cedar files only, not " + a->output);
    if (a->stream && image_write_options().native_version == 1)
      throw CLI::ValidationError(
          "--stream writes format version 2 (version 1 is one zstd frame: it cannot stream)");
    if (is_mesh_path(a->scene)) {
      MeshMakeArgs m{
          a->scene,       a->output,      a->kind, a->sigma > 0 ? a->sigma : 1.0 / a->res,
          a->delta,       a->delta_cells, a->bits, a->threads,
          a->thicken,     a->domain,      a->json, a->stream,
          a->memory_bytes};
      if (!runs_unsplit_work()) return;  // cedar-mpi: rank 0 makes it alone (docs/mpi.md)
      // "b.stl: domain: …" (issue 11): the mesh's own box or --domain, like a scene's.
      return naming_file({a->scene, a->output}, [&] { make_from_mesh(m); });
    }
    if (cmd->count("--thicken") || cmd->count("--domain"))
      throw CLI::ValidationError("--thicken and --domain apply to mesh inputs only");
    const AnyScene scene = load_scene(a->scene);
    naming_file({a->scene, a->output},
                [&] { std::visit([&](const auto& s) { make(s, *a); }, scene); });
  });
}

}  // namespace cedar::cli
