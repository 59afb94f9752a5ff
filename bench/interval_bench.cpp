// Interval evaluations per second of the shape tape (SPEC §1–§2, DESIGN "Performance design"):
// ball, box, rounded box and a 20-node CSG scene, each evaluated
//   * in doubles at the box centres (the compute floor),
//   * with cedar's intervals (the upward-rounding kernels, one mode switch per batch),
//   * with Boost.Interval's best policy on the very same interpreter (rounded_transc_opp with
//     save_state, the rounding object built once per pass, arithmetic on the unprotected type:
//     the "c_boost_once" row of ../shared/anchors/interval/RESULTS.md),
// in one process, repetitions interleaved at random, then printed as ratios. Boxes follow the
// anchors' workload: sides uniform in [0.01, 0.5], inside [0, 16]³, fixed seed.
//
//   build/release/bench/interval_bench [--benchmark_repetitions=N] [--boxes=N]

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <boost/numeric/interval.hpp>

#include "cedar/detail/tape_interpreter.hpp"
#include "cedar/scene.hpp"

namespace {

using namespace cedar;
namespace bi = boost::numeric::interval_lib;
using BoostInterval =
    boost::numeric::interval<double, bi::policies<bi::save_state<bi::rounded_transc_opp<double>>,
                                                  bi::checking_strict<double>>>;
using BoostRaw = bi::unprotect<BoostInterval>::type;

// The interpreter's arithmetic policy for Boost.Interval.
struct BoostArith {
  using T = BoostRaw;
  static T add(const T& a, const T& b) { return a + b; }
  static T sub(const T& a, const T& b) { return a - b; }
  static T mul(const T& a, const T& b) { return a * b; }
  static T div(const T& a, const T& b) { return a / b; }
  static T neg(const T& a) { return -a; }
  static T sqr(const T& a) { return boost::numeric::square(a); }
  static T sqr_nonnegative(const T& a) { return boost::numeric::square(a); }
  static T sqrt(const T& a) { return boost::numeric::sqrt(a); }
  static T abs(const T& a) { return boost::numeric::abs(a); }
  static T max(const T& a, const T& b) { return boost::numeric::max(a, b); }
  static T min(const T& a, const T& b) { return boost::numeric::min(a, b); }
  static T max0(const T& a) { return boost::numeric::max(a, T(0.0)); }
  static T min0(const T& a) { return boost::numeric::min(a, T(0.0)); }
};

const char* const kScenes[][2] = {
    {"ball", R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})"},
    {"box", R"({"dimension": 3, "shape": {"box": {"center": [8, 8, 8], "half": [4, 3, 2]}}})"},
    {"rounded_box",
     R"({"dimension": 3, "shape": {"rounded_box": {"center": [8, 8, 8], "half": [4, 3, 2], "radius": 5}}})"},
    {"csg20", R"({"dimension": 3, "shape": {"union": [
      {"difference": [
        {"rounded_box": {"center": [8, 8, 4], "half": [6, 5, 1.5], "radius": 0.5}},
        {"cylinder": {"center": [4, 8, 4], "axis": [0, 0, 1], "radius": 1.5, "half_length": 3}},
        {"cylinder": {"center": [12, 8, 4], "axis": [0, 0, 1], "radius": 1.5, "half_length": 3}}]},
      {"translate": {"by": [0, 0, 6], "shape": {"ball": {"center": [8, 8, 4], "radius": 3}}}},
      {"rotate": {"axis": [1, 1, 0], "degrees": 30, "shape": {"box": {"center": [8, 4, 12], "half": [2, 1, 1]}}}},
      {"intersection": [{"ball": {"center": [4, 12, 12], "radius": 2.5}},
                        {"box": {"center": [4, 12, 12], "half": [2, 2, 2]}}]},
      {"capsule": {"a": [2, 2, 2], "b": [14, 2, 14], "radius": 0.8}},
      {"scale": {"by": 0.5, "shape": {"torus": {"center": [24, 24, 24], "axis": [0, 1, 0], "major": 4, "minor": 1}}}},
      {"offset": {"by": 0.5, "shape": {"box": {"center": [13, 13, 3], "half": [1, 1, 1]}}}},
      {"translate": {"by": [8, 8, 8], "shape": {"rotate": {"axis": [0, 1, 0], "degrees": 45,
        "shape": {"cylinder": {"center": [0, 0, 0], "axis": [1, 0, 0], "radius": 0.7, "half_length": 6}}}}}}]}})"},
};

std::size_t g_boxes = 1 << 16;

struct Workload {
  Tape<3> tape;
  std::vector<IBox<3>> boxes;
  std::vector<Vec<3>> centres;
  std::vector<BoostRaw> boost_params;
};

std::map<std::string, Workload>& workloads() {
  static std::map<std::string, Workload> w;
  return w;
}

void prepare() {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> side(0.01, 0.5), unit(0.0, 1.0);
  std::vector<IBox<3>> boxes(g_boxes);
  std::vector<Vec<3>> centres(g_boxes);
  for (std::size_t k = 0; k < g_boxes; ++k) {
    for (int i = 0; i < 3; ++i) {
      const double s = side(rng), lo = unit(rng) * (16.0 - s);
      boxes[k][i] = Interval(lo, lo + s);
      centres[k][i] = lo + s / 2;
    }
  }
  for (const auto& [name, text] : kScenes) {
    Workload w{parse_scene_as<3>(text, name).shape.tape(), boxes, centres, {}};
    for (const Interval& p : w.tape.interval_params()) w.boost_params.emplace_back(p.lo, p.hi);
    workloads().emplace(name, std::move(w));
  }
}

void BM_double(benchmark::State& state, const std::string& name) {
  const Workload& w = workloads().at(name);
  std::vector<double> out(w.centres.size());
  for (auto _ : state) {
    w.tape.eval(std::span<const Vec<3>>(w.centres), std::span<double>(out));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * w.centres.size()));
}

void BM_cedar(benchmark::State& state, const std::string& name) {
  const Workload& w = workloads().at(name);
  std::vector<Interval> out(w.boxes.size());
  for (auto _ : state) {
    w.tape.eval(std::span<const IBox<3>>(w.boxes), std::span<Interval>(out));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * w.boxes.size()));
}

[[gnu::noinline]] void boost_pass(const Workload& w, std::vector<BoostRaw>& out) {
  BoostInterval::traits_type::rounding rnd;  // switches the mode once for the pass
  const std::size_t size = w.tape.size();
  std::vector<Vec<3, BoostRaw>> points(size);
  std::vector<BoostRaw> values(size);
  for (std::size_t k = 0; k < w.boxes.size(); ++k) {
    Vec<3, BoostRaw> in;
    for (int i = 0; i < 3; ++i) in[i] = BoostRaw(w.boxes[k][i].lo, w.boxes[k][i].hi);
    out[k] = detail::run<3, BoostArith>(w.tape.instructions(), w.boost_params.data(), in,
                                        points.data(), values.data());
  }
}

void BM_boost(benchmark::State& state, const std::string& name) {
  const Workload& w = workloads().at(name);
  std::vector<BoostRaw> out(w.boxes.size());
  for (auto _ : state) {
    boost_pass(w, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * w.boxes.size()));
}

// Sanity: both interval implementations agree on which boxes are certainly inside / outside.
void cross_check() {
  for (auto& [name, w] : workloads()) {
    std::vector<Interval> ours(w.boxes.size());
    std::vector<BoostRaw> theirs(w.boxes.size());
    w.tape.eval(std::span<const IBox<3>>(w.boxes), std::span<Interval>(ours));
    boost_pass(w, theirs);
    std::size_t disagree = 0, inside = 0, outside = 0;
    for (std::size_t k = 0; k < ours.size(); ++k) {
      const int a = ours[k].hi < 0 ? -1 : ours[k].lo > 0 ? 1 : 0;
      const int b = theirs[k].upper() < 0 ? -1 : theirs[k].lower() > 0 ? 1 : 0;
      disagree += a != b;
      inside += a < 0;
      outside += a > 0;
    }
    std::printf(
        "%-12s %zu instructions; %zu boxes inside, %zu outside, %zu classified differently by "
        "Boost\n",
        name.c_str(), w.tape.size(), inside, outside, disagree);
  }
}

// Collects per-run times so the ratios can be printed after all (interleaved) runs.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      times_[r.run_name.function_name].push_back(r.GetAdjustedRealTime() /
                                                 static_cast<double>(g_boxes));
    }
  }
  // Median over repetitions of the time per evaluation, in ns (the default time unit).
  double median_ns(const std::string& name) const {
    const auto it = times_.find(name);
    if (it == times_.end()) return std::numeric_limits<double>::quiet_NaN();  // filtered out
    auto v = it->second;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }

 private:
  std::map<std::string, std::vector<double>> times_;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  bool reps = false, interleave = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--boxes=", 8) == 0) g_boxes = std::stoul(argv[i] + 8);
    reps = reps || std::strncmp(argv[i], "--benchmark_repetitions", 23) == 0;
    interleave =
        interleave || std::strncmp(argv[i], "--benchmark_enable_random_interleaving", 38) == 0;
  }
  args.erase(std::remove_if(args.begin() + 1, args.end(),
                            [](char* a) { return std::strncmp(a, "--boxes=", 8) == 0; }),
             args.end());
  static char rep_arg[] = "--benchmark_repetitions=5",
              inter_arg[] = "--benchmark_enable_random_interleaving=true";
  if (!reps) args.push_back(rep_arg);
  if (!interleave) args.push_back(inter_arg);
  int count = static_cast<int>(args.size());
  prepare();
  cross_check();
  for (const auto& [name, text] : kScenes) {
    (void)text;
    benchmark::RegisterBenchmark(("double/" + std::string(name)).c_str(), BM_double,
                                 std::string(name));
    benchmark::RegisterBenchmark(("cedar/" + std::string(name)).c_str(), BM_cedar,
                                 std::string(name));
    benchmark::RegisterBenchmark(("boost/" + std::string(name)).c_str(), BM_boost,
                                 std::string(name));
  }
  benchmark::Initialize(&count, args.data());
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\n%-12s %12s %12s %12s %16s %16s\n", "shape", "double ns", "cedar ns", "boost ns",
              "cedar / double", "boost / cedar");
  for (const auto& [name, text] : kScenes) {
    (void)text;
    const std::string s(name);
    const double d = reporter.median_ns("double/" + s), c = reporter.median_ns("cedar/" + s),
                 b = reporter.median_ns("boost/" + s);
    std::printf("%-12s %12.2f %12.2f %12.2f %15.2fx %15.2fx\n", name, d, c, b, c / d, b / c);
  }
  std::printf("(medians of the interleaved repetitions, ns per evaluation; %zu boxes per pass)\n",
              g_boxes);
  benchmark::Shutdown();
  return 0;
}
