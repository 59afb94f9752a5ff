// SPEC §8 [seed ch. 10, Fig 10.1]: one iteration per resolution — IDR(B) → BIR → BMR and, for
// every b, IDR(B) → CDR → BMR; with OpenVDB, createLevelSetSphere → volumeToMesh (see the header).

#include "accuracy_study.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>

#include "cedar/convert.hpp"
#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "cedar/scene.hpp"
#include "openvdb_ball.hpp"

namespace cedar::experiments {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// SPEC §8 (a) for a BIR: the cells with a face-neighbour of the other value (the surround
/// counts as the neighbour across the domain's border). Tiles that are uniform, with uniform
/// face-neighbour tiles (or the surround) of the same value, hold none and are skipped.
std::int64_t bir_boundary_cells(const Bir<3>& bir) {
  const Grid<3>& grid = bir.grid;
  const Index<3> tiles = grid.tile_counts(), size = grid.size();
  constexpr int side = Grid<3>::kTileSide;
  const auto tile_value_or = [&](Index<3> t, std::int32_t& value) {
    for (int i = 0; i < 3; ++i) {
      if (t[i] < 0 || t[i] >= tiles[i]) {
        value = bir.surround;
        return true;
      }
    }
    if (!grid.tile_uniform(t)) return false;
    value = grid.tile_value(t);
    return true;
  };
  std::int64_t count = 0;
  for (std::int64_t z = 0; z < tiles[2]; ++z) {
    for (std::int64_t y = 0; y < tiles[1]; ++y) {
      for (std::int64_t x = 0; x < tiles[0]; ++x) {
        const Index<3> t{{x, y, z}};
        std::int32_t v = 0;
        bool quiet = tile_value_or(t, v);
        for (int axis = 0; axis < 3 && quiet; ++axis) {
          for (const int step : {-1, 1}) {
            Index<3> u = t;
            u[axis] += step;
            std::int32_t w = 0;
            if (!tile_value_or(u, w) || w != v) quiet = false;
          }
        }
        if (quiet) continue;
        for (std::int64_t k = z * side; k < std::min<std::int64_t>((z + 1) * side, size[2]); ++k) {
          for (std::int64_t j = y * side; j < std::min<std::int64_t>((y + 1) * side, size[1]);
               ++j) {
            for (std::int64_t i = x * side; i < std::min<std::int64_t>((x + 1) * side, size[0]);
                 ++i) {
              const Index<3> p{{i, j, k}};
              const std::int32_t value = bir.value(p);
              bool boundary = false;
              for (int axis = 0; axis < 3 && !boundary; ++axis) {
                for (const int step : {-1, 1}) {
                  Index<3> q = p;
                  q[axis] += step;
                  boundary = boundary || bir.value(q) != value;
                }
              }
              count += boundary;
            }
          }
        }
      }
    }
  }
  return count;
}

std::int64_t cdr_band_cells(const Cdr<3>& cdr) {
  std::int64_t band = 0;
  for (const auto& [u, cells] : value_histogram(cdr.grid))
    band += std::abs(u) < cdr.quant.m ? cells : 0;
  return band;
}

/// The metrics of SPEC §8 and the checks of SPEC §7 (closed, manifold, oriented).
void measure_mesh(StudyRow& row, const Mesh<3>& mesh, const Sphere& ball) {
  row.metrics = measure(mesh, ball);
  const MeshReport report = check_mesh<3>(mesh);
  row.closed = report.closed();
  row.manifold = report.manifold();
  row.oriented = report.oriented();
  row.volume = report.volume;
}

/// One iteration of Fig 10.1 for a BIR or a CDR: make the image, mesh it, measure both. The
/// storage (a) is b bits per non-trivial cell (`nontrivial` counts them), (b) the native file.
template <class MakeImage, class Nontrivial>
StudyRow image_row(StudyRow row, MakeImage make_image, Nontrivial nontrivial,
                   const MeshOptions& meshing, const Sphere& ball, Mesh<3>& mesh) {
  auto t = Clock::now();
  const auto image = make_image();
  row.image_seconds = seconds_since(t);
  t = Clock::now();
  mesh = to_mesh<3>(image, meshing);
  row.mesh_seconds = seconds_since(t);
  measure_mesh(row, mesh, ball);
  row.nontrivial_cells = nontrivial(image);
  row.storage_a_bits = static_cast<std::int64_t>(row.bits) * row.nontrivial_cells;
  row.file_bytes = static_cast<std::int64_t>(encode_native(image).size());
  row.memory_bytes = static_cast<std::int64_t>(image.grid.memory_bytes());
  return row;
}

bool wants_colours(const StudyOptions& o, int res) {
  return o.ply_res > 0 && res == o.ply_res;
}

void add_coloured(StudyResult& result, const std::string& stem, const Mesh<3>& mesh) {
  static constexpr std::array<std::pair<ColourRule, const char*>, 3> rules{
      {{ColourRule::vertex_error, "vertex_error"},
       {ColourRule::normal, "normal"},
       {ColourRule::normal_error, "normal_error"}}};
  for (const auto& [rule, name] : rules)
    result.coloured.push_back({stem + "_" + name, coloured(mesh, result.ball, rule)});
}

StudyRow make_row(const char* method, int res, double sigma, int bits) {
  StudyRow row;
  row.method = method;
  row.res = res;
  row.sigma = sigma;
  row.bits = bits;
  return row;
}

bool in_list(const std::vector<int>& list, int x) {
  for (const int y : list)
    if (y == x) return true;
  return false;
}

}  // namespace

std::string StudyRow::label() const {
  if (method == "CDR") return "CDR b=" + std::to_string(bits);
  return method;
}

Sphere test_ball() {
  return Sphere{Vec<3>{{8.0, 8.0, 8.0}}, 5.0};
}

const char* test_ball_scene() {
  return R"json({"dimension": 3, "description": "the test ball of SPEC §8 (mm)",
             "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
             "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})json";
}

StudyResult run_accuracy_study(const StudyOptions& options) {
  if (options.res.empty() || options.bits.empty())
    throw Error("accuracy study: the lists of resolutions and bits must not be empty");
  for (const int r : options.res)
    if (r < 1 || r > 256)
      throw Error("accuracy study: --res " + std::to_string(r) + " is outside 1..256");
  for (const int b : options.bits)
    if (b < 2 || b > 32)
      throw Error("accuracy study: --bits " + std::to_string(b) + " is outside 2..32");
  const auto start = Clock::now();
  StudyResult result;
  result.options = options;
  result.ball = test_ball();
  const bool with_openvdb = options.openvdb && openvdb_available();
  if (with_openvdb) result.openvdb_version = openvdb_version();
  const Scene<3> scene = parse_scene_as<3>(test_ball_scene(), "test ball");
  ConvertOptions convert;
  convert.exec.threads = options.threads;
  MeshOptions meshing;
  meshing.exec.threads = options.threads;

  // Work is proportional to the band, ~ res²: weigh the progress by it.
  double total = 0.0, done = 0.0;
  for (const int r : options.res) total += static_cast<double>(r) * r * (2.0 + options.bits.size());
  const auto step = [&](const std::string& what, double weight) {
    if (options.progress) options.progress(what, total > 0 ? done / total : 0.0);
    done += weight;
  };

  for (const int res : options.res) {
    const double sigma = 1.0 / res, unit = static_cast<double>(res) * res;
    const Frame<3> frame = frame_covering<3>(*scene.domain, sigma);
    const std::string at = "1/sigma = " + std::to_string(res);

    step("BIR at " + at, unit);
    {
      Mesh<3> mesh;
      result.rows.push_back(image_row(
          make_row("BIR", res, sigma, 1), [&] { return to_bir<3>(scene.shape, frame, convert); },
          bir_boundary_cells, meshing, result.ball, mesh));
      if (wants_colours(options, res)) add_coloured(result, "bir_res" + std::to_string(res), mesh);
    }
    for (const int b : options.bits) {
      step("CDR b = " + std::to_string(b) + " at " + at, unit);
      const Quant quant = Quant::from_delta(options.delta_cells * sigma, b);
      Mesh<3> mesh;
      result.rows.push_back(image_row(
          make_row("CDR", res, sigma, b),
          [&] { return to_cdr<3>(scene.shape, frame, quant, convert); }, cdr_band_cells, meshing,
          result.ball, mesh));
      if (wants_colours(options, res) && in_list(options.table_bits, b))
        add_coloured(result, "cdr_b" + std::to_string(b) + "_res" + std::to_string(res), mesh);
    }
    if (with_openvdb) {
      step("OpenVDB at " + at, unit);
      StudyRow row = make_row("OpenVDB", res, sigma, 16);
      const OpenVdbBall vdb =
          openvdb_ball(result.ball, sigma, options.openvdb_half_width, options.scratch);
      row.image_seconds = vdb.image_seconds;
      row.mesh_seconds = vdb.mesh_seconds;
      measure_mesh(row, vdb.mesh, result.ball);
      row.nontrivial_cells = vdb.active_voxels;
      row.storage_a_bits = 16 * vdb.active_voxels;
      row.file_bytes = vdb.file_bytes;
      row.memory_bytes = vdb.memory_bytes;
      result.rows.push_back(row);
      if (wants_colours(options, res))
        add_coloured(result, "openvdb_res" + std::to_string(res), vdb.mesh);
    }
  }
  if (options.progress) options.progress("done", 1.0);
  result.seconds = seconds_since(start);
  return result;
}

}  // namespace cedar::experiments
