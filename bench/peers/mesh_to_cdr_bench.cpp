// issue 13: cedar's to_cdr(mesh) against OpenVDB's tools::meshToLevelSet on icospheres of the test
// ball of SPEC §8 (centre (8,8,8) mm, radius 5 mm, domain [0,16]³), in one process, at voxel size
// σ = 1/res mm, δ = 2σ (OpenVDB half width 2), b = 8; printed as ratios cedar / OpenVDB:
//
//   time    to_cdr (closed check and triangle binning included) vs meshToLevelSet<FloatGrid>,
//           each in a oneTBB arena of the same size (1 thread for the goal);
//   memory  Grid::memory_bytes() vs FloatGrid::memUsage(), and with what to_cdr holds besides
//           while it runs on 1 thread (the triangles binned by column of chunks, and the largest
//           column's triangles and lists: scan_transient_bytes; freed when it returns);
//   file    encode_native(...).size() vs a .vdb with half floats and the default compression;
//
// and per side: wrong signs (band cells of cedar with u ≠ 0, active voxels of OpenVDB, whose
// sign disagrees with the icosphere's; points in the thin shell between the icosphere's inradius
// and 5 mm are not decided here and counted apart), cells per second, and cedar's band cells left
// at 0 whose centre is farther than γ from the surface (the goal is 0).
//
//   build/release/bench/mesh_to_cdr_bench [--levels 6,8] [--res 64] [--threads 1] [--reps 1]
//                                         [--cedar-only]   (to_cdr alone and its statistics:
//                                                           for profiling)
// The vertices are rounded to floats (OpenVDB takes float points), the same for both.

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>

#include "cedar/io/native.hpp"
#include "cedar/mesh_import.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "mesh_import/scan_convert.hpp"
#include "test_ball.hpp"

namespace {

using namespace cedar;

struct Side {
  double seconds = std::numeric_limits<double>::infinity();  // best of the repetitions (wall)
  double cpu = std::numeric_limits<double>::infinity();      // best CPU time
  std::uint64_t memory = 0, file = 0, bvh = 0;
  std::int64_t band = 0, wrong = 0, shell = 0, far_zero = 0;
};

// The sign of the icosphere at p: +1 outside, -1 inside, 0 in the shell [r_in, 5 + 1e-6].
int truth(const Vec<3>& p, double r_in) {
  const double r =
      std::sqrt((p[0] - 8) * (p[0] - 8) + (p[1] - 8) * (p[1] - 8) + (p[2] - 8) * (p[2] - 8));
  if (r > 5.0 + 1e-6) return 1;
  if (r < r_in - 1e-6) return -1;
  return 0;
}

// The smallest distance from the centre to a face's plane.
double inradius(const Mesh<3>& m) {
  double r = std::numeric_limits<double>::infinity();
  for (const auto& s : m.simplices) {
    const Vec<3>& a = m.vertices[s[0]];
    const Vec<3>& b = m.vertices[s[1]];
    const Vec<3>& c = m.vertices[s[2]];
    const double e0[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double e1[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2],
                         e0[0] * e1[1] - e0[1] * e1[0]};
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    r = std::min(r, std::abs(n[0] * (a[0] - 8) + n[1] * (a[1] - 8) + n[2] * (a[2] - 8)) / l);
  }
  return r;
}

// Wall seconds and CPU seconds of the process (on a shared machine the CPU time is the fairer
// measure for 1 thread; both are printed).
struct Times {
  double wall, cpu;
};
template <class F>
Times seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  f();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
          static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<int> levels, resolutions, thread_counts;
  int reps = 1;
  bool cedar_only = false;
  for (auto it = args.begin(); it != args.end(); ++it)
    if (std::string(*it) == "--cedar-only") {
      cedar_only = true;
      args.erase(it);
      break;
    }
  try {
    levels = bench::parse_int_list(bench::take_option(args, "--levels", "6,8"), "--levels", 0, 9);
    resolutions = bench::parse_int_list(bench::take_option(args, "--res", "64"), "--res", 1, 256);
    thread_counts =
        bench::parse_int_list(bench::take_option(args, "--threads", "1"), "--threads", 1, 1024);
    reps = bench::parse_int_list(bench::take_option(args, "--reps", "1"), "--reps", 1, 100)[0];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mesh_to_cdr_bench: %s\n", e.what());
    return 2;
  }
  openvdb::initialize();
  for (const int level : levels) {
    Mesh<3> mesh = test::icosphere(level, 5.0, {8, 8, 8}, 0.0, nullptr, 0.0);
    for (auto& v : mesh.vertices)
      for (int i = 0; i < 3; ++i) v[i] = static_cast<double>(static_cast<float>(v[i]));
    const double r_in = inradius(mesh);
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    for (const auto& v : mesh.vertices)
      points.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]),
                          static_cast<float>(v[2]));
    for (const auto& s : mesh.simplices) triangles.emplace_back(s[0], s[1], s[2]);
    for (const int res : resolutions) {
      const bench::TestBall ball = bench::make_test_ball(res);
      const double sigma = ball.sigma;
      for (const int threads : thread_counts) {
        if (cedar_only) {
          ConvertOptions options;
          options.exec.threads = threads;
          MeshConvertStats st;
          const Times t = seconds_of(
              [&] { st = to_cdr_with_stats(mesh, ball.frame, ball.quant, options).stats; });
          std::printf(
              "triangles=%zu res=%d threads=%d cedar %.3f s (%.3f s CPU); blocks %lld, cells %lld, "
              "distances %lld, rays %lld, unproven %lld\n",
              mesh.simplices.size(), res, threads, t.wall, t.cpu,
              static_cast<long long>(st.block_tests), static_cast<long long>(st.cell_evaluations),
              static_cast<long long>(st.distance_evaluations), static_cast<long long>(st.rays),
              static_cast<long long>(st.unproven_cells));
          continue;
        }
        Side c, v;
        tbb::task_arena arena(threads);
        Cdr<3> cdr;
        openvdb::FloatGrid::Ptr grid;
        for (int rep = 0; rep < reps; ++rep) {
          ConvertOptions options;
          options.exec.threads = threads;
          const Times tc = seconds_of([&] { cdr = to_cdr(mesh, ball.frame, ball.quant, options); });
          c.seconds = std::min(c.seconds, tc.wall);
          c.cpu = std::min(c.cpu, tc.cpu);
          const auto xform = openvdb::math::Transform::createLinearTransform(sigma);
          const Times tv = seconds_of([&] {
            arena.execute([&] {
              grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, triangles,
                                                                        2.0f);
            });
          });
          v.seconds = std::min(v.seconds, tv.wall);
          v.cpu = std::min(v.cpu, tv.cpu);
        }
        // cedar: band cells (|u| < m).
        const std::int32_t m = cdr.quant.m;
        const double gamma = cdr.quant.gamma;
        const double sagitta = 5.0 - r_in;
        for (std::int64_t z = 0; z < ball.frame.size[2]; ++z)
          for (std::int64_t y = 0; y < ball.frame.size[1]; ++y)
            for (std::int64_t x = 0; x < ball.frame.size[0]; ++x) {
              const Index<3> p{x, y, z};
              const Vec<3> q = ball.frame.centre_point(p);
              const double rr =
                  std::abs(std::sqrt((q[0] - 8) * (q[0] - 8) + (q[1] - 8) * (q[1] - 8) +
                                     (q[2] - 8) * (q[2] - 8)) -
                           5.0);
              if (rr > cdr.quant.delta() + sigma) continue;  // far from the band: skip the read
              const std::int32_t u = cdr.value(p);
              if (u == m || u == -m) continue;
              ++c.band;
              if (u == 0) {
                if (rr > gamma + sagitta) ++c.far_zero;
                continue;
              }
              const int t = truth(q, r_in);
              if (t == 0)
                ++c.shell;
              else if ((u < 0) != (t < 0))
                ++c.wrong;
            }
        c.memory = cdr.grid.memory_bytes();
        {
          mesh_import::ScanSetup setup;
          setup.quant = cdr.quant;
          setup.reach = setup.cap = cdr.quant.rad(m).hi;
          c.bvh = mesh_import::scan_transient_bytes(mesh, ball.frame, setup);
        }
        c.file = encode_native(cdr, "icosphere").size();
        // OpenVDB: active voxels.
        for (auto it = grid->cbeginValueOn(); it; ++it) {
          const openvdb::Coord ijk = it.getCoord();
          ++v.band;
          const int t = truth(Vec<3>{ijk.x() * sigma, ijk.y() * sigma, ijk.z() * sigma}, r_in);
          if (t == 0)
            ++v.shell;
          else if ((*it < 0.0f) != (t < 0))
            ++v.wrong;
        }
        v.memory = grid->memUsage();
        const std::filesystem::path path =
            std::filesystem::temp_directory_path() /
            ("mesh_to_cdr_bench_" + std::to_string(::getpid()) + ".vdb");
        grid->setSaveFloatAsHalf(true);
        {
          openvdb::io::File file(path.string());
          file.write(openvdb::GridCPtrVec{grid});
          file.close();
        }
        v.file = std::filesystem::file_size(path);
        std::filesystem::remove(path);
        const std::string tag = "triangles=" + std::to_string(mesh.simplices.size()) +
                                " res=" + std::to_string(res) +
                                " threads=" + std::to_string(threads);
        std::printf("%s\n", tag.c_str());
        std::printf(
            "  cedar   %.3f s (%.3f s CPU), %llu B memory, %llu B file, %lld band cells, %.3g "
            "cells/s, "
            "%lld wrong signs (%lld in the shell undecided), %lld band cells farther than "
            "gamma at 0 (fraction %.3g)\n",
            c.seconds, c.cpu, static_cast<unsigned long long>(c.memory),
            static_cast<unsigned long long>(c.file), static_cast<long long>(c.band),
            static_cast<double>(c.band) / c.seconds, static_cast<long long>(c.wrong),
            static_cast<long long>(c.shell), static_cast<long long>(c.far_zero),
            static_cast<double>(c.far_zero) /
                static_cast<double>(std::max<std::int64_t>(1, c.band)));
        std::printf(
            "  openvdb %.3f s (%.3f s CPU), %llu B memory, %llu B file, %lld active voxels, %.3g "
            "voxels/s, "
            "%lld wrong signs (%lld in the shell undecided)\n",
            v.seconds, v.cpu, static_cast<unsigned long long>(v.memory),
            static_cast<unsigned long long>(v.file), static_cast<long long>(v.band),
            static_cast<double>(v.band) / v.seconds, static_cast<long long>(v.wrong),
            static_cast<long long>(v.shell));
        std::printf("ratio time %s %.3f (CPU %.3f; goal <= 0.5 on 1 thread)\n", tag.c_str(),
                    c.seconds / v.seconds, c.cpu / v.cpu);
        std::printf("ratio memory %s %.3f (goal <= 0.25)\n", tag.c_str(),
                    static_cast<double>(c.memory) / static_cast<double>(v.memory));
        std::printf(
            "ratio memory with the triangles %s %.3f (cedar's column lists and largest column %llu "
            "B)\n",
            tag.c_str(), static_cast<double>(c.memory + c.bvh) / static_cast<double>(v.memory),
            static_cast<unsigned long long>(c.bvh));
        std::printf("ratio file %s %.3f\n", tag.c_str(),
                    static_cast<double>(c.file) / static_cast<double>(v.file));
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
