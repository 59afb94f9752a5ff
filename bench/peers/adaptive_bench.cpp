// Issue 14: certified adaptive meshes against the plain marching-simplices mesh and OpenVDB's
// volumeToMesh on the test ball (r = 5 mm, c = (8,8,8), [0,16]³, δ = 2σ) at σ = 1/res mm, b = 8
// and 16. Printed per (res, b): triangle counts — plain, adaptive at the default E, adaptive at
// E = σ/4, OpenVDB at adaptivity 0 (createLevelSetSphere<FloatGrid>(5, (8,8,8), σ, 2), quads as
// two triangles) and OpenVDB at the adaptivity whose max vertex error matches the default
// adaptive mesh's (bisection on adaptivity) —, the 1st percentile of the smallest triangle angle,
// the RMS and max vertex error against the exact sphere, the certified bound, and the times
// (plain to_mesh, adaptive to_mesh, their ratio; then the CPU times of the plain mesh, of its
// certified bound (the default E needs it) and of the adaptation alone). Each mesh is made once
// (the adaptive meshing takes seconds, not microseconds; the ratios are of single runs on the given
// threads).
//
//   build/release/bench/adaptive_bench [--res 16,32] [--bits 8,16] [--threads 1] [--quick 1]
//
// --quick 1 skips the E = σ/4 mesh and OpenVDB's adaptivity bisection (columns a(s/4) and vdb(=)
// print 0) for profiling runs. Every run prints a hash of the adaptive mesh (vertex bits and
// triangles, FNV-1a) so that a change meant to keep the output can be checked to keep it.

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/convert.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/scene.hpp"

namespace {

using cedar::Mesh;
using Clock = std::chrono::steady_clock;

constexpr const char* kBall =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";

std::vector<int> list_option(int argc, char** argv, const std::string& name,
                             std::vector<int> fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (argv[i] != name) continue;
    std::vector<int> out;
    std::string s = argv[i + 1];
    std::size_t at = 0;
    while (at < s.size()) {
      const std::size_t comma = s.find(',', at);
      out.push_back(std::atoi(s.substr(at, comma - at).c_str()));
      if (comma == std::string::npos) break;
      at = comma + 1;
    }
    return out;
  }
  return fallback;
}

struct VertexError {
  double rms = 0, max = 0;
};
VertexError vertex_error(const Mesh<3>& m) {
  VertexError e;
  for (const auto& p : m.vertices) {
    const double d = std::abs(std::hypot(p[0] - 8, p[1] - 8, p[2] - 8) - 5.0);
    e.rms += d * d;
    e.max = std::max(e.max, d);
  }
  if (!m.vertices.empty()) e.rms = std::sqrt(e.rms / static_cast<double>(m.vertices.size()));
  return e;
}

Mesh<3> openvdb_mesh(const openvdb::FloatGrid& grid, double adaptivity) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, triangles, quads, 0.0, adaptivity);
  Mesh<3> m;
  for (const auto& p : points) m.vertices.push_back({{p[0], p[1], p[2]}});
  // volumeToMesh winds its faces inward: reversed here (orientation does not change the metrics).
  for (const auto& t : triangles) m.simplices.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    m.simplices.push_back({q[0], q[2], q[1]});
    m.simplices.push_back({q[0], q[3], q[2]});
  }
  return m;
}

/// The process's CPU time (all threads): on a shared machine wall times mean little.
double cpu_seconds() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

/// FNV-1a over the vertex coordinates' bits and the triangles' indices.
std::uint64_t mesh_hash(const Mesh<3>& m) {
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&](std::uint64_t x) {
    for (int i = 0; i < 8; ++i) h = (h ^ ((x >> (8 * i)) & 0xff)) * 1099511628211ull;
  };
  for (const auto& p : m.vertices)
    for (int i = 0; i < 3; ++i) mix(std::bit_cast<std::uint64_t>(p[i]));
  for (const auto& t : m.simplices)
    for (const auto v : t) mix(v);
  return h;
}

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<int> resolutions = list_option(argc, argv, "--res", {16, 32, 64});
    const std::vector<int> widths = list_option(argc, argv, "--bits", {8, 16});
    const int threads = list_option(argc, argv, "--threads", {1}).front();
    const bool quick = list_option(argc, argv, "--quick", {0}).front() != 0;
    openvdb::initialize();
    std::printf("adaptive_bench (issue 14): the test ball, delta = 2 sigma; %d thread(s) of %u\n",
                threads, std::thread::hardware_concurrency());
    std::printf(
        "%4s %3s | %9s %9s %9s %9s %9s | %5s %5s %5s | %9s %9s %9s | %8s %8s | %8s %8s %6s\n",
        "res", "b", "plain", "adaptive", "a(s/4)", "vdb(0)", "vdb(=)", "p1pl", "p1ad", "p1vdb",
        "rms ad", "rms vdb", "rms pl", "max ad", "bound", "t plain", "t adapt", "ratio");
    const cedar::Scene<3> scene = cedar::parse_scene_as<3>(kBall, "test ball");
    for (const int res : resolutions) {
      const double sigma = 1.0 / res;
      const openvdb::FloatGrid::Ptr grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
          5.0f, openvdb::Vec3f(8.0f, 8.0f, 8.0f), static_cast<float>(sigma), 2.0f);
      const Mesh<3> vdb0 = openvdb_mesh(*grid, 0.0);
      for (const int bits : widths) {
        const cedar::Cdr<3> cdr =
            cedar::to_cdr<3>(scene.shape, cedar::frame_covering<3>(*scene.domain, sigma),
                             cedar::Quant::from_delta(2 * sigma, bits));
        cedar::MeshOptions options;
        options.exec.threads = threads;
        // The plain mesh three times, its least CPU time kept (a single run on the shared
        // machine varied by 1.5x); the adaptive steps are timed once (they take seconds).
        double plain_cpu = 1e300;
        Mesh<3> plain;
        for (int run = 0; run < 3; ++run) {
          const double c = cpu_seconds();
          plain = cedar::to_mesh<3>(cdr, options);
          plain_cpu = std::min(plain_cpu, cpu_seconds() - c);
        }
        const auto t0 = Clock::now();
        (void)cedar::to_mesh<3>(cdr, options);
        const auto t1 = Clock::now();
        const double c1 = cpu_seconds();
        const double c0 = c1 - plain_cpu;
        // adaptive_mesh's two steps, timed apart: the plain mesh's bound (for the default E)
        // and the adaptation. Together they are adaptive_mesh(cdr, {.adaptive = true}).
        cedar::AdaptiveStats stats;
        stats.plain_bound = cedar::mesh_bound(cdr, plain, options.exec).hausdorff_bound;
        const double c2 = cpu_seconds();
        const double e = cedar::default_max_error(cdr, stats.plain_bound);
        const Mesh<3> adaptive = cedar::adapt_mesh(cdr, plain, e, options.exec, &stats);
        const auto t2 = Clock::now();
        const double c3 = cpu_seconds();
        options.adaptive = true;
        options.max_error = sigma / 4;
        const Mesh<3> quarter = quick ? Mesh<3>{} : cedar::adaptive_mesh(cdr, options);
        const double c4 = cpu_seconds();
        const cedar::MeshBound bound = cedar::mesh_bound(cdr, adaptive, options.exec);
        const double c5 = cpu_seconds();
        const VertexError ea = vertex_error(adaptive), ev = vertex_error(vdb0),
                          ep = vertex_error(plain);
        // OpenVDB's adaptivity for the same max vertex error: bisection (error grows with it).
        double lo = 0, hi = 1;
        for (int k = 0; k < (quick ? 0 : 14); ++k) {
          const double mid = (lo + hi) / 2;
          (vertex_error(openvdb_mesh(*grid, mid)).max <= ea.max ? lo : hi) = mid;
        }
        const Mesh<3> vdb_matched = quick ? Mesh<3>{} : openvdb_mesh(*grid, lo);
        std::printf(
            "%4d %3d | %9zu %9zu %9zu %9zu %9zu | %5.1f %5.1f %5.1f | %9.3g %9.3g %9.3g | %8.3g "
            "%8.3g | %8.3f %8.3f %6.1f\n",
            res, bits, plain.simplices.size(), adaptive.simplices.size(), quarter.simplices.size(),
            vdb0.simplices.size(), vdb_matched.simplices.size(), cedar::min_angle_percentile(plain),
            bound.min_angle_p1, cedar::min_angle_percentile(vdb0), ea.rms, ev.rms, ep.rms, ea.max,
            bound.hausdorff_bound, seconds(t0, t1), seconds(t1, t2),
            seconds(t1, t2) / seconds(t0, t1));
        std::printf(
            "     CPU s: plain %.3f, its bound %.3f, adaptation %.3f; (bound + adaptation) / plain "
            "%.1f, adaptation / plain %.1f; the adaptive mesh's own bound %.3f (%.1f x plain)\n",
            c1 - c0, c2 - c1, c3 - c2, (c3 - c1) / (c1 - c0), (c3 - c2) / (c1 - c0), c5 - c4,
            (c5 - c4) / (c1 - c0));
        std::printf(
            "     (E %.4g = max(1.5 x plain bound %.4g, sigma/4); OpenVDB adaptivity %.4f "
            "matches the max vertex error %.3g)\n",
            stats.max_error, stats.plain_bound, lo, ea.max);
        std::printf(
            "     (%lld collapses, %lld flips, %lld relocations; %lld proposals, %lld reached the "
            "certificate, %lld certified)\n",
            static_cast<long long>(stats.collapses), static_cast<long long>(stats.flips),
            static_cast<long long>(stats.relocations), static_cast<long long>(stats.proposals),
            static_cast<long long>(stats.certificate_asked),
            static_cast<long long>(stats.certified));
        std::printf(
            "     (coarse start k = %d, %lld triangles; adaptive mesh hash %016llx; its bound "
            "%.17g, reverse %.17g)\n",
            stats.coarse_factor, static_cast<long long>(stats.coarse_triangles),
            static_cast<unsigned long long>(mesh_hash(adaptive)), bound.hausdorff_bound,
            bound.hausdorff_bound_reverse.value_or(-1.0));
        std::fflush(stdout);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adaptive_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
