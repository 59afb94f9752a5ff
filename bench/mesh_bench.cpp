// SPEC §7: to_mesh(Cdr<3>) — marching simplices on the cell-centre lattice — on the test ball of
// SPEC §8 (r = 5 mm, c = (8,8,8), [0,16]³, δ = 2σ, b = 8) at σ = 1/res mm, and, when cedar is
// built with OpenVDB, in the same process and with the repetitions interleaved at random,
// openvdb::tools::volumeToMesh (isovalue 0, adaptivity 0: quads) on
// createLevelSetSphere<FloatGrid>(5, (8,8,8), σ, halfWidth 2) at the same σ. Printed: the times,
// the ratio cedar / OpenVDB (wall and process CPU time), and vertex and triangle counts (OpenVDB's
// quads count as two triangles each), and the speed-up of each further thread count over the
// first (wall medians). Neither input's construction is timed.
//
// The two are not the same algorithm: marching simplices splits each dual cube into 6 Kuhn
// tetrahedra (about 2× the triangles of a cube-based method); volumeToMesh emits one quad per
// sign-changing voxel edge (dual contouring without adaptivity). Same ball, same σ.
//
//   build/bench/mesh_bench [--res 16,32,64] [--threads 1,2] [--reps 5] [--benchmark_... flags]

#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "accuracy_metrics.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "test_ball.hpp"

#ifdef CEDAR_MESH_BENCH_OPENVDB
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>
#endif

namespace {

using namespace cedar;

std::string case_name(const char* who, int res, int threads) {
  return std::string(who) + "/res:" + std::to_string(res) + "/threads:" + std::to_string(threads);
}

struct Counts {
  std::size_t vertices = 0, triangles = 0;
  double rmse = 0.0;  ///< SPEC §8 area-weighted RMS vertex error against the exact sphere (mm)
};

const experiments::Sphere kBall{Vec<3>{{8.0, 8.0, 8.0}}, 5.0};

/// The RMS vertex error of the mesh of the test ball's CDR at b bits (δ = 2σ).
double cdr_rmse(const bench::TestBall& ball, int bits) {
  const Cdr<3> cdr = to_cdr<3>(ball.shape, ball.frame, Quant::from_delta(2 * ball.sigma, bits));
  return experiments::measure(to_mesh<3>(cdr), kBall).vertex.rmse;
}

void BM_cedar(benchmark::State& state, const Cdr<3>* cdr, int threads) {
  MeshOptions options;
  options.exec.threads = threads;
  for (auto _ : state) {
    Mesh<3> mesh = to_mesh<3>(*cdr, options);
    benchmark::DoNotOptimize(mesh.simplices.data());
  }
}

#ifdef CEDAR_MESH_BENCH_OPENVDB
struct VdbMesh {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec4I> quads;
};

VdbMesh openvdb_mesh(const openvdb::FloatGrid& grid) {
  VdbMesh m;
  openvdb::tools::volumeToMesh(grid, m.points, m.quads, 0.0);
  return m;
}

/// volumeToMesh's quads as outward triangles (it winds them inward), for the error metric.
double openvdb_rmse(const VdbMesh& m) {
  Mesh<3> mesh;
  for (const auto& p : m.points) mesh.vertices.push_back(Vec<3>{{p[0], p[1], p[2]}});
  for (const auto& q : m.quads) {
    mesh.simplices.push_back({q[0], q[2], q[1]});
    mesh.simplices.push_back({q[0], q[3], q[2]});
  }
  return experiments::measure(mesh, kBall).vertex.rmse;
}

void BM_openvdb(benchmark::State& state, const openvdb::FloatGrid* grid, int threads) {
  tbb::task_arena arena(threads);
  arena.initialize();
  for (auto _ : state) {
    VdbMesh m;
    arena.execute([&] { m = openvdb_mesh(*grid); });
    benchmark::DoNotOptimize(m.quads.data());
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<int> resolutions, thread_counts;
  int reps = 5;
  try {
    resolutions =
        bench::parse_int_list(bench::take_option(args, "--res", "16,32,64"), "--res", 1, 128);
    thread_counts =
        bench::parse_int_list(bench::take_option(args, "--threads", "1,2"), "--threads", 1, 256);
    reps = bench::parse_int_list(bench::take_option(args, "--reps", "5"), "--reps", 1, 1000)[0];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mesh_bench: %s\n", e.what());
    return 2;
  }
  bench::default_benchmark_flags(args, reps);
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;

  std::printf("mesh_bench: to_mesh(Cdr<3>) of the test ball (SPEC §8) at sigma = 1/res mm\n");
#ifdef CEDAR_MESH_BENCH_OPENVDB
  openvdb::initialize();
  std::printf(
      "  OpenVDB %s: volumeToMesh(createLevelSetSphere<FloatGrid>(5, (8,8,8), sigma, 2)), "
      "isovalue 0, quads\n",
      openvdb::getLibraryAbiVersionString());
  std::map<int, openvdb::FloatGrid::Ptr> vdb_grids;
#else
  std::printf("  (built without OpenVDB: no peer rows)\n");
#endif
  std::printf("hardware threads %u\n", std::thread::hardware_concurrency());

  std::map<int, Cdr<3>> cdrs;
  std::map<int, std::pair<Counts, Counts>> counts;  // cedar, OpenVDB
  std::map<int, double> rmse_b16;                   // cedar at b = 16
  for (const int res : resolutions) {
    if (cdrs.count(res)) continue;
    const bench::TestBall ball = bench::make_test_ball(res);
    const Cdr<3>& cdr =
        cdrs.emplace(res, to_cdr<3>(ball.shape, ball.frame, ball.quant)).first->second;
    const Mesh<3> mesh = to_mesh<3>(cdr);  // also the warm-up
    counts[res].first = {mesh.vertices.size(), mesh.simplices.size(),
                         experiments::measure(mesh, kBall).vertex.rmse};
    rmse_b16[res] = cdr_rmse(ball, 16);
#ifdef CEDAR_MESH_BENCH_OPENVDB
    openvdb::FloatGrid::Ptr grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
        5.0f, openvdb::Vec3f(8.0f, 8.0f, 8.0f), static_cast<float>(ball.sigma), 2.0f);
    const VdbMesh vm = openvdb_mesh(*grid);
    counts[res].second = {vm.points.size(), 2 * vm.quads.size(), openvdb_rmse(vm)};
    vdb_grids[res] = grid;
#endif
    for (const int threads : thread_counts) {
      benchmark::RegisterBenchmark(case_name("cedar", res, threads).c_str(), BM_cedar, &cdr,
                                   threads)
          ->Iterations(1)
          ->UseRealTime()
          ->MeasureProcessCPUTime()
          ->Unit(benchmark::kMillisecond);
#ifdef CEDAR_MESH_BENCH_OPENVDB
      benchmark::RegisterBenchmark(case_name("openvdb", res, threads).c_str(), BM_openvdb,
                                   vdb_grids[res].get(), threads)
          ->Iterations(1)
          ->UseRealTime()
          ->MeasureProcessCPUTime()
          ->Unit(benchmark::kMillisecond);
#endif
    }
  }

  bench::TimeReporter reporter;
  const bench::ForeignLoad foreign;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double foreign_cores = foreign.cores();

  std::printf("\ntime (ms, median and range of the interleaved repetitions)\n");
  std::printf("%4s %3s %10s %19s %10s %19s %14s %12s\n", "res", "thr", "cedar", "(min-max)",
              "OpenVDB", "(min-max)", "cedar/OpenVDB", "cedar Mtri/s");
  std::vector<std::string> ratio_lines;
  for (const auto& [res, cdr] : cdrs) {
    for (const int threads : thread_counts) {
      const auto c = reporter.summary(case_name("cedar", res, threads));
      const auto v = reporter.summary(case_name("openvdb", res, threads));
      char cs[40], vs[40];
      std::snprintf(cs, sizeof cs, "(%.2f-%.2f)", c.min, c.max);
      std::snprintf(vs, sizeof vs, "(%.2f-%.2f)", v.min, v.max);
      std::printf("%4d %3d %10.2f %19s %10.2f %19s %14.3f %12.2f\n", res, threads, c.median, cs,
                  v.median, vs, c.median / v.median,
                  static_cast<double>(counts[res].first.triangles) / (c.median * 1e3));
      char line[96];
      std::snprintf(line, sizeof line, "ratio time res=%d threads=%d %.3f", res, threads,
                    c.median / v.median);
      ratio_lines.emplace_back(line);
    }
  }
  // CPU seconds of the process per call (MeasureProcessCPUTime): on a shared machine the wall
  // time mostly measures the other processes; the CPU time does not.
  std::printf(
      "\nCPU time (ms, median of the interleaved repetitions, all threads of the process)\n");
  std::printf("%4s %3s %10s %10s %14s %12s\n", "res", "thr", "cedar", "OpenVDB", "cedar/OpenVDB",
              "cedar Mtri/s");
  for (const auto& [res, cdr] : cdrs) {
    for (const int threads : thread_counts) {
      const auto c = reporter.summary(case_name("cedar", res, threads), true);
      const auto v = reporter.summary(case_name("openvdb", res, threads), true);
      std::printf("%4d %3d %10.2f %10.2f %14.3f %12.2f\n", res, threads, c.median, v.median,
                  c.median / v.median,
                  static_cast<double>(counts[res].first.triangles) / (c.median * 1e3));
      char line[96];
      std::snprintf(line, sizeof line, "ratio cpu res=%d threads=%d %.3f", res, threads,
                    c.median / v.median);
      ratio_lines.emplace_back(line);
    }
  }
  std::printf(
      "\ncounts and RMS vertex error (mm, SPEC §8)\n%4s %12s %12s %12s %12s %12s %12s %12s\n",
      "res", "cedar V", "cedar T", "OpenVDB V", "OpenVDB T", "rmse b=8", "rmse b=16",
      "rmse OpenVDB");
  for (const auto& [res, cv] : counts) {
    std::printf("%4d %12zu %12zu %12zu %12zu %12.3g %12.3g %12.3g\n", res, cv.first.vertices,
                cv.first.triangles, cv.second.vertices, cv.second.triangles, cv.first.rmse,
                rmse_b16[res], cv.second.rmse);
    if (cv.second.rmse > 0) {
      char line[96];
      std::snprintf(line, sizeof line, "ratio rmse_b8 res=%d %.3f", res,
                    cv.first.rmse / cv.second.rmse);
      ratio_lines.emplace_back(line);
      std::snprintf(line, sizeof line, "ratio rmse_b16 res=%d %.3f", res,
                    rmse_b16[res] / cv.second.rmse);
      ratio_lines.emplace_back(line);
    }
  }
  std::printf("(OpenVDB T = 2 x quads; 0 when built without OpenVDB)\n");
  // Issue 19: the speed-up of more threads, as the ratio of wall-time medians to the first thread
  // count's, of both in the same process (meaningful only when the foreign load below is low).
  if (thread_counts.size() > 1) {
    std::printf("\nspeed-up (wall median on %d thread(s) / on this row's)\n%4s %3s %10s %10s\n",
                thread_counts[0], "res", "thr", "cedar", "OpenVDB");
    for (const auto& [res, cdr] : cdrs) {
      const double c1 = reporter.summary(case_name("cedar", res, thread_counts[0])).median;
      const double v1 = reporter.summary(case_name("openvdb", res, thread_counts[0])).median;
      for (size_t k = 1; k < thread_counts.size(); ++k) {
        const double c = reporter.summary(case_name("cedar", res, thread_counts[k])).median;
        const double v = reporter.summary(case_name("openvdb", res, thread_counts[k])).median;
        std::printf("%4d %3d %10.3f %10.3f\n", res, thread_counts[k], c1 / c, v1 / v);
        char line[96];
        std::snprintf(line, sizeof line, "speedup res=%d threads=%d %.3f", res, thread_counts[k],
                      c1 / c);
        ratio_lines.emplace_back(line);
      }
    }
  }
  bench::print_foreign_load(foreign_cores);
  std::printf("\n");
  for (const std::string& l : ratio_lines) std::printf("%s\n", l.c_str());
  benchmark::Shutdown();
  return 0;
}
