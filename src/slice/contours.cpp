// Issue 16, docs/slices.md "Contours and their bound": the closed contours of a 2-D CDR by the
// marching simplices of SPEC §7 (to_mesh + polylines: closed, counterclockwise around interiors),
// tagged outer (signed area > 0) or hole (< 0), nested (parent: the smallest contour around one of
// its vertices), and bounded: each edge [a, b] of length L carries
// ε = max over X ∈ {int K, ext K} of (d(a, X) + d(b, X) + L)/2 (Lemmas 3 and 4), rounded up.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/error.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/slice.hpp"
#include "slice/disc_gaps.hpp"

namespace cedar {
namespace {

double signed_area(const std::vector<Vec<2>>& p) {
  double twice = 0.0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) {
    const Vec<2>& a = p[i];
    const Vec<2>& b = p[(i + 1) % n];
    twice += a[0] * b[1] - b[0] * a[1];
  }
  return 0.5 * twice;
}

/// Crossing-number test (the contours of one layer never touch, so any vertex decides).
bool inside(const std::vector<Vec<2>>& poly, const Vec<2>& x) {
  bool in = false;
  for (std::size_t i = 0, n = poly.size(), j = n - 1; i < n; j = i++) {
    const Vec<2>& a = poly[i];
    const Vec<2>& b = poly[j];
    if ((a[1] > x[1]) != (b[1] > x[1])) {
      const double t = (x[1] - a[1]) / (b[1] - a[1]);
      if (x[0] < a[0] + t * (b[0] - a[0])) in = !in;
    }
  }
  return in;
}

/// RU(‖a − b‖) and RU((g_a + g_b + L)/2). PRECONDITION: RoundingScope(upward).
[[gnu::noinline]] double edge_bound(const Vec<2>& a, const Vec<2>& b, double ga_in, double gb_in,
                                    double ga_out, double gb_out, double& length) {
  double s = 0.0;
  for (int i = 0; i < 2; ++i)
    s += upward::sqr(upward::sub(Interval::raw(a[i], a[i]), Interval::raw(b[i], b[i]))).hi;
  length = upward::sqrt_up(s);
  const double in = (std::max(ga_in, 0.0) + std::max(gb_in, 0.0) + length) * 0.5;
  const double out = (std::max(ga_out, 0.0) + std::max(gb_out, 0.0) + length) * 0.5;
  return std::max(in, out);
}

}  // namespace

double contour_point_bound(const Cdr<2>& section, const Vec<2>& p) {
  const detail::DiscGaps g = detail::disc_gaps(section, p);
  return std::max({g.interior, g.exterior, 0.0});
}

std::vector<Contour> contours(const Cdr<2>& section, const Exec& exec) {
  MeshOptions options;
  options.exec = exec;
  const Mesh<2> mesh = to_mesh<2>(section, options);
  std::vector<Contour> out;
  const detail::DiscGapFinder gaps_of(section);
  for (const Polyline& line : polylines(mesh)) {
    if (!line.closed) {
      throw Error("contours: the marching simplices gave an open chain of " +
                  std::to_string(line.vertices.size()) + " vertices (an internal error)");
    }
    Contour c;
    c.points.reserve(line.vertices.size());
    for (std::uint32_t v : line.vertices) c.points.push_back(mesh.vertices[v]);
    c.area = signed_area(c.points);
    c.hole = c.area < 0.0;
    const std::size_t n = c.points.size();
    std::vector<detail::DiscGaps> gaps(n);
    for (std::size_t i = 0; i < n; ++i) gaps[i] = gaps_of(c.points[i]);
    c.edge_bound.resize(n);
    double perimeter = 0.0;
    {
      const RoundingScope scope(RoundingScope::Mode::upward);
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t k = (i + 1) % n;
        double length = 0.0;
        c.edge_bound[i] = edge_bound(c.points[i], c.points[k], gaps[i].interior, gaps[k].interior,
                                     gaps[i].exterior, gaps[k].exterior, length);
        c.bound = std::max(c.bound, c.edge_bound[i]);
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<2>& a = c.points[i];
      const Vec<2>& b = c.points[(i + 1) % n];
      perimeter += std::hypot(a[0] - b[0], a[1] - b[1]);
    }
    c.perimeter = perimeter;
    out.push_back(std::move(c));
  }
  // Nesting: the parent is the smallest contour (by |area|) holding a vertex.
  for (std::size_t i = 0; i < out.size(); ++i) {
    double parent_area = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < out.size(); ++j) {
      if (j == i || std::fabs(out[j].area) <= std::fabs(out[i].area)) continue;
      if (!inside(out[j].points, out[i].points.front())) continue;
      ++out[i].depth;
      if (std::fabs(out[j].area) < parent_area) {
        parent_area = std::fabs(out[j].area);
        out[i].parent = static_cast<int>(j);
      }
    }
  }
  return out;
}

}  // namespace cedar
