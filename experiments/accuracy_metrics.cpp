// SPEC §8 [seed §10.1]: the accuracy metrics of an extracted mesh of a ball (see the header).

#include "accuracy_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "cedar/error.hpp"

namespace cedar::experiments {
namespace {

double norm(const Vec<3>& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}
Vec<3> minus(const Vec<3>& a, const Vec<3>& b) {
  return Vec<3>{{a[0] - b[0], a[1] - b[1], a[2] - b[2]}};
}
Vec<3> cross(const Vec<3>& a, const Vec<3>& b) {
  return Vec<3>{{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
double dot(const Vec<3>& a, const Vec<3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/// The angle between a and b in degrees, accurate for small angles (atan2 of |a×b| and a·b).
double angle_degrees(const Vec<3>& a, const Vec<3>& b) {
  return std::atan2(norm(cross(a, b)), dot(a, b)) * 180.0 / std::numbers::pi;
}

void check_indices(const Mesh<3>& mesh) {
  for (std::size_t s = 0; s < mesh.simplices.size(); ++s) {
    for (const std::uint32_t v : mesh.simplices[s]) {
      if (v >= mesh.vertices.size()) {
        throw Error("mesh metrics: triangle " + std::to_string(s) + " has vertex index " +
                    std::to_string(v) + ", but the mesh has " +
                    std::to_string(mesh.vertices.size()) + " vertices");
      }
    }
  }
}

Vec<3> centroid(const Mesh<3>& mesh, const Mesh<3>::Simplex& t) {
  Vec<3> c{};
  for (const std::uint32_t v : t)
    for (int i = 0; i < 3; ++i) c[i] += mesh.vertices[v][i] / 3.0;
  return c;
}

std::uint8_t channel(double x) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0));
}
Rgb mix(const std::array<double, 3>& a, const std::array<double, 3>& b, double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 1.0;
  return Rgb{channel(a[0] + (b[0] - a[0]) * t), channel(a[1] + (b[1] - a[1]) * t),
             channel(a[2] + (b[2] - a[2]) * t)};
}

}  // namespace

std::vector<double> vertex_errors(const Mesh<3>& mesh, const Sphere& sphere) {
  std::vector<double> e(mesh.vertices.size());
  for (std::size_t v = 0; v < e.size(); ++v)
    e[v] = norm(minus(mesh.vertices[v], sphere.centre)) - sphere.radius;
  return e;
}

std::vector<double> vertex_weights(const Mesh<3>& mesh) {
  check_indices(mesh);
  std::vector<double> w(mesh.vertices.size(), 0.0);
  for (std::size_t s = 0; s < mesh.simplices.size(); ++s) {
    const double a = simplex_area<3>(mesh, s);
    for (const std::uint32_t v : mesh.simplices[s]) w[v] += a / 3.0;
  }
  return w;
}

std::vector<double> normal_errors(const Mesh<3>& mesh, const Sphere& sphere) {
  check_indices(mesh);
  std::vector<double> angles(mesh.simplices.size());
  for (std::size_t s = 0; s < mesh.simplices.size(); ++s) {
    const Vec<3> n = simplex_normal<3>(mesh, s);
    const Vec<3> radial = minus(centroid(mesh, mesh.simplices[s]), sphere.centre);
    angles[s] = norm(n) > 0 && norm(radial) > 0 ? angle_degrees(n, radial) : 180.0;
  }
  return angles;
}

MeshMetrics measure(const Mesh<3>& mesh, const Sphere& sphere) {
  if (mesh.simplices.empty()) throw Error("mesh metrics: the mesh has no triangles");
  check_indices(mesh);
  MeshMetrics r;
  r.triangles = static_cast<std::int64_t>(mesh.simplices.size());
  const std::vector<double> e = vertex_errors(mesh, sphere), w = vertex_weights(mesh);
  double weight = 0.0, sum = 0.0, sum_sq = 0.0;
  for (std::size_t v = 0; v < e.size(); ++v) {
    if (w[v] <= 0.0) continue;  // unused (or only in zero-area triangles)
    ++r.vertices;
    if (e[v] < 0) r.vertex.maxn = std::max(r.vertex.maxn, -e[v]);
    if (e[v] > 0) r.vertex.maxp = std::max(r.vertex.maxp, e[v]);
    weight += w[v];
    sum += w[v] * e[v];
    sum_sq += w[v] * e[v] * e[v];
  }
  r.area = weight;
  r.vertex.avge = weight > 0 ? sum / weight : 0.0;
  r.vertex.rmse = weight > 0 ? std::sqrt(sum_sq / weight) : 0.0;

  const std::vector<double> angles = normal_errors(mesh, sphere);
  r.normal.mu = std::numeric_limits<double>::infinity();
  double area = 0.0, angle_sq = 0.0;
  for (std::size_t s = 0; s < angles.size(); ++s) {
    const double a = simplex_area<3>(mesh, s);
    r.normal.mu = std::min(r.normal.mu, angles[s]);
    r.normal.alpha = std::max(r.normal.alpha, angles[s]);
    area += a;
    angle_sq += a * angles[s] * angles[s];
  }
  r.normal.rmsn = area > 0 ? std::sqrt(angle_sq / area) : 0.0;
  return r;
}

Rgb vertex_error_colour(double e, const VertexErrors& range) {
  constexpr std::array<double, 3> gray{0.6, 0.6, 0.6}, magenta{1.0, 0.0, 1.0}, green{0.0, 0.8, 0.0};
  if (e > 0) return mix(gray, magenta, range.maxp > 0 ? e / range.maxp : 1.0);
  if (e < 0) return mix(gray, green, range.maxn > 0 ? -e / range.maxn : 1.0);
  return mix(gray, gray, 0.0);
}

Rgb normal_colour(const Vec<3>& n) {
  return Rgb{channel((n[0] + 1) / 2), channel((n[1] + 1) / 2), channel((n[2] + 1) / 2)};
}

Rgb normal_error_colour(double degrees, const NormalErrors& range) {
  constexpr std::array<double, 3> cyan{0.0, 1.0, 1.0}, red{1.0, 0.0, 0.0};
  const double span = range.alpha - range.mu;
  return mix(cyan, red, span > 0 ? (degrees - range.mu) / span : 0.0);
}

Mesh<3> coloured(const Mesh<3>& mesh, const Sphere& sphere, ColourRule rule) {
  Mesh<3> out = mesh;
  out.vertex_colours.assign(mesh.vertices.size(), Rgb{153, 153, 153});
  out.simplex_scalars.clear();
  const MeshMetrics metrics = measure(mesh, sphere);
  if (rule == ColourRule::vertex_error) {
    const std::vector<double> e = vertex_errors(mesh, sphere);
    for (std::size_t v = 0; v < e.size(); ++v)
      out.vertex_colours[v] = vertex_error_colour(e[v], metrics.vertex);
    return out;
  }
  const std::vector<double> angles = normal_errors(mesh, sphere);
  out.simplex_scalars.assign(angles.begin(), angles.end());
  std::vector<Vec<3>> normal_sum(mesh.vertices.size(), Vec<3>{});
  std::vector<double> angle_sum(mesh.vertices.size(), 0.0), area_sum(mesh.vertices.size(), 0.0);
  for (std::size_t s = 0; s < mesh.simplices.size(); ++s) {
    const Vec<3> n = simplex_normal<3>(mesh, s);  // length 2·area: area-weighted already
    const double a = simplex_area<3>(mesh, s);
    for (const std::uint32_t v : mesh.simplices[s]) {
      for (int i = 0; i < 3; ++i) normal_sum[v][i] += n[i];
      angle_sum[v] += a * angles[s];
      area_sum[v] += a;
    }
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (area_sum[v] <= 0) continue;
    if (rule == ColourRule::normal) {
      const double len = norm(normal_sum[v]);
      Vec<3> unit{};
      if (len > 0)
        for (int i = 0; i < 3; ++i) unit[i] = normal_sum[v][i] / len;
      out.vertex_colours[v] = normal_colour(unit);
    } else {
      out.vertex_colours[v] = normal_error_colour(angle_sum[v] / area_sum[v], metrics.normal);
    }
  }
  return out;
}

}  // namespace cedar::experiments
