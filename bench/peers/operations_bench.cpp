// Issue 15: cedar's operations against OpenVDB's on the test ball of SPEC §8 (radius 5 mm at
// (8, 8, 8), domain [0, 16]³) at σ = 1/res mm, in one process, one thread each (oneTBB arenas of
// 1), the median of --reps repetitions interleaved; printed as ratios cedar / OpenVDB:
//
//   csg     unite(K_A, K_B) of two overlapping balls (the test ball and the same ball moved by
//           2 mm along x; δ = 2σ, b = 8) vs tools::csgUnionCopy of the two level sets
//           (createLevelSetSphere, half width 3 voxels, OpenVDB's default);
//   offset  offset(K, R) for R = σ and 3σ vs LevelSetFilter::offset(−R) (OpenVDB's positive offset
//           moves the surface inward; checked below) on a copy of the sphere.
//
// Correctness of the offsets against the exact offset ball, |x − c| − (5 + R): cedar's wrong
// claims (a claim u ≠ 0 whose ball is not on its side; must be 0) and OpenVDB's active voxels whose
// value differs from the exact signed distance by more than σ/2 (OpenVDB samples the nodes i·σ,
// cedar the centres (i + ½)·σ). Both counts use doubles (the exact distances here are far from any
// rounding question at σ/2).
//
// The check counts tile-wise (a uniform chunk or tile at once when the box of its centres passes);
// --check-slow also counts cell by cell through Cdr::value, for the true radius and two radii the
// image is not correct for, and exits 1 when the counts differ.
//
//   build/release/bench/operations_bench [--res 64] [--reps 5] [--only csg|offset] [--cells 1|3]
//                                        [--check-slow]
// (--cells: only the offset by that many σ, e.g. to profile one of them.)

#include <openvdb/openvdb.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <sys/resource.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "cedar/operations.hpp"
#include "test_ball.hpp"

namespace {

using namespace cedar;
using Clock = std::chrono::steady_clock;

constexpr float kHalfWidth = 3.0f;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// CPU seconds of the whole process so far (user + system): on a shared machine the fair
/// measure of one-thread work, where wall time mostly measures the other processes.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
  return sec(u.ru_utime) + sec(u.ru_stime);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

openvdb::FloatGrid::Ptr sphere(double sigma, double cx) {
  return openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      5.0f, openvdb::Vec3f(static_cast<float>(cx), 8.0f, 8.0f), static_cast<float>(sigma),
      kHalfWidth);
}

/// Whether the claim u of the cell at centre c is false for the ball of radius r about (8, 8, 8).
bool claim_wrong(const Cdr<3>& k, const Vec<3>& c, std::int32_t u, double r) {
  const double d =
      std::sqrt((c[0] - 8) * (c[0] - 8) + (c[1] - 8) * (c[1] - 8) + (c[2] - 8) * (c[2] - 8)) - r;
  const double rad = k.quant.rad(u).lo;
  return u > 0 ? d < rad - 1e-9 : -d < rad - 1e-9;
}

/// The cells lo ≤ p < hi all of value u whose claim is false: 0 at once when the box of their
/// centres passes (u > 0: its nearest point to the ball's centre is far enough; u < 0: its
/// farthest corner is deep enough; with 10⁻⁷ to spare, so that every centre passes the cell test
/// too), else counted cell by cell.
std::int64_t box_wrong(const Cdr<3>& k, const Index<3>& lo, const Index<3>& hi, std::int32_t u,
                       double r) {
  if (u == 0) return 0;
  Index<3> last;
  for (int i = 0; i < 3; ++i) {
    if (hi[i] <= lo[i]) return 0;
    last[i] = hi[i] - 1;
  }
  const Vec<3> a = k.frame.centre_point(lo), b = k.frame.centre_point(last);
  double near = 0, far = 0;
  for (int i = 0; i < 3; ++i) {
    const double nearest = std::clamp(8.0, a[i], b[i]) - 8.0;
    const double farthest = std::max(std::abs(a[i] - 8.0), std::abs(b[i] - 8.0));
    near += nearest * nearest;
    far += farthest * farthest;
  }
  const double rad = k.quant.rad(u).lo;
  const bool ok =
      u > 0 ? std::sqrt(near) - r >= rad - 1e-9 + 1e-7 : r - std::sqrt(far) >= rad - 1e-9 + 1e-7;
  if (ok) return 0;
  std::int64_t wrong = 0;
  for (std::int64_t z = lo[2]; z < hi[2]; ++z)
    for (std::int64_t y = lo[1]; y < hi[1]; ++y)
      for (std::int64_t x = lo[0]; x < hi[0]; ++x) {
        const Index<3> p = {{x, y, z}};
        wrong += claim_wrong(k, k.frame.centre_point(p), u, r);
      }
  return wrong;
}

/// cedar's claims that are false for the ball of radius r about (8, 8, 8), over the domain and
/// the ring of surround cells around it: chunk by chunk, tile by tile where a chunk is not
/// uniform, cell by cell only in dense tiles and in boxes that fail the box test.
std::int64_t cedar_wrong(const Cdr<3>& k, double r) {
  using G = Grid<3>;
  const Index<3> size = k.frame.size;
  std::int64_t wrong = 0;
  // The ring [−1, size + 1)³ ∖ [0, size)³ as 6 boxes: along axis i the layers −1 and size, with
  // the axes before i inside the domain and those after it over the ring's whole extent.
  for (int i = 0; i < 3; ++i) {
    for (const std::int64_t layer : {std::int64_t{-1}, size[i]}) {
      Index<3> lo, hi;
      for (int j = 0; j < 3; ++j) {
        lo[j] = j < i ? 0 : -1;
        hi[j] = j < i ? size[j] : size[j] + 1;
      }
      lo[i] = layer;
      hi[i] = layer + 1;
      wrong += box_wrong(k, lo, hi, k.surround, r);
    }
  }
  const Index<3> chunks = k.grid.chunk_counts();
  std::vector<std::int32_t> values(G::kTileCells);
  for (std::int64_t cz = 0; cz < chunks[2]; ++cz)
    for (std::int64_t cy = 0; cy < chunks[1]; ++cy)
      for (std::int64_t cx = 0; cx < chunks[0]; ++cx) {
        const Index<3> c = {{cx, cy, cz}};
        Index<3> lo, hi;
        for (int i = 0; i < 3; ++i) {
          lo[i] = c[i] * G::kChunkSide;
          hi[i] = std::min<std::int64_t>(lo[i] + G::kChunkSide, size[i]);
        }
        std::int32_t v;
        if (k.grid.chunk_uniform(c, v)) {
          wrong += box_wrong(k, lo, hi, v, r);
          continue;
        }
        for (std::int64_t tz = lo[2] / 8; tz * 8 < hi[2]; ++tz)
          for (std::int64_t ty = lo[1] / 8; ty * 8 < hi[1]; ++ty)
            for (std::int64_t tx = lo[0] / 8; tx * 8 < hi[0]; ++tx) {
              const Index<3> t = {{tx, ty, tz}};
              Index<3> a, b;
              for (int i = 0; i < 3; ++i) {
                a[i] = t[i] * G::kTileSide;
                b[i] = std::min<std::int64_t>(a[i] + G::kTileSide, size[i]);
              }
              if (k.grid.tile_uniform(t)) {
                wrong += box_wrong(k, a, b, k.grid.tile_value(t), r);
                continue;
              }
              k.grid.read_tile(t, values);
              for (std::int64_t z = a[2]; z < b[2]; ++z)
                for (std::int64_t y = a[1]; y < b[1]; ++y)
                  for (std::int64_t x = a[0]; x < b[0]; ++x) {
                    const std::int32_t u = values[static_cast<std::size_t>(
                        (x - a[0]) + 8 * (y - a[1]) + 64 * (z - a[2]))];
                    if (u == 0) continue;
                    const Index<3> p = {{x, y, z}};
                    wrong += claim_wrong(k, k.frame.centre_point(p), u, r);
                  }
            }
      }
  return wrong;
}

/// The original cell-by-cell count through k.value (the oracle of the tile-wise count above; at
/// 1/σ = 64 about 10⁹ cells, so only with --check-slow).
std::int64_t cedar_wrong_cell_by_cell(const Cdr<3>& k, double r) {
  std::int64_t wrong = 0;
  for (std::int64_t z = -1; z < k.frame.size[2] + 1; ++z)
    for (std::int64_t y = -1; y < k.frame.size[1] + 1; ++y)
      for (std::int64_t x = -1; x < k.frame.size[0] + 1; ++x) {
        const Index<3> p = {{x, y, z}};
        const std::int32_t u = k.value(p);
        if (u != 0) wrong += claim_wrong(k, k.frame.centre_point(p), u, r);
      }
  return wrong;
}

/// OpenVDB's active voxels whose value is off the exact signed distance by more than σ/2.
std::int64_t openvdb_wrong(const openvdb::FloatGrid& grid, double r, double sigma) {
  std::int64_t wrong = 0;
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    const openvdb::Vec3d w = grid.transform().indexToWorld(it.getCoord());
    const double d =
        std::sqrt((w[0] - 8) * (w[0] - 8) + (w[1] - 8) * (w[1] - 8) + (w[2] - 8) * (w[2] - 8)) - r;
    if (std::abs(static_cast<double>(*it) - d) > 0.5 * sigma) ++wrong;
  }
  return wrong;
}

}  // namespace

int main(int argc, char** argv) {
  int res = 64, reps = 5;
  double only_cells = 0;  // 0: both offsets
  std::string only;
  bool check_slow = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--check-slow")) {
      check_slow = true;
      continue;
    }
    if (i + 1 >= argc) break;
    if (!std::strcmp(argv[i], "--res")) res = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--reps")) reps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--cells")) only_cells = std::atof(argv[i + 1]);
    ++i;
  }
  if (res < 1 || reps < 1 || !(only.empty() || only == "csg" || only == "offset") ||
      !(only_cells == 0 || only_cells == 1 || only_cells == 3)) {
    std::fprintf(stderr,
                 "usage: operations_bench [--res 64] [--reps 5] [--only csg|offset] [--cells 1|3] "
                 "[--check-slow]\n");
    return 2;
  }
  openvdb::initialize();
  const bench::TestBall ball = bench::make_test_ball(res);
  const double sigma = ball.sigma;
  tbb::task_arena one(1);
  one.initialize();
  ConvertOptions convert;
  convert.exec.threads = 1;
  std::printf(
      "operations_bench: test ball r 5 at (8,8,8), 1/sigma = %d, 1 thread; hardware "
      "threads %u; median of %d\n",
      res, std::thread::hardware_concurrency(), reps);

  // ---- CSG ------------------------------------------------------------------------------------
  const Cdr<3> a = to_cdr<3>(ball.shape, ball.frame, ball.quant, convert);
  const Shape<3> moved =
      translate<3>(ball.shape, IBox<3>{{Interval(2.0), Interval(0.0), Interval(0.0)}});
  const Cdr<3> b = to_cdr<3>(moved, ball.frame, ball.quant, convert);
  openvdb::FloatGrid::Ptr va, vb;
  one.execute([&] {
    va = sphere(sigma, 8.0);
    vb = sphere(sigma, 10.0);
  });
  std::vector<double> tc, tv, cc, cv;
  CsgOptions csg_options;
  csg_options.exec.threads = 1;
  bool union_is_min = true;
  for (int k = 0; k < reps && only != "offset"; ++k) {
    auto t0 = Clock::now();
    double c0 = cpu_seconds();
    const Cdr<3> u = unite(a, b, csg_options);
    tc.push_back(seconds_since(t0));
    cc.push_back(cpu_seconds() - c0);
    openvdb::FloatGrid::Ptr w;
    t0 = Clock::now();
    c0 = cpu_seconds();
    one.execute([&] { w = openvdb::tools::csgUnionCopy(*va, *vb); });
    tv.push_back(seconds_since(t0));
    cv.push_back(cpu_seconds() - c0);
    if (k == 0) {  // the union is the cell-wise min, surround included (not timed)
      const Index<3> tiles = a.grid.tile_counts();
      constexpr int side = Grid<3>::kTileSide;
      std::vector<std::int32_t> x(Grid<3>::kTileCells), y(x.size()), z(x.size());
      for (std::int64_t t = 0; t < a.grid.tile_count(); ++t) {
        const Index<3> ti = {{t % tiles[0], (t / tiles[0]) % tiles[1], t / (tiles[0] * tiles[1])}};
        if (a.grid.tile_uniform(ti) && b.grid.tile_uniform(ti) && u.grid.tile_uniform(ti)) {
          union_is_min = union_is_min && u.grid.tile_value(ti) ==
                                             std::min(a.grid.tile_value(ti), b.grid.tile_value(ti));
          continue;
        }
        a.grid.read_tile(ti, x);
        b.grid.read_tile(ti, y);
        u.grid.read_tile(ti, z);
        for (std::size_t j = 0; j < x.size(); ++j) {
          const std::int64_t px = ti[0] * side + static_cast<std::int64_t>(j % side),
                             py = ti[1] * side + static_cast<std::int64_t>(j / side % side),
                             pz = ti[2] * side + static_cast<std::int64_t>(j / (side * side));
          if (px >= a.frame.size[0] || py >= a.frame.size[1] || pz >= a.frame.size[2]) continue;
          union_is_min = union_is_min && z[j] == std::min(x[j], y[j]);
        }
      }
      union_is_min = union_is_min && u.surround == std::min(a.surround, b.surround);
    }
  }
  if (only != "offset") {
    std::printf("csg union     cedar %.4f s  openvdb %.4f s  ratio time %.3f\n", median(tc),
                median(tv), median(tc) / median(tv));
    std::printf("csg union CPU cedar %.4f s  openvdb %.4f s  ratio cpu %.3f  (union == min: %s)\n",
                median(cc), median(cv), median(cc) / median(cv), union_is_min ? "yes" : "NO");
  }
  if (only == "csg") return union_is_min ? 0 : 1;

  // ---- offsets --------------------------------------------------------------------------------
  bool counts_agree = true;
  for (const double cells : {1.0, 3.0}) {
    if (only_cells != 0 && cells != only_cells) continue;
    const double r = cells * sigma;
    std::vector<double> oc, ov, occ, ovc;
    Operated<Cdr<3>> out;
    openvdb::FloatGrid::Ptr grown;
    OffsetOptions offset_options;
    offset_options.exec.threads = 1;
    for (int k = 0; k < reps; ++k) {
      auto t0 = Clock::now();
      double c0 = cpu_seconds();
      out = offset_with_stats<3>(a, r, offset_options);
      oc.push_back(seconds_since(t0));
      occ.push_back(cpu_seconds() - c0);
      openvdb::FloatGrid::Ptr copy = va->deepCopy();  // not timed
      t0 = Clock::now();
      c0 = cpu_seconds();
      one.execute([&] {
        openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(*copy);
        filter.offset(static_cast<float>(-r));
      });
      ov.push_back(seconds_since(t0));
      ovc.push_back(cpu_seconds() - c0);
      grown = copy;
    }
    // The sign of OpenVDB's offset: the surface must have moved outward (the node on the old
    // surface, radius 5, is now inside, at about −R).
    const openvdb::Vec3d probe = grown->transform().worldToIndex(openvdb::Vec3d(8.0 + 5.0, 8, 8));
    const float inside = grown->tree().getValue(openvdb::Coord::round(probe));
    std::printf("offset %gσ     cedar %.4f s  openvdb %.4f s  ratio time %.3f\n", cells, median(oc),
                median(ov), median(oc) / median(ov));
    std::printf("offset %gσ CPU cedar %.4f s  openvdb %.4f s  ratio cpu %.3f\n", cells, median(occ),
                median(ovc), median(occ) / median(ovc));
    const auto t0 = Clock::now();
    const std::int64_t wrong = cedar_wrong(out.image, 5 + r);
    const double check_seconds = seconds_since(t0);
    std::printf(
        "  wrong: cedar claims %lld (of %lld cells, %lld uncertified; checked tile-wise in %.2f "
        "s); "
        "openvdb voxels off by > sigma/2: %lld of %lld active (probe at radius 5: %s)\n",
        static_cast<long long>(wrong), static_cast<long long>(out.stats.cells),
        static_cast<long long>(out.stats.cells_uncertified), check_seconds,
        static_cast<long long>(openvdb_wrong(*grown, 5 + r, sigma)),
        static_cast<long long>(grown->activeVoxelCount()),
        inside < 0 ? "inside, dilated" : "NOT inside");
    if (check_slow) {
      // The tile-wise count against the cell-by-cell one, for the true radius and for radii the
      // image is not correct for (so that the counts are not all 0).
      for (const double rr : {5 + r, 5 + r + sigma, 5 + r - sigma}) {
        const std::int64_t fast = cedar_wrong(out.image, rr),
                           slow = cedar_wrong_cell_by_cell(out.image, rr);
        std::printf("  check-slow radius %.6f: tile-wise %lld, cell by cell %lld%s\n", rr,
                    static_cast<long long>(fast), static_cast<long long>(slow),
                    fast == slow ? "" : "  MISMATCH");
        counts_agree = counts_agree && fast == slow;
      }
    }
  }
  return counts_agree ? 0 : 1;
}
