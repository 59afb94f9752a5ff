// SPEC §5 and issue "CDR semantics": check_consistent (and check_maximal) on the test ball at
// 1/σ = 32 and 64 (δ = 2σ, b = 8) in one run, interleaved, with the time ratio 64 / 32. The
// checks scan only the tiles near the boundary, so the cost should follow the band (×4 per
// halving of σ in 3-D), not the volume (×8).
//
//   build/release/bench/check_consistent_bench [--repetitions=N] [--threads=T]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "cedar/properties.hpp"
#include "test_ball.hpp"

int main(int argc, char** argv) {
  int repetitions = 5, threads = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--repetitions=", 14) == 0) repetitions = std::atoi(argv[i] + 14);
    if (std::strncmp(argv[i], "--threads=", 10) == 0) threads = std::atoi(argv[i] + 10);
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  const int resolutions[2] = {32, 64};
  std::vector<cedar::Cdr<3>> images;
  std::vector<std::int64_t> band;
  for (const int res : resolutions) {
    const cedar::bench::TestBall ball = cedar::bench::make_test_ball(res);
    images.push_back(cedar::to_cdr<3>(ball.shape, ball.frame, ball.quant));
    band.push_back(cedar::bench::band_cells(images.back()));
  }
  std::vector<double> consistent[2], maximal[2];
  cedar::PropertyReport last[2][2];
  for (int rep = 0; rep < repetitions; ++rep) {
    for (int j = 0; j < 2; ++j) {
      const int k = rep % 2 ? 1 - j : j;  // alternate the order of the resolutions
      auto t0 = std::chrono::steady_clock::now();
      last[k][0] = cedar::check_consistent<3>(images[static_cast<std::size_t>(k)]);
      auto t1 = std::chrono::steady_clock::now();
      last[k][1] = cedar::check_maximal<3>(images[static_cast<std::size_t>(k)]);
      auto t2 = std::chrono::steady_clock::now();
      consistent[k].push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      maximal[k].push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "check_consistent / check_maximal on the test ball, delta = 2 sigma, b = 8, %d thread(s), "
      "median of %d\n",
      threads, repetitions);
  std::printf("%6s %12s %16s %16s %16s %12s %12s\n", "res", "band cells", "consistent ms",
              "violated", "maximal ms", "improvable", "mean slack");
  for (int k = 0; k < 2; ++k) {
    std::printf("%6d %12lld %16.1f %16lld %16.1f %12lld %12.3f\n", resolutions[k],
                static_cast<long long>(band[static_cast<std::size_t>(k)]), median(consistent[k]),
                static_cast<long long>(last[k][0].violated), median(maximal[k]),
                static_cast<long long>(last[k][1].improvable), last[k][1].mean_slack);
  }
  std::printf("ratio check_consistent 64/32 %.2f (band 64/32 %.2f; the volume would give 8)\n",
              median(consistent[1]) / median(consistent[0]),
              static_cast<double>(band[1]) / static_cast<double>(band[0]));
  std::printf("ratio check_maximal 64/32 %.2f\n", median(maximal[1]) / median(maximal[0]));
  return 0;
}
