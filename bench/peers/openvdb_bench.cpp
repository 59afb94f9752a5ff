// cedar's to_cdr against OpenVDB's tools::createLevelSetSphere on the test ball of SPEC §8
// (radius 5 mm, centre (8,8,8) mm, domain [0,16]³) at the same σ = 1/res mm, in one process, the
// repetitions of all cases interleaved at random; printed as ratios cedar / OpenVDB:
//
//   time    to_cdr (δ = 2σ, b = 8) vs createLevelSetSphere<FloatGrid>(5, (8,8,8), σ, halfWidth 2),
//           each in a oneTBB arena of the same size (1 thread for the goal; 2 as extra lines);
//   memory  Grid::memory_bytes() vs FloatGrid::memUsage();
//   file    encode_native(...).size() vs a .vdb written by io::File with setSaveFloatAsHalf(true)
//           and the default compression (Blosc + active mask) to a temporary directory.
//
// Per band cell: cedar's band is |u| < m, OpenVDB's its active voxels (|d| < 2σ). OpenVDB samples
// the distance at the nodes i·σ, cedar at the cell centres (i + ½)·σ: the same ball at the same σ
// over the same domain is the fair comparison, not the same sample positions.
//
//   build/bench/bench/openvdb_bench [--res 16,32,64] [--threads 1,2] [--reps 7]
//                                   [--benchmark_... flags of Google Benchmark]

#include <benchmark/benchmark.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <tbb/task_arena.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cedar/io/native.hpp"
#include "test_ball.hpp"

namespace {

using namespace cedar;
using cedar::bench::TestBall;

constexpr float kHalfWidth = 2.0f;  // voxels: OpenVDB's band |d| < 2σ, cedar's δ = 2σ

struct Sizes {
  std::int64_t band = 0;     // cedar: |u| < m; OpenVDB: active voxels
  std::uint64_t memory = 0;  // bytes
  std::uint64_t file = 0;    // bytes
};

std::string case_name(const char* who, int res, int threads) {
  return std::string(who) + "/res:" + std::to_string(res) + "/threads:" + std::to_string(threads);
}

int iterations_for(int res) {
  return std::max(1, 64 / res);
}

openvdb::FloatGrid::Ptr openvdb_sphere(double sigma) {
  return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      5.0f, openvdb::Vec3f(8.0f, 8.0f, 8.0f), static_cast<float>(sigma), kHalfWidth);
}

void BM_openvdb(benchmark::State& state, const TestBall* ball, int threads) {
  tbb::task_arena arena(threads);
  arena.initialize();
  std::vector<openvdb::FloatGrid::Ptr> grids(static_cast<std::size_t>(state.max_iterations));
  std::size_t k = 0;
  for (auto _ : state) {
    // Into a slot that is still empty: freeing the grids is not timed.
    arena.execute([&] { grids[k++] = openvdb_sphere(ball->sigma); });
    benchmark::DoNotOptimize(grids[k - 1].get());
  }
}

void BM_cedar(benchmark::State& state, const TestBall* ball, int threads) {
  ConvertOptions options;
  options.exec.threads = threads;  // to_cdr makes its own arena of this size (part of its cost)
  std::vector<Cdr<3>> results(static_cast<std::size_t>(state.max_iterations));
  std::size_t k = 0;
  for (auto _ : state) {
    results[k++] = to_cdr<3>(ball->shape, ball->frame, ball->quant, options);
    benchmark::DoNotOptimize(results[k - 1].grid);
  }
}

/// OpenVDB's sizes: active voxels, memUsage, and the half-float file written to `dir`.
Sizes openvdb_sizes(const TestBall& ball, const std::filesystem::path& dir) {
  openvdb::FloatGrid::Ptr grid = openvdb_sphere(ball.sigma);
  grid->setName("ball");
  grid->setSaveFloatAsHalf(true);
  const std::filesystem::path path = dir / ("ball_res" + std::to_string(ball.res) + ".vdb");
  {
    openvdb::io::File file(path.string());  // default compression: Blosc (when built in) + mask
    file.write(openvdb::GridCPtrVec{grid});
    file.close();
  }
  Sizes s;
  s.band = static_cast<std::int64_t>(grid->activeVoxelCount());
  s.memory = grid->memUsage();
  s.file = std::filesystem::file_size(path);
  std::filesystem::remove(path);
  return s;
}

Sizes cedar_sizes(const TestBall& ball) {
  ConvertOptions options;
  options.exec.threads = 1;
  const Cdr<3> cdr = to_cdr<3>(ball.shape, ball.frame, ball.quant, options);
  Sizes s;
  s.band = bench::band_cells(cdr);
  s.memory = cdr.grid.memory_bytes();
  s.file = encode_native(cdr, "test ball").size();
  return s;
}

const char* verdict(double ratio, double goal) {
  return ratio <= goal ? "met" : "NOT met";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<int> resolutions, thread_counts;
  int reps = 7;
  try {
    resolutions =
        bench::parse_int_list(bench::take_option(args, "--res", "16,32,64"), "--res", 1, 128);
    thread_counts =
        bench::parse_int_list(bench::take_option(args, "--threads", "1,2"), "--threads", 1, 256);
    reps = bench::parse_int_list(bench::take_option(args, "--reps", "7"), "--reps", 1, 1000)[0];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openvdb_bench: %s\n", e.what());
    return 2;
  }
  bench::default_benchmark_flags(args, reps);
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
  openvdb::initialize();

  std::printf(
      "openvdb_bench: the test ball (SPEC §8: r = 5 mm, c = (8,8,8), [0,16]^3) at the same "
      "sigma = 1/res mm\n");
  std::printf("  cedar:   to_cdr, cell centres (i+1/2) sigma, delta = 2 sigma, b = %d\n",
              bench::kBits);
  std::printf(
      "  OpenVDB %s: createLevelSetSphere<FloatGrid>, nodes i sigma, halfWidth = %.0f "
      "voxels\n",
      openvdb::getLibraryAbiVersionString(), static_cast<double>(kHalfWidth));
  std::printf(
      "  same ball, same sigma, same domain (the sample positions differ by half a cell: "
      "that is each library's convention, and the fair comparison)\n");
  std::printf("hardware threads %u\n", std::thread::hardware_concurrency());

  // Sizes (deterministic; also the warm-up of both libraries) and the timed cases.
  std::filesystem::path dir;
  {
    std::string tmpl = (std::filesystem::temp_directory_path() / "openvdb_bench.XXXXXX").string();
    if (!mkdtemp(tmpl.data())) {
      std::perror("openvdb_bench: mkdtemp");
      return 1;
    }
    dir = tmpl;
  }
  std::map<int, TestBall> balls;
  std::map<int, std::pair<Sizes, Sizes>> sizes;  // cedar, OpenVDB
  for (const int res : resolutions) {
    if (balls.count(res)) continue;
    TestBall& ball = balls.emplace(res, bench::make_test_ball(res)).first->second;
    sizes[res] = {cedar_sizes(ball), openvdb_sizes(ball, dir)};
    for (const int threads : thread_counts) {
      using Fn = void (*)(benchmark::State&, const TestBall*, int);
      const std::pair<const char*, Fn> contenders[] = {{"openvdb", &BM_openvdb},
                                                       {"cedar", &BM_cedar}};
      for (const auto& [who, fn] : contenders) {
        benchmark::RegisterBenchmark(case_name(who, res, threads).c_str(), fn, &ball, threads)
            ->Iterations(iterations_for(res))
            ->UseRealTime()
            ->MeasureProcessCPUTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
  std::filesystem::remove_all(dir);

  bench::TimeReporter reporter;
  const bench::ForeignLoad foreign;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double foreign_cores = foreign.cores();

  // ---- the human tables ----
  std::printf("\ntime (ms, median and range of the interleaved repetitions; per build)\n");
  std::printf("%4s %3s %10s %19s %10s %19s %14s\n", "res", "thr", "OpenVDB", "(min-max)", "cedar",
              "(min-max)", "cedar/OpenVDB");
  std::map<std::pair<int, int>, double> time_ratio;
  for (const auto& [res, ball] : balls) {
    for (const int threads : thread_counts) {
      const auto v = reporter.summary(case_name("openvdb", res, threads));
      const auto c = reporter.summary(case_name("cedar", res, threads));
      char vs[40], cs[40];
      std::snprintf(vs, sizeof vs, "(%.2f-%.2f)", v.min, v.max);
      std::snprintf(cs, sizeof cs, "(%.2f-%.2f)", c.min, c.max);
      time_ratio[{res, threads}] = c.median / v.median;
      std::printf("%4d %3d %10.2f %19s %10.2f %19s %14.3f\n", res, threads, v.median, vs, c.median,
                  cs, c.median / v.median);
    }
  }
  // CPU time of the whole process per call (MeasureProcessCPUTime): on a shared machine the wall
  // time mostly measures the other processes; CPU seconds do not.
  std::printf("\nCPU time (ms of process CPU per call, median of the interleaved repetitions)\n");
  std::printf("%4s %3s %10s %10s %14s\n", "res", "thr", "OpenVDB", "cedar", "cedar/OpenVDB");
  std::map<std::pair<int, int>, double> cpu_ratio;
  for (const auto& [res, ball] : balls) {
    for (const int threads : thread_counts) {
      const auto v = reporter.summary(case_name("openvdb", res, threads), true);
      const auto c = reporter.summary(case_name("cedar", res, threads), true);
      cpu_ratio[{res, threads}] = c.median / v.median;
      std::printf("%4d %3d %10.2f %10.2f %14.3f\n", res, threads, v.median, c.median,
                  c.median / v.median);
    }
  }
  std::printf(
      "\nmemory and files (OpenVDB band = active voxels, cedar band = cells with |u| < m)\n");
  std::printf("%4s %11s %11s %9s %8s %9s %8s %8s %10s %9s %8s %9s %8s\n", "res", "band VDB",
              "band cedar", "mem VDB", "B/band", "mem cedar", "B/band", "ratio", "file VDB",
              "bits/band", "file cdr", "bits/band", "ratio");
  for (const auto& [res, s] : sizes) {
    const auto& [c, v] = s;
    auto per = [](std::uint64_t bytes, std::int64_t band, double unit) {
      return unit * static_cast<double>(bytes) / static_cast<double>(band);
    };
    std::printf("%4d %11lld %11lld %9llu %8.2f %9llu %8.2f %8.3f %10llu %9.2f %8llu %9.2f %8.3f\n",
                res, static_cast<long long>(v.band), static_cast<long long>(c.band),
                static_cast<unsigned long long>(v.memory), per(v.memory, v.band, 1.0),
                static_cast<unsigned long long>(c.memory), per(c.memory, c.band, 1.0),
                static_cast<double>(c.memory) / static_cast<double>(v.memory),
                static_cast<unsigned long long>(v.file), per(v.file, v.band, 8.0),
                static_cast<unsigned long long>(c.file), per(c.file, c.band, 8.0),
                static_cast<double>(c.file) / static_cast<double>(v.file));
  }
  std::printf(
      "(ratios of totals for the same ball; VDB file = half float, default compression; "
      "cedar file = native .cedar, header + zstd)\n");
  bench::print_foreign_load(foreign_cores);
  std::printf("\n");

  // ---- the machine-readable lines ----
  for (const auto& [res, s] : sizes) {
    const auto& [c, v] = s;
    for (const int threads : thread_counts) {
      if (threads == 1) {
        std::printf("ratio time res=%d %.3f\n", res, time_ratio.at({res, threads}));
        std::printf("ratio cpu res=%d %.3f\n", res, cpu_ratio.at({res, threads}));
      } else {
        std::printf("ratio time res=%d threads=%d %.3f\n", res, threads,
                    time_ratio.at({res, threads}));
        std::printf("ratio cpu res=%d threads=%d %.3f\n", res, threads,
                    cpu_ratio.at({res, threads}));
      }
    }
    std::printf("ratio memory res=%d %.3f\n", res,
                static_cast<double>(c.memory) / static_cast<double>(v.memory));
    std::printf("ratio file res=%d %.3f\n", res,
                static_cast<double>(c.file) / static_cast<double>(v.file));
  }
  if (sizes.count(64)) {
    const auto& [c, v] = sizes.at(64);
    const double memory = static_cast<double>(c.memory) / static_cast<double>(v.memory);
    const double file = static_cast<double>(c.file) / static_cast<double>(v.file);
    const bool one_thread = time_ratio.count({64, 1}) != 0;
    if (one_thread) std::printf("ratio time %.3f\n", time_ratio.at({64, 1}));
    if (one_thread) std::printf("ratio cpu %.3f\n", cpu_ratio.at({64, 1}));
    std::printf("ratio memory %.3f\n", memory);
    std::printf("ratio file %.3f\n", file);
    std::printf("\ngoals at res 64 (cedar / OpenVDB):\n");
    if (one_thread) {
      std::printf("  time on 1 thread <= 0.50: %.3f %s (wall), %.3f %s (CPU)\n",
                  time_ratio.at({64, 1}), verdict(time_ratio.at({64, 1}), 0.5),
                  cpu_ratio.at({64, 1}), verdict(cpu_ratio.at({64, 1}), 0.5));
    } else {
      std::printf("  time on 1 thread: not measured (add 1 to --threads)\n");
    }
    std::printf("  memory <= 0.25: %.3f %s\n", memory, verdict(memory, 0.25));
    std::printf("  file <= 0.35 (OpenVDB half-float file): %.3f %s\n", file, verdict(file, 0.35));
  } else {
    std::printf("(the goals are stated at res 64, which this run did not measure)\n");
  }
  benchmark::Shutdown();
  return 0;
}
