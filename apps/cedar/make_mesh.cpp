// cedar make MESH -o OUT (issue 13, docs/mesh_import.md, docs/cli.md "cedar make"): a certified
// image of a triangle mesh.

#include "make_mesh.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh_import.hpp"
#include "output.hpp"
#include "progress.hpp"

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

template <class Image>
void summary(const MeshMakeArgs& a, const Mesh<3>& mesh, const MeshConverted<Image>& made,
             double seconds, const std::string& what) {
  const Image& im = made.image;
  const MeshConvertStats& s = made.stats;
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
                        {"dense_tiles", im.grid.dense_tiles()},
                        {"bytes_in_memory", im.grid.memory_bytes()},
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
    summary_stream(a.output) << j.dump(2) << "\n";
    return;
  }
  char mb[64];
  std::snprintf(mb, sizeof mb, "%.3g MB in memory, %.3g MB on disk",
                static_cast<double>(im.grid.memory_bytes()) / 1e6,
                static_cast<double>(file_bytes) / 1e6);
  summary_stream(a.output) << "wrote " << a.output << ": " << what << ", 3-D, " << im.frame.size[0]
                           << " x " << im.frame.size[1] << " x " << im.frame.size[2]
                           << " cells, sigma " << format_number(im.frame.sigma) << "\n"
                           << "  mesh " << a.mesh << ": " << mesh.simplices.size()
                           << " triangles, closed " << (closed ? "yes" : "no")
                           << (a.thicken > 0 ? ", thickened by " + format_number(a.thicken)
                                             : std::string())
                           << "\n"
                           << "  " << im.grid.dense_tiles() << " dense tiles, " << mb << "; "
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
  const double delta = a.delta > 0         ? a.delta
                       : a.delta_cells > 0 ? a.delta_cells * a.sigma
                                           : default_delta(a.output, a.sigma);
  const Frame<3> frame = frame_of(mesh, a, delta);
  ProgressBar bar("cedar make " + a.output);
  ConvertOptions options;
  options.exec.threads = threads_option(a.threads);  // clamped, as for scenes (issue 11)
  options.exec.progress = [&bar](double f) { bar.update(f); };
  const MeshSolid solid{a.thicken};
  const auto finish = [&](const auto& made, const std::string& what) {
    bar.finish();
    write_image(a.output, made.image);
    warn_about_output(a.output, made.image);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary(a, mesh, made, seconds, what);
  };
  if (a.kind == "cdr") {
    const Quant q = Quant::from_delta(delta, a.bits);
    finish(to_cdr_with_stats(mesh, frame, q, options, solid),
           "cdr, delta " + format_number(q.delta()) + " (gamma " + format_number(q.gamma) + ", m " +
               std::to_string(q.m) + ", " + std::to_string(q.bits) + " bits)");
  } else if (a.kind == "tir") {
    finish(to_tir_with_stats(mesh, frame, options, solid), "tir");
  } else {
    finish(to_bir_with_stats(mesh, frame, options, solid), "bir");
  }
}

}  // namespace cedar::cli
