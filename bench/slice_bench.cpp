// Issue 16: certified print slices of the test ball of SPEC §8 (r = 5 mm, c = (8,8,8), [0,16]³,
// δ = 2σ, b = 8) at σ = 1/res mm, cut every --layer mm (default 0.05) from z = --start (default
// 3, the ball's bottom) to the top of the domain: slice_layers (a 2-D CDR per layer, contours,
// certified bounds) against what a mesh slicer does, in the same process with the repetitions
// interleaved at random: to_mesh(Cdr<3>) (the `cedar mesh` STL's triangles) then a plain
// plane–triangle cut per layer (triangles bucketed by the layers they span, one crossing point
// per mesh edge, segments chained into closed loops by edge). The baseline's time includes the
// meshing; both run on --threads (layers in parallel; the meshing parallel too). Printed: the
// times, layers per second, `ratio time` = cedar / (mesh + cut), and the memory each holds as
// input for the layers (the CDR's grid vs the mesh), with their ratio.
//
//   build/bench/slice_bench [--res 64] [--threads 1,2] [--reps 3] [--layer-um 50] [--benchmark_...]

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cedar/mesh.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/slice.hpp"
#include "test_ball.hpp"

namespace {

using namespace cedar;

constexpr double kStart = 3.0;

std::string case_name(const char* who, int res, int threads) {
  return std::string(who) + "/res:" + std::to_string(res) + "/threads:" + std::to_string(threads);
}

struct Loops {
  std::vector<std::vector<Vec<2>>> loops;
};

/// The plane–triangle cut of a closed oriented mesh at heights z0 + (i + ½)H.
std::vector<Loops> plane_cut(const Mesh<3>& mesh, double z0, double layer, std::size_t count,
                             int threads) {
  // Bucket the triangles by the layers they span.
  std::vector<std::vector<std::uint32_t>> bucket(count);
  for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
    double lo = 1e300, hi = -1e300;
    for (std::uint32_t v : mesh.simplices[t]) {
      lo = std::min(lo, mesh.vertices[v][2]);
      hi = std::max(hi, mesh.vertices[v][2]);
    }
    // One layer of slack each way: a vertex exactly at a cut height must not lose its triangle
    // to the rounding of (z − z0)/H (the cut itself decides by z ≥ h).
    const auto first = static_cast<std::int64_t>(std::ceil((lo - z0) / layer - 0.5)) - 1;
    const auto last = static_cast<std::int64_t>(std::floor((hi - z0) / layer - 0.5)) + 1;
    for (std::int64_t i = std::max<std::int64_t>(first, 0);
         i <= std::min<std::int64_t>(last, static_cast<std::int64_t>(count) - 1); ++i)
      bucket[static_cast<std::size_t>(i)].push_back(static_cast<std::uint32_t>(t));
  }
  std::vector<Loops> out(count);
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
      const double h = z0 + (static_cast<double>(i) + 0.5) * layer;
      const auto key = [](std::uint32_t a, std::uint32_t b) {
        return a < b ? (std::uint64_t{a} << 32) | b : (std::uint64_t{b} << 32) | a;
      };
      std::unordered_map<std::uint64_t, std::uint64_t> next;  // edge → the next edge of the loop
      std::unordered_map<std::uint64_t, Vec<2>> point;
      next.reserve(bucket[i].size());
      for (std::uint32_t t : bucket[i]) {
        const auto& s = mesh.simplices[t];
        // Edges from a vertex below (z < h) to one above (z ≥ h), in the triangle's order:
        // the outward normal then puts the segment counterclockwise around the interior.
        std::uint64_t from = 0, to = 0;
        int found = 0;
        for (int e = 0; e < 3; ++e) {
          const std::uint32_t a = s[static_cast<std::size_t>(e)];
          const std::uint32_t b = s[static_cast<std::size_t>((e + 1) % 3)];
          const bool a_up = mesh.vertices[a][2] >= h, b_up = mesh.vertices[b][2] >= h;
          if (a_up == b_up) continue;
          const std::uint64_t k = key(a, b);
          if (!point.count(k)) {
            const Vec<3>& p = mesh.vertices[a];
            const Vec<3>& q = mesh.vertices[b];
            const double w = (h - p[2]) / (q[2] - p[2]);
            point[k] = Vec<2>{{p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1])}};
          }
          if (!a_up) {
            to = k;  // entering the upper side
          } else {
            from = k;
          }
          ++found;
        }
        if (found == 2) next[from] = to;
      }
      Loops& l = out[i];
      while (!next.empty()) {
        std::vector<Vec<2>> loop;
        const std::uint64_t start = next.begin()->first;
        std::uint64_t at = start;
        while (true) {
          loop.push_back(point[at]);
          const auto it = next.find(at);
          if (it == next.end()) break;
          at = it->second;
          next.erase(it);
          if (at == start) break;
        }
        l.loops.push_back(std::move(loop));
      }
    });
  });
  return out;
}

void BM_cedar(benchmark::State& state, const Cdr<3>* cdr, double layer, int threads) {
  SliceLayersOptions o;
  o.exec.threads = threads;
  o.start = kStart;
  o.keep_sections = false;
  for (auto _ : state) {
    std::vector<Layer> layers = slice_layers(*cdr, layer, o);
    benchmark::DoNotOptimize(layers.data());
  }
}

void BM_mesh_cut(benchmark::State& state, const Cdr<3>* cdr, double layer, std::size_t count,
                 int threads) {
  MeshOptions o;
  o.exec.threads = threads;
  for (auto _ : state) {
    const Mesh<3> mesh = to_mesh<3>(*cdr, o);
    std::vector<Loops> loops = plane_cut(mesh, kStart, layer, count, threads);
    benchmark::DoNotOptimize(loops.data());
  }
}

void BM_cut_only(benchmark::State& state, const Mesh<3>* mesh, double layer, std::size_t count,
                 int threads) {
  for (auto _ : state) {
    std::vector<Loops> loops = plane_cut(*mesh, kStart, layer, count, threads);
    benchmark::DoNotOptimize(loops.data());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<int> resolutions, thread_counts;
  int reps = 3, layer_um = 50;
  try {
    resolutions = bench::parse_int_list(bench::take_option(args, "--res", "64"), "--res", 1, 128);
    thread_counts =
        bench::parse_int_list(bench::take_option(args, "--threads", "1,2"), "--threads", 1, 256);
    reps = bench::parse_int_list(bench::take_option(args, "--reps", "3"), "--reps", 1, 1000)[0];
    layer_um = bench::parse_int_list(bench::take_option(args, "--layer-um", "50"), "--layer-um", 1,
                                     10000)[0];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slice_bench: %s\n", e.what());
    return 2;
  }
  const double layer = layer_um * 1e-3;
  bench::default_benchmark_flags(args, reps);
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;

  std::printf(
      "slice_bench: slice_layers vs to_mesh + plane cut, test ball (SPEC §8), layers "
      "every %.3g mm from z = %.3g\nhardware threads %u\n",
      layer, kStart, std::thread::hardware_concurrency());
  std::map<int, Cdr<3>> cdrs;
  std::map<int, Mesh<3>> meshes;
  struct Facts {
    std::size_t layers = 0, contours = 0, loops = 0, cdr_bytes = 0, mesh_bytes = 0;
    double bound = 0.0, area_error = 0.0, loop_area_error = 0.0;
  };
  std::map<int, Facts> facts;
  for (const int res : resolutions) {
    if (cdrs.count(res)) continue;
    const bench::TestBall ball = bench::make_test_ball(res);
    const Cdr<3>& cdr =
        cdrs.emplace(res, to_cdr<3>(ball.shape, ball.frame, ball.quant)).first->second;
    const Mesh<3>& mesh = meshes.emplace(res, to_mesh<3>(cdr)).first->second;
    // The warm-up, and the facts: contours, the worst bound, the area at the ball's equator.
    SliceLayersOptions o;
    o.start = kStart;
    o.keep_sections = false;
    const std::vector<Layer> layers = slice_layers(cdr, layer, o);
    const std::vector<Loops> loops = plane_cut(mesh, kStart, layer, layers.size(), 1);
    Facts& f = facts[res];
    f.layers = layers.size();
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const Layer& l = layers[i];
      f.contours += l.contours.size();
      f.loops += loops[i].loops.size();
      f.bound = std::max(f.bound, l.bound);
      const double t = l.z - 8.0;
      const double exact = t * t < 25.0 ? 3.14159265358979323846 * (25.0 - t * t) : 0.0;
      f.area_error = std::max(f.area_error, std::fabs(l.area - exact));
      double a = 0.0;
      for (const auto& loop : loops[i].loops) {
        for (std::size_t k = 0; k < loop.size(); ++k) {
          const Vec<2>& p = loop[k];
          const Vec<2>& q = loop[(k + 1) % loop.size()];
          a += 0.5 * (p[0] * q[1] - q[0] * p[1]);
        }
      }
      f.loop_area_error = std::max(f.loop_area_error, std::fabs(std::fabs(a) - exact));
    }
    f.cdr_bytes = cdr.grid.memory_bytes();
    f.mesh_bytes =
        mesh.vertices.size() * sizeof(Vec<3>) + mesh.simplices.size() * sizeof(Mesh<3>::Simplex);
    for (const int threads : thread_counts) {
      benchmark::RegisterBenchmark(case_name("cedar", res, threads).c_str(), BM_cedar, &cdr, layer,
                                   threads)
          ->Iterations(1)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(case_name("mesh_cut", res, threads).c_str(), BM_mesh_cut, &cdr,
                                   layer, layers.size(), threads)
          ->Iterations(1)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(case_name("cut_only", res, threads).c_str(), BM_cut_only, &mesh,
                                   layer, layers.size(), threads)
          ->Iterations(1)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }

  bench::TimeReporter reporter;
  const bench::ForeignLoad foreign;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double foreign_cores = foreign.cores();

  std::printf(
      "\ntime (ms, median of the interleaved repetitions)\n%4s %3s %7s %10s %10s %10s "
      "%12s %14s\n",
      "res", "thr", "layers", "cedar", "mesh+cut", "cut only", "cedar lay/s", "cedar/mesh+cut");
  std::vector<std::string> ratio_lines;
  for (const auto& [res, cdr] : cdrs) {
    const Facts& f = facts[res];
    for (const int threads : thread_counts) {
      const auto c = reporter.summary(case_name("cedar", res, threads));
      const auto m = reporter.summary(case_name("mesh_cut", res, threads));
      const auto k = reporter.summary(case_name("cut_only", res, threads));
      std::printf("%4d %3d %7zu %10.1f %10.1f %10.1f %12.1f %14.3f\n", res, threads, f.layers,
                  c.median, m.median, k.median, static_cast<double>(f.layers) / (c.median * 1e-3),
                  c.median / m.median);
      char line[128];
      std::snprintf(line, sizeof line, "ratio time res=%d threads=%d %.3f", res, threads,
                    c.median / m.median);
      ratio_lines.emplace_back(line);
    }
    std::printf(
        "res %d: %zu contours (plane cut: %zu loops); worst certified bound %.4g mm; "
        "worst |area - exact| %.4g mm^2 (plane cut %.4g)\n",
        res, f.contours, f.loops, f.bound, f.area_error, f.loop_area_error);
    std::printf("res %d: memory held for the layers: CDR grid %.3f MB, mesh %.3f MB\n", res,
                static_cast<double>(f.cdr_bytes) / 1e6, static_cast<double>(f.mesh_bytes) / 1e6);
    char line[128];
    std::snprintf(line, sizeof line, "ratio memory res=%d %.3f", res,
                  static_cast<double>(f.cdr_bytes) / static_cast<double>(f.mesh_bytes));
    ratio_lines.emplace_back(line);
  }
  bench::print_foreign_load(foreign_cores);
  std::printf("\n");
  for (const std::string& l : ratio_lines) std::printf("%s\n", l.c_str());
  benchmark::Shutdown();
  return 0;
}
