// Issue 15, docs/operations.md "Shell": shell(A, T) = A ∖ (A ⊖ B_T) is correct for the exact
// shell of every shape the input is correct for. Oracle: the test ball (r = 5 at (8, 8, 8), the
// seed's study) with T = 1: the exact shell {4 ≤ ‖x − c‖ ≤ 5} has the signed distance
// max(d(x, ball 5), −d(x, ball 4)), both exact from the MPFR oracle of tests/oracles/; every claim
// of the output is checked against it, cell by cell. The cavity's exterior claims all lie within
// radius 4. The mesh has two closed components (the outer surface and the cavity), and their
// distance — computed exactly, vertex to triangle and edge to edge, by brute force — is at least
// T − 2ε, with ε the largest distance of a mesh point from the exact shell's boundary (measured:
// the mesh bound of the adaptive meshes issue is not in cedar yet). Outward shells and drain holes
// likewise; a shell of the bracket example stays closed, manifold and oriented.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numeric>

#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/operations.hpp"
#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

using nlohmann::json;
using V = std::array<double, 3>;

const json kBall = {{"ball", {{"center", {8, 8, 8}}, {"radius", 5}}}};

json ball(double r) {
  return json{{"ball", {{"center", {8, 8, 8}}, {"radius", r}}}};
}

Cdr<3> test_ball(double sigma, double delta = 0) {
  if (delta == 0) delta = 2 * sigma;
  const Scene<3> s = parse_scene_as<3>(json{{"dimension", 3},
                                            {"domain", {{"min", {0, 0, 0}}, {"max", {16, 16, 16}}}},
                                            {"shape", kBall}}
                                           .dump(),
                                       "test ball");
  return to_cdr<3>(s.shape, cedar::frame_for<3>(s, sigma, delta), Quant::from_delta(delta, 8));
}

/// Every claim of `k` (domain and one ring) against the exact concentric shell r_in ≤ ‖x − c‖ ≤
/// r_out: d = max(d_out, −d_in). Returns the violations; counts the claims.
std::size_t check_exact_shell(const Cdr<3>& k, double r_in, double r_out, std::size_t& checked,
                              std::string& first) {
  const oracle::Oracle outer(ball(r_out), 3), inner(ball(r_in), 3);
  std::size_t violated = 0;
  for_each_cell<3>(k.frame, 1, [&](const Index<3>& p) {
    const std::int32_t u = k.value(p);
    if (u == 0) return;
    ++checked;
    const Vec<3> c = k.frame.centre_point(p);
    const std::vector<double> x = as_vector<3>(c);
    const oracle::Bracket o = outer.exact_distance(x), i = inner.exact_distance(x);
    const double lo = std::max(o.lo, -i.hi), hi = std::max(o.hi, -i.lo);
    const Interval rad = k.quant.rad(u);
    const bool bad = u > 0 ? hi < rad.lo : lo > -rad.lo;
    if (bad && violated++ == 0) first = cell_text<3>(p, c, u);
  });
  return violated;
}

// ---- exact mesh geometry (brute force, doubles; independent of cedar's mesh code) ----------

V sub(const V& a, const V& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const V& a, const V& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V lerp(const V& a, const V& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}
double norm(const V& a) {
  return std::sqrt(dot(a, a));
}

/// Distance from p to triangle abc (closest point by regions, Ericson §5.1.5).
double point_triangle(const V& p, const V& a, const V& b, const V& c) {
  const V ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(ap);
  const V bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(sub(p, lerp(a, b, d1 / (d1 - d3))));
  const V cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(sub(p, lerp(a, c, d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return norm(sub(p, lerp(b, c, (d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  const V q = {a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w,
               a[2] + ab[2] * v + ac[2] * w};
  return norm(sub(p, q));
}

/// Distance between segments p1q1 and p2q2 (Ericson §5.1.9).
double segment_segment(const V& p1, const V& q1, const V& p2, const V& q2) {
  const V d1 = sub(q1, p1), d2 = sub(q2, p2), r = sub(p1, p2);
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  double s, t;
  const double c = dot(d1, r), b = dot(d1, d2), denom = a * e - b * b;
  s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  t = (b * s + f) / e;
  if (t < 0) {
    t = 0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1) {
    t = 1;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return norm(sub(lerp(p1, q1, s), lerp(p2, q2, t)));
}

struct Piece {
  std::vector<std::array<std::uint32_t, 3>> triangles;
  double volume = 0;
};

/// The connected pieces of a triangle mesh (shared vertices), with their signed volumes.
std::vector<Piece> pieces_of(const Mesh<3>& mesh) {
  std::vector<std::uint32_t> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.simplices) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::map<std::uint32_t, Piece> by_root;
  for (const auto& t : mesh.simplices) {
    Piece& p = by_root[find(t[0])];
    p.triangles.push_back(t);
    const Vec<3>& a = mesh.vertices[t[0]];
    const Vec<3>& b = mesh.vertices[t[1]];
    const Vec<3>& c = mesh.vertices[t[2]];
    p.volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                 a[2] * (b[0] * c[1] - b[1] * c[0])) /
                6.0;
  }
  std::vector<Piece> v;
  for (auto& [root, p] : by_root) v.push_back(std::move(p));
  return v;
}

V at(const Mesh<3>& mesh, std::uint32_t k) {
  return {mesh.vertices[k][0], mesh.vertices[k][1], mesh.vertices[k][2]};
}

/// The exact distance between two disjoint closed triangulated surfaces: the least vertex-to-
/// triangle and edge-to-edge distance (the minimum of triangle-to-triangle distances is attained
/// at one of those), with a bounding-box rejection against the best found so far.
double surface_distance(const Mesh<3>& mesh, const Piece& a, const Piece& b) {
  double best = std::numeric_limits<double>::infinity();
  const auto box_gap = [&](const std::array<std::uint32_t, 3>& s,
                           const std::array<std::uint32_t, 3>& t) {
    double gap2 = 0;
    for (int i = 0; i < 3; ++i) {
      double slo = 1e300, shi = -1e300, tlo = 1e300, thi = -1e300;
      for (int k = 0; k < 3; ++k) {
        slo = std::min(slo, mesh.vertices[s[k]][i]);
        shi = std::max(shi, mesh.vertices[s[k]][i]);
        tlo = std::min(tlo, mesh.vertices[t[k]][i]);
        thi = std::max(thi, mesh.vertices[t[k]][i]);
      }
      const double g = std::max({0.0, tlo - shi, slo - thi});
      gap2 += g * g;
    }
    return std::sqrt(gap2);
  };
  for (const auto& s : a.triangles) {
    for (const auto& t : b.triangles) {
      if (box_gap(s, t) >= best) continue;
      for (int k = 0; k < 3; ++k) {
        best = std::min(
            best, point_triangle(at(mesh, s[k]), at(mesh, t[0]), at(mesh, t[1]), at(mesh, t[2])));
        best = std::min(
            best, point_triangle(at(mesh, t[k]), at(mesh, s[0]), at(mesh, s[1]), at(mesh, s[2])));
        for (int l = 0; l < 3; ++l) {
          best = std::min(best, segment_segment(at(mesh, s[k]), at(mesh, s[(k + 1) % 3]),
                                                at(mesh, t[l]), at(mesh, t[(l + 1) % 3])));
        }
      }
    }
  }
  return best;
}

/// The largest distance of a point of the piece's triangles from the sphere of radius r about
/// (8, 8, 8): the farthest point of a triangle from the centre is a vertex, the nearest is the
/// point-triangle distance.
double sphere_error(const Mesh<3>& mesh, const Piece& piece, double r) {
  const V c = {8, 8, 8};
  double e = 0;
  for (const auto& t : piece.triangles) {
    double far = 0;
    for (int k = 0; k < 3; ++k) far = std::max(far, norm(sub(at(mesh, t[k]), c)));
    const double near = point_triangle(c, at(mesh, t[0]), at(mesh, t[1]), at(mesh, t[2]));
    e = std::max({e, std::abs(far - r), std::abs(near - r)});
  }
  return e;
}

TEST(Shell, TheTestBallsShellIsCorrectAndItsWallAtLeastT) {
  const double sigma = full_run() ? 0.25 : 0.5, t = 1.0;
  // δ = T + 3σ, as the CLI advises: the input then certifies the cavity's band, and the
  // certified ε is small enough for T − 2ε > 0 to say something at both σ.
  const Cdr<3> k = test_ball(sigma, t + 3 * sigma);
  const Operated<Cdr<3>> s = shell_with_stats<3>(k, t);
  std::size_t checked = 0;
  std::string first;
  EXPECT_EQ(check_exact_shell(s.image, 5 - t, 5, checked, first), 0u) << first;
  EXPECT_GT(checked, 0u);
  EXPECT_EQ(check_consistent<3>(s.image).violated, 0);
  // The cavity's certified claims (exterior claims inside the ball) all lie within radius 4.
  std::size_t cavity = 0;
  for_each_cell<3>(s.image.frame, 0, [&](const Index<3>& p) {
    const std::int32_t u = s.image.value(p);
    const Vec<3> c = s.image.frame.centre_point(p);
    const double rho = norm(sub({c[0], c[1], c[2]}, {8, 8, 8}));
    if (u <= 0 || rho >= 5) return;
    ++cavity;
    EXPECT_LE(rho + s.image.quant.rad(u).lo, 4 + 1e-9) << cell_text<3>(p, c, u);
  });
  EXPECT_GT(cavity, 0u);
  // The mesh: the outer surface and the cavity, each closed.
  const Mesh<3> mesh = to_mesh<3>(s.image);
  const MeshReport report = check_mesh<3>(mesh);
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented())
      << (report.problems.empty() ? "" : report.problems.front());
  const std::vector<Piece> pieces = pieces_of(mesh);
  ASSERT_EQ(pieces.size(), 2u);
  const Piece& outer = pieces[0].volume > 0 ? pieces[0] : pieces[1];
  const Piece& inner = pieces[0].volume > 0 ? pieces[1] : pieces[0];
  EXPECT_GT(outer.volume, 0);
  EXPECT_LT(inner.volume, 0);
  // ε: the certified mesh bound of issue 14 (every mesh point within ε of the boundary of every
  // shape the shell image is correct for), next to the error measured against the exact shell.
  const double eps_outer = sphere_error(mesh, outer, 5), eps_inner = sphere_error(mesh, inner, 4);
  const double measured = std::max(eps_outer, eps_inner);
  const double eps = mesh_bound(s.image, mesh).hausdorff_bound;
  EXPECT_GE(eps, measured) << "the certified bound is below the measured error";
  const double wall = surface_distance(mesh, outer, inner);
  std::cout << "[ shell ] test ball, sigma " << sigma << ", T " << t << ": " << checked
            << " claims checked, " << s.stats.cells_uncertified << " cells uncertified; mesh "
            << mesh.simplices.size() << " triangles; measured error (outer " << eps_outer
            << ", cavity " << eps_inner << "); certified eps " << eps << "; min wall " << wall
            << " >= T - 2 eps = " << t - 2 * eps << "\n";
  EXPECT_GT(t - 2 * eps, 0) << "the wall check would prove nothing";
  EXPECT_GE(wall, t - 2 * eps);
}

TEST(Shell, OutwardShellIsCorrect) {
  const Cdr<3> k = test_ball(0.25);
  ShellOptions<3> o;
  o.outward = true;
  const Cdr<3> s = shell<3>(k, 0.75, o);
  std::size_t checked = 0;
  std::string first;
  EXPECT_EQ(check_exact_shell(s, 5, 5.75, checked, first), 0u) << first;
  EXPECT_GT(checked, 0u);
  EXPECT_EQ(s.surround, s.quant.m);
}

TEST(Shell, ADrainHoleOpensTheCavity) {
  const Cdr<3> k = test_ball(0.25);
  ShellOptions<3> o;
  o.drains.push_back({Vec<3>{{8, 8, 8}}, 2.0, Vec<3>{{0, 0, 1}}});
  const Cdr<3> s = shell<3>(k, 1.0, o);
  const json capsule = {{"capsule", {{"a", {8, 8, 8}}, {"b", {8, 8, 16}}, {"radius", 1.0}}}};
  const json hollow = {{"difference", json::array({ball(5), ball(4)})}};
  const json exact = {{"difference", json::array({hollow, capsule})}};
  const oracle::Oracle shape(exact, 3);
  const oracle::BoundarySampler sampler = sampler_for<3>(shape, s.frame, 0.5, 0.125);
  const CheckReport r = check_cdr_weak<3>(s.frame, s.quant, values_of<3>(s), sampler);
  EXPECT_EQ(r.violated, 0u) << r.first;
  // One surface now: the cavity is open to the outside.
  const Mesh<3> mesh = to_mesh<3>(s);
  EXPECT_EQ(pieces_of(mesh).size(), 1u);
  EXPECT_TRUE(check_mesh<3>(mesh).closed());
  EXPECT_THROW(
      {
        ShellOptions<3> bad;
        bad.drains.push_back({Vec<3>{{8, 8, 8}}, 0.0, Vec<3>{{0, 0, 1}}});
        shell<3>(k, 1.0, bad);
      },
      Error);
}

TEST(Shell, TheBracketsShellStaysClosedManifoldAndOriented) {
  std::ifstream in(std::string(CEDAR_SOURCE_DIR) + "/examples/bracket.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Scene<3> scene = parse_scene_as<3>(text, "examples/bracket.json");
  const double sigma = 0.25;
  const Quant q = Quant::from_delta(2 * sigma, 8);
  const Cdr<3> k = to_cdr<3>(scene.shape, cedar::frame_for<3>(scene, sigma, q), q);
  const Cdr<3> s = shell<3>(k, 0.5);
  EXPECT_EQ(check_consistent<3>(s).violated, 0);
  const MeshReport report = check_mesh<3>(to_mesh<3>(s));
  EXPECT_TRUE(report.closed() && report.manifold() && report.oriented() && report.degenerate == 0)
      << (report.problems.empty() ? "" : report.problems.front());
}

TEST(Shell, RefusesBadThickness) {
  const Cdr<3> k = test_ball(0.5);
  EXPECT_THROW(shell<3>(k, 0.0), Error);
  EXPECT_THROW(shell<3>(k, -1.0), Error);
  EXPECT_THROW(shell<3>(k, std::nan("")), Error);
}

}  // namespace
}  // namespace cedar::test
