// cedar make MESH -o OUT (issue 13, docs/mesh_import.md, docs/cli.md "cedar make"): a certified
// image of a triangle mesh.

#include "make_mesh.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <type_traits>
#include <utility>

#include <nlohmann/json.hpp>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh_import.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "stream_make.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

std::string lower_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string s;
  for (const char c : ext) s += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return s;
}

Frame<3> frame_of(const Mesh<3>& mesh, const MeshMakeArgs& a, double delta) {
  if (a.domain.empty()) return frame_for(mesh, a.sigma, delta, MeshSolid{a.thicken});
  if (a.domain.size() != 6)
    throw Error("--domain: expected x0,y0,z0,x1,y1,z1 (6 numbers), got " +
                std::to_string(a.domain.size()));
  Box<3> box;
  for (int i = 0; i < 3; ++i) {
    box.lo[i] = a.domain[static_cast<std::size_t>(i)];
    box.hi[i] = a.domain[static_cast<std::size_t>(i + 3)];
  }
  return frame_covering<3>(box, a.sigma);
}

/// What the image held in memory: the whole grid, or (streamed) the largest window's.
struct MeshHeld {
  std::int64_t dense_tiles = 0;
  std::size_t memory = 0;
  bool streamed = false;
  std::int64_t windows = 0, chunks_per_window = 0;
};

template <class Image>
void summary(const MeshMakeArgs& a, const Mesh<3>& mesh, const Image& im, const MeshConvertStats& s,
             const MeshHeld& held, double seconds, const std::string& what) {
  std::error_code ec;  // a FIFO or a device has no size (issue 11, bug 4)
  const std::uint64_t file_bytes =
      std::filesystem::is_regular_file(a.output, ec) ? std::filesystem::file_size(a.output, ec) : 0;
  // Closed: every directed edge matched (checked already when not thickened).
  const bool closed = !(a.thicken > 0) || unmatched_edges(mesh).count == 0;
  if (a.json) {  // the keys of a scene's make --json, and the mesh's own (docs/cli.md)
    nlohmann::json j = {{"output", a.output},
                        {"kind", image_kind_name(Image::kind)},
                        {"dimension", 3},
                        {"size", as_list(im.frame.size)},
                        {"sigma", im.frame.sigma},
                        {"origin", as_list(im.frame.origin)},
                        {"dense_tiles", held.dense_tiles},
                        {"bytes_in_memory", held.memory},
                        {"bytes_on_disk", file_bytes},
                        {"cell_evaluations", s.cell_evaluations},
                        {"block_evaluations", s.block_tests},
                        {"seconds", seconds},
                        {"mesh", a.mesh},
                        {"triangles", mesh.simplices.size()},
                        {"closed", closed},
                        {"thicken", a.thicken},
                        {"distance_evaluations", s.distance_evaluations},
                        {"rays", s.rays},
                        {"unproven_cells", s.unproven_cells}};
    if constexpr (Image::kind == ImageKind::cdr) {
      j["delta"] = im.quant.delta();
      j["gamma"] = im.quant.gamma;
      j["m"] = im.quant.m;
      j["bits"] = im.quant.bits;
    }
    j["streamed"] = held.streamed;
    if (held.streamed) {
      j["windows"] = held.windows;
      j["chunks_per_window"] = held.chunks_per_window;
    }
    summary_stream(a.output) << j.dump(2) << "\n";
    return;
  }
  char mb[160];
  std::snprintf(
      mb, sizeof mb, "%.3g MB in memory%s, %.3g MB on disk", static_cast<double>(held.memory) / 1e6,
      held.streamed
          ? (" at most (streamed in " + std::to_string(held.windows) + " windows)").c_str()
          : "",
      static_cast<double>(file_bytes) / 1e6);
  summary_stream(a.output) << "wrote " << a.output << ": " << what << ", 3-D, " << im.frame.size[0]
                           << " x " << im.frame.size[1] << " x " << im.frame.size[2]
                           << " cells, sigma " << format_number(im.frame.sigma) << "\n"
                           << "  mesh " << a.mesh << ": " << mesh.simplices.size()
                           << " triangles, closed " << (closed ? "yes" : "no")
                           << (a.thicken > 0 ? ", thickened by " + format_number(a.thicken)
                                             : std::string())
                           << "\n"
                           << "  " << held.dense_tiles << " dense tiles, " << mb << "; "
                           << s.cell_evaluations << " cells and " << s.block_tests
                           << " blocks evaluated, " << s.rays << " rays, " << s.unproven_cells
                           << " cells unproven (0) in "
                           << format_number(std::round(seconds * 1000) / 1000) << " s\n";
}

}  // namespace

bool is_mesh_path(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".stl" || e == ".obj" || e == ".ply" || e == ".3mf";
}

void make_from_mesh(const MeshMakeArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh<3> mesh = read_mesh<3>(a.mesh);
  check_mesh_input(mesh, a.mesh, !(a.thicken > 0));
  const double delta = make_delta(a.output, a.sigma, a.delta, a.delta_cells, a.kind == "cdr");
  const Frame<3> frame = frame_of(mesh, a, delta);
  ConvertOptions options;
  options.exec.threads = threads_option(a.threads);  // clamped, as for scenes (issue 11)
  const int width = a.kind == "cdr" ? Grid<3>::width_for(Quant::from_delta(delta, a.bits).m) : 1;
  const StreamPlan plan =
      plan_stream<3>(a.stream, a.memory_bytes, a.output, frame, width,
                     options.exec.effective_threads() > 0 ? options.exec.effective_threads() : 2);
  ProgressBar bar("cedar make " + a.output);
  options.exec.progress = [&bar](double f) { bar.update(f); };
  const MeshSolid solid{a.thicken};
  const auto seconds = [&t0] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // convert(o) → MeshConverted<Image> of the chunks o.chunk_filter admits (all without one).
  const auto run = [&](const auto& convert, const std::string& what) {
    using Made = std::decay_t<decltype(convert(options))>;
    using Image = decltype(Made::image);
    if (plan.stream) {
      MeshConvertStats total;
      const StreamedWindows<Image> w = write_windows<Image, 3>(
          frame, options, a.output, plan.window, [&](const ConvertOptions& o) {
            Made made = convert(o);
            total += made.stats;
            return std::move(made.image);
          });
      bar.finish();
      summary(a, mesh, w.model, total,
              MeshHeld{w.dense_tiles, w.largest_window_bytes, true, w.windows, plan.window},
              seconds(), what);
      return;
    }
    Made made = convert(options);
    bar.finish();
    const AnyImage held =
        write_image_moved(a.output, std::move(made.image), image_write_options(a.threads));
    const Image& image = std::get<Image>(held);
    warn_about_output(a.output, image);
    summary(a, mesh, image, made.stats,
            MeshHeld{image.grid.dense_tiles(), image.grid.memory_bytes()}, seconds(), what);
  };
  if (a.kind == "cdr") {
    const Quant q = Quant::from_delta(delta, a.bits);
    run([&](const ConvertOptions& o) { return to_cdr_with_stats(mesh, frame, q, o, solid); },
        "cdr, delta " + format_number(q.delta()) + " (gamma " + format_number(q.gamma) + ", m " +
            std::to_string(q.m) + ", " + std::to_string(q.bits) + " bits)");
  } else if (a.kind == "tir") {
    run([&](const ConvertOptions& o) { return to_tir_with_stats(mesh, frame, o, solid); }, "tir");
  } else {
    run([&](const ConvertOptions& o) { return to_bir_with_stats(mesh, frame, o, solid); }, "bir");
  }
}

}  // namespace cedar::cli
