#pragma once
// What the conversion benchmarks (convert_bench, peers/openvdb_bench) share: the test ball of
// SPEC §8 (centre (8,8,8) mm, radius 5 mm, domain [0,16]³, origin 0, exterior surround) at
// 1/σ = res cells per mm with δ = 2σ and b = 8, the count of its narrow-band cells (|u| < m),
// the command-line helpers and a reporter that keeps every repetition's time.

#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/convert.hpp"
#include "cedar/scene.hpp"

namespace cedar::bench {

inline constexpr const char* kTestBallScene =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";
inline constexpr int kBits = 8;  ///< b: m = 127

/// The test ball at 1/σ = res, ready for to_cdr.
struct TestBall {
  int res = 0;
  double sigma = 0.0;
  Shape<3> shape;
  Frame<3> frame;
  Quant quant;
};

inline TestBall make_test_ball(int res) {
  Scene<3> scene = parse_scene_as<3>(kTestBallScene, "test ball");
  const double sigma = 1.0 / res;
  Frame<3> frame = frame_covering<3>(*scene.domain, sigma);
  return TestBall{res, sigma, std::move(scene.shape), frame, Quant::from_delta(2 * sigma, kBits)};
}

/// Cells of the grid with |u| < m (SPEC §8 (a): the non-trivial cells). Padding cells of edge
/// tiles are not counted.
inline std::int64_t band_cells(const Cdr<3>& cdr) {
  const Grid<3>& grid = cdr.grid;
  const std::int32_t m = cdr.quant.m;
  const Index<3> counts = grid.tile_counts(), size = grid.size();
  constexpr int side = Grid<3>::kTileSide;
  std::array<std::int32_t, Grid<3>::kTileCells> values{};
  std::int64_t band = 0;
  for (std::int64_t z = 0; z < counts[2]; ++z) {
    for (std::int64_t y = 0; y < counts[1]; ++y) {
      for (std::int64_t x = 0; x < counts[0]; ++x) {
        const Index<3> t{{x, y, z}};
        const std::int64_t ex = std::min<std::int64_t>(side, size[0] - x * side),
                           ey = std::min<std::int64_t>(side, size[1] - y * side),
                           ez = std::min<std::int64_t>(side, size[2] - z * side);
        if (grid.tile_uniform(t)) {
          const std::int32_t u = grid.tile_value(t);
          if (u > -m && u < m) band += ex * ey * ez;
          continue;
        }
        grid.read_tile(t, values);
        for (std::int64_t k = 0; k < ez; ++k) {
          for (std::int64_t j = 0; j < ey; ++j) {
            for (std::int64_t i = 0; i < ex; ++i) {
              const std::int32_t u = values[static_cast<std::size_t>(i + side * (j + side * k))];
              band += u > -m && u < m;
            }
          }
        }
      }
    }
  }
  return band;
}

// ---- command line ------------------------------------------------------------------------------

/// Removes "--name VALUE" or "--name=VALUE" from args (args[0] is the program) and returns VALUE.
inline std::string take_option(std::vector<char*>& args, const char* name,
                               const std::string& fallback) {
  const std::size_t len = std::strlen(name);
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (std::strncmp(args[i], name, len) != 0) continue;
    if (args[i][len] == '=') {
      std::string value = args[i] + len + 1;
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i));
      return value;
    }
    if (args[i][len] == '\0') {
      if (i + 1 >= args.size()) throw std::runtime_error(std::string(name) + ": needs a value");
      std::string value = args[i + 1];
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i),
                 args.begin() + static_cast<std::ptrdiff_t>(i + 2));
      return value;
    }
  }
  return fallback;
}

/// "16,32,64" → {16, 32, 64}; every entry must be a whole number in [lo, hi].
inline std::vector<int> parse_int_list(const std::string& text, const char* what, int lo, int hi) {
  std::vector<int> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, end - pos);
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || value < lo || value > hi) {
      throw std::runtime_error(std::string(what) + ": expected a comma-separated list of whole " +
                               "numbers in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                               "], got \"" + text + "\"");
    }
    out.push_back(value);
    pos = end + 1;
  }
  return out;
}

/// How much CPU other processes used while the benchmarks ran (the machine may be shared): busy
/// time of all CPUs in /proc/stat (steal included) minus this process's CPU time, per wall second.
class ForeignLoad {
 public:
  ForeignLoad() : busy_(busy_seconds()), own_(own_seconds()), wall_(now()) {}
  /// Average foreign cores since construction; negative when /proc/stat is unreadable.
  double cores() const {
    const double busy = busy_seconds();
    if (busy < 0 || busy_ < 0) return -1.0;
    const double wall = std::chrono::duration<double>(now() - wall_).count();
    return std::max(0.0, (busy - busy_) - (own_seconds() - own_)) / wall;
  }

 private:
  static std::chrono::steady_clock::time_point now() { return std::chrono::steady_clock::now(); }
  static double busy_seconds() {
    std::ifstream in("/proc/stat");
    std::string cpu;
    double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
    if (!(in >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal) ||
        cpu != "cpu")
      return -1.0;
    return (user + nice + system + irq + softirq + steal) /
           static_cast<double>(sysconf(_SC_CLK_TCK));
  }
  static double own_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
    return sec(u.ru_utime) + sec(u.ru_stime);
  }
  double busy_, own_;
  std::chrono::steady_clock::time_point wall_;
};

/// "foreign load 0.02 cores during the timed runs (quiet)".
inline void print_foreign_load(double cores) {
  if (cores < 0) {
    std::printf("foreign load: unknown (/proc/stat unreadable)\n");
    return;
  }
  std::printf(
      "foreign load %.2f cores on average during the timed runs (%s)\n", cores,
      cores < 0.15 ? "quiet" : "DISTURBED: other processes were running; re-run for clean numbers");
}

// ---- timing ------------------------------------------------------------------------------------

/// Keeps every repetition's real time per iteration (in the benchmarks' unit) by name, so that the
/// medians and spreads can be printed after all (interleaved) runs.
/// Colours only on a terminal (a reporter passed to RunSpecifiedBenchmarks does not see
/// --benchmark_color).
class TimeReporter : public benchmark::ConsoleReporter {
 public:
  TimeReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_Defaults : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      times_[r.run_name.function_name].push_back(r.GetAdjustedRealTime());
      cpu_times_[r.run_name.function_name].push_back(r.GetAdjustedCPUTime());
    }
  }
  struct Summary {
    double median = std::numeric_limits<double>::quiet_NaN(), min = median, max = median;
    std::size_t count = 0;
  };
  /// Real time per iteration, or with cpu = true the CPU time (all threads of the process when
  /// the benchmark asks for MeasureProcessCPUTime; the fair measure on a shared machine).
  Summary summary(const std::string& name, bool cpu = false) const {
    Summary s;
    const auto& table = cpu ? cpu_times_ : times_;
    const auto it = table.find(name);
    if (it == table.end() || it->second.empty()) return s;  // filtered out or failed
    std::vector<double> v = it->second;
    std::sort(v.begin(), v.end());
    const std::size_t k = v.size();
    s.median = k % 2 ? v[k / 2] : (v[k / 2 - 1] + v[k / 2]) / 2;
    s.min = v.front();
    s.max = v.back();
    s.count = k;
    return s;
  }

 private:
  std::map<std::string, std::vector<double>> times_, cpu_times_;
};

/// Adds the repetition and interleaving flags unless the command line sets them.
inline void default_benchmark_flags(std::vector<char*>& args, int repetitions) {
  bool reps = false, interleave = false;
  for (std::size_t i = 1; i < args.size(); ++i) {
    reps = reps || std::strncmp(args[i], "--benchmark_repetitions", 23) == 0;
    interleave =
        interleave || std::strncmp(args[i], "--benchmark_enable_random_interleaving", 38) == 0;
  }
  static std::string rep_arg;
  static char inter_arg[] = "--benchmark_enable_random_interleaving=true";
  rep_arg = "--benchmark_repetitions=" + std::to_string(repetitions);
  if (!reps) args.push_back(rep_arg.data());
  if (!interleave) args.push_back(inter_arg);
}

}  // namespace cedar::bench
