// to_cdr on the test ball of SPEC §8 (radius 5 mm, centre (8,8,8), domain [0,16]³, exterior
// surround) at 1/σ ∈ {16, 32, 64} cells per mm, δ = 2σ, b = 8 (m = 127), on 1 and 2 threads
// (ConvertOptions::threads: a oneTBB arena of that size). The repetitions of all cases are
// interleaved at random in one process; the table shows the median time and, per resolution, what
// the conversion did and produced: interval evaluations on single cells and on blocks
// (ConvertStats), band cells (|u| < m), bytes in memory (Grid::memory_bytes) and in the native
// file (encode_native) in total and per band cell, and the 2-thread speed-up (ratio of medians).
//
//   build/bench/bench/convert_bench [--res 16,32,64] [--threads 1,2] [--reps 7]
//                                   [--benchmark_... flags of Google Benchmark]

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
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

/// What one conversion of a resolution gives (the same for every thread count).
struct Facts {
  ConvertStats stats;
  std::int64_t band = 0;
  std::int64_t dense_tiles = 0, tiles = 0;
  std::size_t memory = 0, file = 0;
  std::int32_t surround = 0;
  bool same_for_all_threads = true;
};

std::string case_name(int res, int threads) {
  return "to_cdr/res:" + std::to_string(res) + "/threads:" + std::to_string(threads);
}

/// Conversions per repetition: about the same work at every resolution (≥ 1).
int iterations_for(int res) {
  return std::max(1, 64 / res);
}

void BM_to_cdr(benchmark::State& state, const TestBall* ball, int threads) {
  ConvertOptions options;
  options.exec.threads = threads;
  std::vector<Cdr<3>> results(static_cast<std::size_t>(state.max_iterations));
  std::size_t k = 0;
  for (auto _ : state) {
    // Assigned to a slot that is still empty: freeing the images is not timed.
    results[k++] = to_cdr<3>(ball->shape, ball->frame, ball->quant, options);
    benchmark::DoNotOptimize(results[k - 1].grid);
  }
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
    std::fprintf(stderr, "convert_bench: %s\n", e.what());
    return 2;
  }
  bench::default_benchmark_flags(args, reps);
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;

  std::printf(
      "convert_bench: to_cdr of the test ball (SPEC §8: r = 5 mm, c = (8,8,8), [0,16]^3),"
      " delta = 2 sigma, b = %d\n",
      bench::kBits);
  std::printf("hardware threads %u\n", std::thread::hardware_concurrency());

  // One untimed conversion per case: the facts of each resolution (checked to be the same for
  // every thread count, as SPEC §4 requires) and a warm-up.
  std::map<int, TestBall> balls;
  std::map<int, Facts> facts;
  for (const int res : resolutions) {
    if (balls.count(res)) continue;
    TestBall& ball = balls.emplace(res, bench::make_test_ball(res)).first->second;
    Facts& f = facts[res];
    Cdr<3> first;
    for (std::size_t t = 0; t < thread_counts.size(); ++t) {
      ConvertOptions options;
      options.exec.threads = thread_counts[t];
      Converted<Cdr<3>> made = to_cdr_with_stats<3>(ball.shape, ball.frame, ball.quant, options);
      Cdr<3>& cdr = made.image;
      const ConvertStats& stats = made.stats;
      if (t == 0) {
        f.stats = stats;
        f.band = bench::band_cells(cdr);
        f.dense_tiles = cdr.grid.dense_tiles();
        f.tiles = cdr.grid.tile_count();
        f.memory = cdr.grid.memory_bytes();
        f.file = encode_native(cdr, "test ball").size();
        f.surround = cdr.surround;
        first = std::move(cdr);
      } else {
        f.same_for_all_threads = f.same_for_all_threads && cdr == first &&
                                 stats.cell_evaluations == f.stats.cell_evaluations &&
                                 stats.block_evaluations == f.stats.block_evaluations;
      }
    }
    for (const int threads : thread_counts) {
      benchmark::RegisterBenchmark(case_name(res, threads).c_str(), BM_to_cdr, &ball, threads)
          ->Iterations(iterations_for(res))
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }

  bench::TimeReporter reporter;
  const bench::ForeignLoad foreign;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double foreign_cores = foreign.cores();

  std::printf("\n%4s %5s %3s %9s %17s %11s %10s %6s %10s %11s %6s %10s %6s %8s\n", "res", "N",
              "thr", "median ms", "(min-max)", "cell evals", "block evl", "/band", "band cells",
              "memory B", "B/band", "file B", "b/band", "speed-up");
  for (const auto& [res, ball] : balls) {
    const Facts& f = facts.at(res);
    const double t1 = reporter.summary(case_name(res, thread_counts.front())).median;
    for (const int threads : thread_counts) {
      const bench::TimeReporter::Summary s = reporter.summary(case_name(res, threads));
      const double band = static_cast<double>(f.band);
      char spread[40], speedup[16] = "";
      std::snprintf(spread, sizeof spread, "(%.1f-%.1f)", s.min, s.max);
      if (threads != thread_counts.front())
        std::snprintf(speedup, sizeof speedup, "%.2fx", t1 / s.median);
      std::printf(
          "%4d %5lld %3d %9.1f %17s %11lld %10lld %6.2f %10lld %11zu %6.2f %10zu %6.2f %8s\n", res,
          static_cast<long long>(ball.frame.size[0]), threads, s.median, spread,
          static_cast<long long>(f.stats.cell_evaluations),
          static_cast<long long>(f.stats.block_evaluations),
          static_cast<double>(f.stats.cell_evaluations + f.stats.block_evaluations) / band,
          static_cast<long long>(f.band), f.memory, static_cast<double>(f.memory) / band, f.file,
          8.0 * static_cast<double>(f.file) / band, speedup);
    }
  }
  std::printf(
      "(medians of %zu interleaved repetitions per case; a repetition times max(1, 64/res) "
      "conversions, shown per conversion; speed-up = median on %d thread(s) / this row's)\n",
      reporter.summary(case_name(resolutions.front(), thread_counts.front())).count,
      thread_counts.front());
  std::printf(
      "/band = (cell + block evaluations) per band cell; band cells = |u| < m (m = 127); "
      "memory = Grid::memory_bytes(); file = encode_native(...).size() (header + zstd)\n");
  for (const auto& [res, f] : facts) {
    std::printf(
        "res %d: %lld of %lld tiles dense, surround %+d, result %s for every thread count\n", res,
        static_cast<long long>(f.dense_tiles), static_cast<long long>(f.tiles), f.surround,
        f.same_for_all_threads ? "identical" : "DIFFERENT");
  }
  bench::print_foreign_load(foreign_cores);
  benchmark::Shutdown();
  bool ok = true;
  for (const auto& [res, f] : facts) ok = ok && f.same_for_all_threads;
  return ok ? 0 : 1;
}
