// The cell-set distance kernel (SPEC §6.1) on the test ball of SPEC §8 (radius 5 mm, centre
// (8,8,8), domain [0,16]³) made a TIR at 1/σ_f ∈ {32, 64} cells per mm (to_tir, untimed), with
// coarsening k ∈ {1, 4} and the clip distance of a CDR with δ = 2σ (σ = k·σ_f), b = 8:
//   kernel  one CellSetDistance (the class of the 0 and +1 cells, as TIR → CDR uses for the
//           interior) built and run over the whole coarse grid (cell_set_distance);
//   to_cdr  the whole TIR → CDR conversion (two kernels and the quantisation).
// The repetitions of all cases are interleaved at random in one process; the table shows the
// median time, what the kernel did (coarse tiles computed densely, fine cells of their blocks) and
// the ratio of the medians 64 / 32 per k and thread count: for a cost that follows the band it is
// about 4 in 3-D (the band's area), for one that follows the volume 8.
//
//   build/bench/bench/cell_set_distance_bench [--res 32,64] [--k 1,4] [--threads 1,2] [--reps 5]
//                                             [--benchmark_... flags of Google Benchmark]

#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <tbb/task_arena.h>

#include "convert/cell_set_distance.hpp"
#include "test_ball.hpp"

namespace {

using namespace cedar;
using detail::CellSetDistance;

struct Input {
  int res = 0;
  double sigma_f = 0.0;
  Tir<3> tir;
};

struct Facts {
  std::int64_t mixed_tiles = 0, tiles = 0, block_cells = 0, band = 0;
  bool same_for_all_threads = true;
};

Quant quant_for(const Input& in, int k) {
  return Quant::from_delta(2 * in.sigma_f * k, bench::kBits);
}

double dmax_for(const Quant& q) {
  return q.rad(q.m).hi;
}

std::string case_name(const char* what, int res, int k, int threads) {
  return std::string(what) + "/res:" + std::to_string(res) + "/k:" + std::to_string(k) +
         "/threads:" + std::to_string(threads);
}

constexpr detail::ValueClass kNotInterior{0, std::numeric_limits<std::int32_t>::max()};

/// Coarse cells with 0 < S < S_clip (0 < D < Dmax); padding cells of edge tiles are not counted.
std::int64_t band_cells(const Grid<3>& grid, std::int64_t clip) {
  const Index<3> counts = grid.tile_counts(), size = grid.size();
  std::array<std::int32_t, Grid<3>::kTileCells> values{};
  std::int64_t band = 0;
  for (std::int64_t z = 0; z < counts[2]; ++z)
    for (std::int64_t y = 0; y < counts[1]; ++y)
      for (std::int64_t x = 0; x < counts[0]; ++x) {
        const Index<3> t{{x, y, z}};
        if (grid.tile_uniform(t)) {
          const std::int32_t s = grid.tile_value(t);
          if (s <= 0 || s >= clip) continue;
        }
        grid.read_tile(t, values);
        for (int c = 0; c < Grid<3>::kTileCells; ++c) {
          const bool inside = 8 * x + (c & 7) < size[0] && 8 * y + ((c >> 3) & 7) < size[1] &&
                              8 * z + (c >> 6) < size[2];
          const std::int32_t s = values[static_cast<std::size_t>(c)];
          band += inside && s > 0 && s < clip;
        }
      }
  return band;
}

void BM_kernel(benchmark::State& state, const Input* in, int k, int threads) {
  const double dmax = dmax_for(quant_for(*in, k));
  for (auto _ : state) {
    tbb::task_arena arena(threads);
    Grid<3> grid;
    arena.execute([&] {
      const CellSetDistance<3> kernel(in->tir, kNotInterior, k, dmax);
      grid = detail::cell_set_distance<3>(kernel);
    });
    benchmark::DoNotOptimize(grid);
  }
}

void BM_to_cdr(benchmark::State& state, const Input* in, int k, int threads) {
  const Quant q = quant_for(*in, k);
  ConvertOptions options;
  options.exec.threads = threads;
  for (auto _ : state) {
    Cdr<3> cdr = to_cdr<3>(in->tir, k, q, options);
    benchmark::DoNotOptimize(cdr.grid);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<int> resolutions, ks, thread_counts;
  int reps = 5;
  try {
    resolutions =
        bench::parse_int_list(bench::take_option(args, "--res", "32,64"), "--res", 1, 128);
    ks = bench::parse_int_list(bench::take_option(args, "--k", "1,4"), "--k", 1, 64);
    thread_counts =
        bench::parse_int_list(bench::take_option(args, "--threads", "1,2"), "--threads", 1, 256);
    reps = bench::parse_int_list(bench::take_option(args, "--reps", "5"), "--reps", 1, 1000)[0];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cell_set_distance_bench: %s\n", e.what());
    return 2;
  }
  bench::default_benchmark_flags(args, reps);
  std::printf(
      "cell_set_distance_bench: SPEC 6.1 kernel on the test ball (r = 5 mm, c = (8,8,8), "
      "[0,16]^3) as a TIR at 1/sigma_f = res, coarsening k, clip = rad(m) of delta = 2 k sigma_f, "
      "b = %d\n",
      bench::kBits);
  std::printf("hardware threads %u\n", std::thread::hardware_concurrency());

  std::map<int, Input> inputs;
  std::map<std::pair<int, int>, Facts> facts;
  for (const int res : resolutions) {
    if (inputs.count(res)) continue;
    Input& in = inputs[res];
    const bench::TestBall ball = bench::make_test_ball(res);
    in.res = res;
    in.sigma_f = ball.sigma;
    in.tir = to_tir<3>(ball.shape, ball.frame);
    for (const int k : ks) {
      // Untimed: what the kernel does, and that every thread count gives the same grid.
      Facts& f = facts[{res, k}];
      const Quant q = quant_for(in, k);
      const CellSetDistance<3> kernel(in.tir, kNotInterior, k, dmax_for(q));
      const Grid<3> first =
          detail::cell_set_distance<3>(kernel, Exec{.threads = thread_counts.front()});
      for (const int threads : thread_counts)
        f.same_for_all_threads =
            f.same_for_all_threads &&
            detail::cell_set_distance<3>(kernel, Exec{.threads = threads}) == first;
      const Index<3> tiles = first.tile_counts();
      const std::int64_t side = kernel.block_side() * k + 2 * kernel.apron();
      const std::int64_t blocks = 8 / kernel.block_side();
      for (std::int64_t z = 0; z < tiles[2]; ++z)
        for (std::int64_t y = 0; y < tiles[1]; ++y)
          for (std::int64_t x = 0; x < tiles[0]; ++x) {
            const Index<3> t{{x, y, z}};
            ++f.tiles;
            if (kernel.tile_kind(t) == CellSetDistance<3>::Kind::mixed) {
              ++f.mixed_tiles;
              f.block_cells += blocks * blocks * blocks * side * side * side;
            }
          }
      f.band = band_cells(first, kernel.clip());
      for (const int threads : thread_counts) {
        for (const char* what : {"kernel", "to_cdr"}) {
          benchmark::RegisterBenchmark(case_name(what, res, k, threads).c_str(),
                                       what[0] == 'k' ? BM_kernel : BM_to_cdr, &in, k, threads)
              ->Iterations(1)
              ->UseRealTime()
              ->Unit(benchmark::kMillisecond);
        }
      }
    }
  }

  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
  bench::TimeReporter reporter;
  const bench::ForeignLoad foreign;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double foreign_cores = foreign.cores();

  std::printf("\n%4s %2s %3s %7s %10s %17s %10s %17s %12s %14s %11s\n", "res", "k", "thr", "N",
              "kernel ms", "(min-max)", "to_cdr ms", "(min-max)", "dense tiles", "block cells",
              "band cells");
  for (const int k : ks) {
    for (const int threads : thread_counts) {
      for (const auto& [res, in] : inputs) {
        const Facts& f = facts.at({res, k});
        const auto a = reporter.summary(case_name("kernel", res, k, threads));
        const auto b = reporter.summary(case_name("to_cdr", res, k, threads));
        char sa[40], sb[40];
        std::snprintf(sa, sizeof sa, "(%.1f-%.1f)", a.min, a.max);
        std::snprintf(sb, sizeof sb, "(%.1f-%.1f)", b.min, b.max);
        std::printf("%4d %2d %3d %7lld %10.1f %17s %10.1f %17s %5lld/%-6lld %14lld %11lld\n", res,
                    k, threads, static_cast<long long>(in.tir.frame.size[0] / k), a.median, sa,
                    b.median, sb, static_cast<long long>(f.mixed_tiles),
                    static_cast<long long>(f.tiles), static_cast<long long>(f.block_cells),
                    static_cast<long long>(f.band));
      }
    }
  }
  if (resolutions.size() >= 2) {
    const int lo = resolutions.front(), hi = resolutions.back();
    std::printf("\ntime ratio res %d / res %d (medians; band ~ x%.0f, volume x%.0f):\n", hi, lo,
                static_cast<double>(hi) * hi / (static_cast<double>(lo) * lo),
                static_cast<double>(hi) * hi * hi / (static_cast<double>(lo) * lo * lo));
    for (const int k : ks) {
      for (const int threads : thread_counts) {
        const double ka = reporter.summary(case_name("kernel", hi, k, threads)).median /
                          reporter.summary(case_name("kernel", lo, k, threads)).median;
        const double ca = reporter.summary(case_name("to_cdr", hi, k, threads)).median /
                          reporter.summary(case_name("to_cdr", lo, k, threads)).median;
        const Facts &fl = facts.at({lo, k}), &fh = facts.at({hi, k});
        std::printf(
            "  k %d, %d thread(s): kernel %.2f, to_cdr %.2f (block cells %.2f, band cells %.2f)\n",
            k, threads, ka, ca,
            static_cast<double>(fh.block_cells) / static_cast<double>(fl.block_cells),
            static_cast<double>(fh.band) / static_cast<double>(fl.band));
      }
    }
  }
  std::printf(
      "(medians of %zu interleaved repetitions of one run each; dense tiles = coarse tiles the "
      "kernel computes cell by cell (the others are decided from fine-tile class flags); block "
      "cells = fine cells of their dense blocks; band cells = coarse cells with 0 < D < clip)\n",
      reporter.summary(case_name("kernel", resolutions.front(), ks.front(), thread_counts.front()))
          .count);
  bool ok = true;
  for (const auto& [key, f] : facts) {
    std::printf("res %d k %d: result %s for every thread count\n", key.first, key.second,
                f.same_for_all_threads ? "identical" : "DIFFERENT");
    ok = ok && f.same_for_all_threads;
  }
  bench::print_foreign_load(foreign_cores);
  benchmark::Shutdown();
  return ok ? 0 : 1;
}
