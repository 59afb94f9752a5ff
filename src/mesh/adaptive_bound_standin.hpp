#pragma once
// TEMPORARY STAND-IN for include/cedar/mesh_bound.hpp (branch mesh-bound, issue 14): the same
// interface, not certified (no outward rounding); deleted when mesh-bound is merged.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"

namespace cedar {

class BoundField {
 public:
  explicit BoundField(const Cdr<3>& cdr) : cdr_(cdr) {}
  double point(const Vec<3>& p) const { return triangle(p, p, p); }
  double triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, double) const {
    return triangle(a, b, c);
  }
  double triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const {
    // For one ball, d(q, B) is convex in q: its max over the triangle is at a vertex.
    const double s = cdr_.frame.sigma;
    const double reach = cdr_.quant.delta() + 2 * s;
    Index<3> lo, hi;
    for (int i = 0; i < 3; ++i) {
      const double mn = std::min({a[i], b[i], c[i]}) - reach,
                   mx = std::max({a[i], b[i], c[i]}) + reach;
      lo[i] = static_cast<std::int64_t>(std::floor((mn - cdr_.frame.origin[i]) / s - 0.5));
      hi[i] = static_cast<std::int64_t>(std::ceil((mx - cdr_.frame.origin[i]) / s - 0.5));
    }
    double in = std::numeric_limits<double>::infinity(), out = in;
    Index<3> p;
    for (p[2] = lo[2]; p[2] <= hi[2]; ++p[2])
      for (p[1] = lo[1]; p[1] <= hi[1]; ++p[1])
        for (p[0] = lo[0]; p[0] <= hi[0]; ++p[0]) {
          const std::int32_t u = cdr_.value(p);
          if (u == 0) continue;
          const double r = cdr_.quant.gamma * (std::abs(u) - 0.5);
          double worst = 0;
          for (const Vec<3>* v : {&a, &b, &c}) {
            double d2 = 0;
            for (int i = 0; i < 3; ++i) {
              const double x =
                  (*v)[i] - (cdr_.frame.origin[i] + s * (static_cast<double>(p[i]) + 0.5));
              d2 += x * x;
            }
            worst = std::max(worst, std::sqrt(d2) - r);
          }
          (u < 0 ? in : out) = std::min(u < 0 ? in : out, worst);
        }
    return std::max(in, out);
  }
  bool triangle_separates(const Vec<3>&, const Vec<3>&, const Vec<3>&) const { return false; }

 private:
  const Cdr<3>& cdr_;
};

struct MeshBound {
  double hausdorff_bound = 0;
  std::optional<double> hausdorff_bound_reverse;
  bool separates = false;
  double min_angle_p1 = 0;
  std::int64_t triangles = 0;
};

inline MeshBound mesh_bound(const Cdr<3>& cdr, const Mesh<3>& mesh, const Exec& = {}) {
  BoundField f(cdr);
  MeshBound r;
  for (const auto& t : mesh.simplices)
    r.hausdorff_bound =
        std::max(r.hausdorff_bound,
                 f.triangle(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]));
  r.triangles = static_cast<std::int64_t>(mesh.simplices.size());
  return r;
}

}  // namespace cedar
