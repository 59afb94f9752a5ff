#pragma once
// SPEC §7: the geometry of one simplex of a mesh (cofactor normal, measure, bounding centre), as
// the mesh checks, the measures and the intersection test use it. Internal to src/mesh.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "cedar/mesh.hpp"

namespace cedar::mesh_detail {

using std::size_t;
using std::uint32_t;

constexpr double factorial(int k) {
  double f = 1;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

/// det of an m×m matrix, m ≤ 3, rows given.
inline double det2(double a, double b, double c, double d) {
  return a * d - b * c;
}
inline double det3(const std::array<std::array<double, 3>, 3>& m) {
  return m[0][0] * det2(m[1][1], m[1][2], m[2][1], m[2][2]) -
         m[0][1] * det2(m[1][0], m[1][2], m[2][0], m[2][2]) +
         m[0][2] * det2(m[1][0], m[1][1], m[2][0], m[2][1]);
}

/// The cofactor normal N of the simplex p (n points): det[X, p₁ − p₀, …] = X · N.
template <int n>
Vec<n> cofactor_normal(const std::array<Vec<n>, n>& p) {
  Vec<n> N;
  if constexpr (n == 2) {
    const double dx = p[1][0] - p[0][0], dy = p[1][1] - p[0][1];
    N[0] = dy;
    N[1] = -dx;
  } else if constexpr (n == 3) {
    const double ax = p[1][0] - p[0][0], ay = p[1][1] - p[0][1], az = p[1][2] - p[0][2];
    const double bx = p[2][0] - p[0][0], by = p[2][1] - p[0][1], bz = p[2][2] - p[0][2];
    N[0] = ay * bz - az * by;
    N[1] = az * bx - ax * bz;
    N[2] = ax * by - ay * bx;
  } else {
    // G is 4×3 (columns p_j − p₀); N_i = (−1)^i det(G without row i).
    std::array<std::array<double, 3>, 4> g;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j)
        g[static_cast<size_t>(i)][static_cast<size_t>(j)] =
            p[static_cast<size_t>(j + 1)][i] - p[0][i];
    for (int i = 0; i < 4; ++i) {
      std::array<std::array<double, 3>, 3> m;
      int r = 0;
      for (int row = 0; row < 4; ++row) {
        if (row == i) continue;
        m[static_cast<size_t>(r++)] = g[static_cast<size_t>(row)];
      }
      N[i] = (i % 2 ? -1.0 : 1.0) * det3(m);
    }
  }
  return N;
}

template <int n>
double norm(const Vec<n>& v) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return std::sqrt(s);
}

template <int n>
bool finite(const Vec<n>& v) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

template <int n>
std::array<Vec<n>, n> points_of(const Mesh<n>& mesh, const typename Mesh<n>::Simplex& s) {
  std::array<Vec<n>, n> p;
  for (int j = 0; j < n; ++j) p[static_cast<size_t>(j)] = mesh.vertices[s[static_cast<size_t>(j)]];
  return p;
}

template <int n>
bool in_range(const Mesh<n>& mesh, const typename Mesh<n>::Simplex& s) {
  for (const uint32_t v : s)
    if (v >= mesh.vertices.size()) return false;
  return true;
}

/// The centre of the finite vertices' bounding box (0 when there is none). Blocks of vertices
/// are scanned in parallel (in the caller's arena) and their boxes merged in block order with
/// the serial scan's std::min / std::max, so that the result is the serial scan's, bit for bit
/// (which of +0 and −0 is kept included).
template <int n>
Vec<n> bounding_centre(const Mesh<n>& mesh) {
  struct Box {
    Vec<n> lo, hi;
    bool any = false;
  };
  constexpr size_t kBlock = size_t{1} << 16;  // vertices a task
  const size_t count = mesh.vertices.size();
  std::vector<Box> boxes((count + kBlock - 1) / kBlock);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, boxes.size()), [&](const auto& r) {
    for (size_t b = r.begin(); b != r.end(); ++b) {
      Box& box = boxes[b];
      for (int i = 0; i < n; ++i) {
        box.lo[i] = std::numeric_limits<double>::infinity();
        box.hi[i] = -std::numeric_limits<double>::infinity();
      }
      for (size_t k = b * kBlock, last = std::min(count, k + kBlock); k < last; ++k) {
        const Vec<n>& v = mesh.vertices[k];
        if (!finite<n>(v)) continue;
        box.any = true;
        for (int i = 0; i < n; ++i) {
          box.lo[i] = std::min(box.lo[i], v[i]);
          box.hi[i] = std::max(box.hi[i], v[i]);
        }
      }
    }
  });
  Vec<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = std::numeric_limits<double>::infinity();
    hi[i] = -std::numeric_limits<double>::infinity();
  }
  bool any = false;
  for (const Box& box : boxes) {
    if (!box.any) continue;
    any = true;
    for (int i = 0; i < n; ++i) {
      lo[i] = std::min(lo[i], box.lo[i]);
      hi[i] = std::max(hi[i], box.hi[i]);
    }
  }
  Vec<n> c{};
  if (any)
    for (int i = 0; i < n; ++i) c[i] = lo[i] + (hi[i] - lo[i]) / 2;
  return c;
}

/// det[v₀ − c, …, v_{n−1} − c] = (v₀ − c) · N.
template <int n>
double cone_determinant(const std::array<Vec<n>, n>& p, const Vec<n>& N, const Vec<n>& c) {
  double d = 0;
  for (int i = 0; i < n; ++i) d += (p[0][i] - c[i]) * N[i];
  return d;
}

/// The report's sums: Σ simplex_area and (1/n!) Σ det[v₀ − c, …] (mesh.hpp's mesh_area and
/// mesh_volume), each only when asked for. The terms are computed in parallel (inside the
/// caller's arena) and added in simplex order, so the sums are those of one serial loop, bit for
/// bit, for any thread count. Defined in mesh_measures.cpp.
struct MeshSums {
  double area = 0.0, volume = 0.0;
};
template <int n>
MeshSums mesh_sums(const Mesh<n>& mesh, bool area, bool volume);

/// The terms of simplex s in mesh_sums: its measure |N| / (n−1)! and det[v₀ − c, …] = (v₀ − c) ·
/// N, N its cofactor normal, both 0 when a vertex index is out of range (16 bytes: the batch of
/// terms is written and read once per simplex).
struct SimplexTerms {
  double area = 0.0, volume = 0.0;
};
/// Sets t to simplex s's terms and `p` to its points; false (t zero, p untouched) when a vertex
/// index is out of range.
template <int n>
bool simplex_terms(const Mesh<n>& mesh, size_t s, const Vec<n>& c, std::array<Vec<n>, n>& p,
                   SimplexTerms& t) {
  if (!in_range<n>(mesh, mesh.simplices[s])) {
    t = SimplexTerms{};
    return false;
  }
  p = points_of<n>(mesh, mesh.simplices[s]);
  const Vec<n> N = cofactor_normal<n>(p);
  t.area = norm<n>(N) / factorial(n - 1);
  t.volume = cone_determinant<n>(p, N, c);
  return true;
}

/// mesh_sums' loop, shared with check_mesh (which classifies the simplices in the same pass,
/// issue 19): the simplices [0, count) in batches of kSumBatch, each batch in pieces of kSumPiece
/// (piece k holds [k·kSumPiece, (k + 1)·kSumPiece) ∩ [0, count)), run in parallel (inside the
/// caller's arena), each by one task: piece(k, first, last, terms) stores the terms of simplex s
/// at terms[s − batch start]. The terms are then added in simplex order, area and volume apart,
/// from +0 (a zero term leaves a partial sum as it was): the sums of one serial loop, bit for bit,
/// for any thread count. The volume is divided by n! at the end. The additions are one chain of
/// dependent instructions, on one thread: while the caller adds a batch, the next batch's terms
/// are computed by the other threads (two buffers), so that the chain does not leave them idle.
constexpr size_t kSumPiece = size_t{1} << 14, kSumBatch = size_t{1} << 16;
template <int n, class Piece>
MeshSums sum_in_order(size_t count, Piece&& piece) {
  static_assert(kSumBatch % kSumPiece == 0);
  std::array<std::vector<SimplexTerms>, 2> terms;
  terms[0].resize(std::min(kSumBatch, count));
  if (count > kSumBatch) terms[1].resize(kSumBatch);
  const auto compute = [&](size_t first, SimplexTerms* into) {
    const size_t m = std::min(kSumBatch, count - first);
    const size_t pieces = (m + kSumPiece - 1) / kSumPiece;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pieces, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t k = r.begin(); k != r.end(); ++k) {
                          const size_t lo = first + k * kSumPiece;
                          piece(lo / kSumPiece, lo, std::min(count, lo + kSumPiece), into - first);
                        }
                      });
  };
  MeshSums sums;
  if (count > 0) compute(0, terms[0].data());
  for (size_t first = 0, b = 0; first < count; first += kSumBatch, ++b) {
    const size_t next = first + kSumBatch;
    tbb::task_group ahead;
    if (next < count) ahead.run([&, next, b] { compute(next, terms[(b + 1) % 2].data()); });
    const SimplexTerms* t = terms[b % 2].data();
    double area = sums.area, volume = sums.volume;
    for (size_t i = 0, m = std::min(kSumBatch, count - first); i < m; ++i) {
      area += t[i].area;
      volume += t[i].volume;
    }
    sums.area = area;
    sums.volume = volume;
    ahead.wait();  // rethrows what the next batch's pieces threw (cancellation)
  }
  sums.volume /= factorial(n);
  return sums;
}

}  // namespace cedar::mesh_detail
