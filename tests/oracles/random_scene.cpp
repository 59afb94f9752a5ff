// Seeded random scene generators. See random_scene.hpp.

#include "oracles/random_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "oracles/scene_oracle.hpp"

namespace cedar::oracle {
namespace {

using json = nlohmann::json;
using V4 = std::array<double, 4>;
using Rng = std::mt19937_64;

constexpr double kDomain = 16.0;
constexpr double kPi = 3.14159265358979323846;

double u01(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
double uni(Rng& rng, double a, double b) {
  return a + (b - a) * u01(rng);
}
int pick(Rng& rng, int n) {
  return static_cast<int>(rng() % static_cast<std::uint64_t>(n));
}
bool chance(Rng& rng, double p) {
  return u01(rng) < p;
}
double snap8(double x) {
  return std::round(x * 8.0) / 8.0;
}

[[noreturn]] void bad(const std::string& what) {
  throw std::runtime_error("cedar::oracle: random scene: " + what);
}

void check_dim(int dim) {
  if (dim < 1 || dim > 4) bad("dimension must be 1..4, got " + std::to_string(dim));
}

// A random direction (unit vector) in n dimensions, by rejection in the cube.
V4 direction(Rng& rng, int n) {
  while (true) {
    V4 v{};
    double s = 0;
    for (int i = 0; i < n; ++i) {
      v[i] = uni(rng, -1, 1);
      s += v[i] * v[i];
    }
    if (s < 0.04 || s > 1) continue;
    const double r = std::sqrt(s);
    for (int i = 0; i < n; ++i) v[i] /= r;
    return v;
  }
}

// A rotation axis for 3-D: sometimes axis-aligned, any length.
V4 rotation_axis(Rng& rng) {
  V4 a{};
  if (chance(rng, 0.25)) {
    a[pick(rng, 3)] = chance(rng, 0.5) ? 1.0 : uni(rng, 0.5, 3.0);
    return a;
  }
  a = direction(rng, 3);
  const double len = uni(rng, 0.5, 2.0);
  for (int i = 0; i < 3; ++i) a[i] *= len;
  return a;
}

double random_degrees(Rng& rng) {
  static constexpr double kSpecial[] = {90, 45, 30, 180, -90, 270, 60, 135};
  if (chance(rng, 0.25)) return kSpecial[pick(rng, 8)];
  return uni(rng, -180, 360);
}

// Interval policy: turns scalars into [x − t, x + t] when enabled.
struct Tol {
  bool on = false;
  Rng* rng = nullptr;
  int count = 0;
  // tmax: the largest half-width allowed; force: always an interval (when on).
  json sc(double x, double tmax, bool force = false) {
    if (!on || !(tmax > 0) || !(force || chance(*rng, 0.3))) return json(x);
    const double t = tmax * std::pow(10.0, uni(*rng, -2.0, 0.0));
    ++count;
    return json::array({x - t, x + t});
  }
  json vec(const V4& v, int n, double tmax) {
    json a = json::array();
    for (int i = 0; i < n; ++i) a.push_back(sc(v[i], tmax));
    return a;
  }
};

json jvec(const V4& v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i) a.push_back(v[i]);
  return a;
}

json node(const char* type, json body) {
  json j = json::object();
  j[type] = std::move(body);
  return j;
}

// World-space parameters of one primitive, centred at the origin of its frame.
struct Prim {
  std::string kind;
  int n = 3;
  double r = 0;    // ball radius, rounded radius, capsule / cylinder radius, torus minor
  V4 h{};          // box half extents
  double len = 0;  // capsule half-length
  double H = 0;    // cylinder half_length
  double R = 0;    // torus major
  V4 dir{};        // capsule direction (unit), cylinder / torus axis, half-space normal
  double ext = 0;  // bounding radius about the centre
  double thick = 0;
};

double norm(const V4& v, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return std::sqrt(s);
}

// Sizes are drawn in [lo_size, hi_size]-ish ranges scaled by `k` (1 for primitive scenes).
Prim random_prim(const std::string& kind, int n, Rng& rng, bool thin, double k) {
  Prim p;
  p.kind = kind;
  p.n = n;
  if (kind == "ball") {
    p.r = thin ? uni(rng, 0.2, 0.4) : k * uni(rng, 0.5, 6.0);
    p.ext = p.r;
    p.thick = p.r;
  } else if (kind == "box" || kind == "rounded_box") {
    const bool rounded = kind == "rounded_box";
    for (int i = 0; i < n; ++i) p.h[i] = k * (rounded ? uni(rng, 0.5, 3.5) : uni(rng, 0.5, 4.0));
    if (rounded) p.r = thin ? uni(rng, 0.03, 0.1) : k * uni(rng, 0.1, 1.5);
    if (thin) p.h[pick(rng, n)] = rounded ? uni(rng, 0.02, 0.1) : uni(rng, 0.05, 0.2);
    p.ext = norm(p.h, n) + p.r;
    p.thick = *std::min_element(p.h.begin(), p.h.begin() + n) + p.r;
  } else if (kind == "half_space") {
    p.dir = direction(rng, n);
    const double len = uni(rng, 0.5, 3.0);
    for (int i = 0; i < n; ++i) p.dir[i] *= len;
    p.ext = 0;
    p.thick = 1;
  } else if (kind == "capsule") {
    p.dir = direction(rng, n);
    p.len = chance(rng, 0.03) ? 0.0 : k * uni(rng, 0.5, 4.0);
    p.r = thin ? uni(rng, 0.05, 0.2) : k * uni(rng, 0.5, 3.0);
    p.ext = p.len + p.r;
    p.thick = p.r;
  } else if (kind == "cylinder") {
    p.dir = direction(rng, 3);
    const double len = chance(rng, 0.3) ? 1.0 : uni(rng, 0.5, 2.0);
    for (int i = 0; i < 3; ++i) p.dir[i] *= len;
    p.r = k * uni(rng, 0.5, 4.0);
    p.H = k * uni(rng, 0.5, 4.0);
    if (thin) (chance(rng, 0.5) ? p.H : p.r) = uni(rng, 0.05, 0.2);
    p.ext = std::hypot(p.r, p.H);
    p.thick = std::min(p.r, p.H);
  } else if (kind == "torus") {
    p.dir = direction(rng, 3);
    const double len = chance(rng, 0.3) ? 1.0 : uni(rng, 0.5, 2.0);
    for (int i = 0; i < 3; ++i) p.dir[i] *= len;
    p.R = k * uni(rng, 1.0, 5.0);
    p.r = thin ? uni(rng, 0.05, 0.2) : uni(rng, 0.25, std::min(0.8 * p.R, 2.5 * k));
    p.ext = p.R + p.r;
    p.thick = p.r;
  } else {
    bad("unknown primitive kind '" + kind + "'");
  }
  if (p.ext > 7.5) {  // keep the bounding ball inside the domain
    const double f = 7.5 / p.ext;
    p.r *= f, p.len *= f, p.H *= f, p.R *= f, p.ext *= f, p.thick *= f;
    for (auto& x : p.h) x *= f;
  }
  return p;
}

// The primitive's JSON in a frame where it is centred at q and every length is multiplied by f.
json emit(const Prim& p, const V4& q, double f, Tol& tol) {
  const int n = p.n;
  auto size_tol = [&](double x) { return std::min(0.05, 0.25 * x); };
  json b = json::object();
  if (p.kind == "ball") {
    b["center"] = tol.vec(q, n, 0.05);
    b["radius"] = tol.sc(p.r * f, size_tol(p.r * f), true);
  } else if (p.kind == "box" || p.kind == "rounded_box") {
    b["center"] = tol.vec(q, n, 0.05);
    json half = json::array();
    for (int i = 0; i < n; ++i) half.push_back(tol.sc(p.h[i] * f, size_tol(p.h[i] * f), i == 0));
    b["half"] = half;
    if (p.kind == "rounded_box") b["radius"] = tol.sc(p.r * f, size_tol(p.r * f));
  } else if (p.kind == "half_space") {
    double off = 0;
    for (int i = 0; i < n; ++i) off += p.dir[i] * q[i];
    b["normal"] = tol.vec(p.dir, n, 0.02 * norm(p.dir, n) / n);
    b["offset"] = tol.sc(off, 0.05, true);
  } else if (p.kind == "capsule") {
    V4 a{}, c{};
    for (int i = 0; i < n; ++i) {
      a[i] = q[i] - p.len * f * p.dir[i];
      c[i] = q[i] + p.len * f * p.dir[i];
    }
    b["a"] = tol.vec(a, n, 0.05);
    b["b"] = p.len == 0 ? jvec(a, n) : tol.vec(c, n, 0.05);
    b["radius"] = tol.sc(p.r * f, size_tol(p.r * f), true);
  } else if (p.kind == "cylinder") {
    b["center"] = tol.vec(q, n, 0.05);
    b["axis"] = tol.vec(p.dir, n, 0.02 * norm(p.dir, n) / 3);
    b["radius"] = tol.sc(p.r * f, size_tol(p.r * f), true);
    b["half_length"] = tol.sc(p.H * f, size_tol(p.H * f));
  } else {  // torus
    b["center"] = tol.vec(q, n, 0.05);
    b["axis"] = tol.vec(p.dir, n, 0.02 * norm(p.dir, n) / 3);
    const double gap = (p.R - p.r) * f;
    b["major"] = tol.sc(p.R * f, std::min(size_tol(p.R * f), 0.2 * gap));
    b["minor"] = tol.sc(p.r * f, std::min(size_tol(p.r * f), 0.2 * gap), true);
  }
  return node(p.kind.c_str(), std::move(b));
}

// An affine map x -> A x + b (n <= 4).
struct Affine {
  double A[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  V4 b{};
};

// The forward rotation matrix (2-D counterclockwise, 3-D right-hand rule about `axis`).
void rotation(int n, double deg, const V4& axis, double M[4][4]) {
  const double th = deg * kPi / 180, c = std::cos(th), s = std::sin(th);
  if (n == 2) {
    M[0][0] = c, M[0][1] = -s, M[1][0] = s, M[1][1] = c;
    return;
  }
  const double len = norm(axis, 3);
  const double k[3] = {axis[0] / len, axis[1] / len, axis[2] / len};
  const double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M[i][j] = (i == j ? c : 0.0) + s * K[i][j] + (1 - c) * k[i] * k[j];
}

struct Step {
  enum Type { kTranslate, kRotate, kScale } type = kTranslate;
  V4 t{};
  double deg = 0;
  V4 axis{};
  double s = 1;
};

// A 1–3 step chain of translate / rotate / uniform scale (outermost first).
std::vector<Step> random_chain(int n, Rng& rng) {
  std::vector<Step> chain(static_cast<std::size_t>(1 + pick(rng, 3)));
  double total = 1;
  for (auto& st : chain) {
    const int kinds = n == 2 || n == 3 ? 3 : 2;
    int t = pick(rng, kinds);
    if (kinds == 2 && t == 1) t = 2;  // no rotate in 1-D / 4-D
    if (t == 0) {
      st.type = Step::kTranslate;
      for (int i = 0; i < n; ++i) st.t[i] = uni(rng, -4, 4);
    } else if (t == 1) {
      st.type = Step::kRotate;
      st.deg = random_degrees(rng);
      if (n == 3) st.axis = rotation_axis(rng);
    } else {
      st.type = Step::kScale;
      double s = chance(rng, 0.5) ? uni(rng, 0.5, 1.0) : uni(rng, 1.0, 2.0);
      if (total * s > 4 || total * s < 0.25) s = 1 / s;
      total *= s;
      st.s = chance(rng, 0.1) ? -s : s;
    }
  }
  return chain;
}

Affine compose(const std::vector<Step>& chain, int n) {
  Affine f;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    if (it->type == Step::kTranslate) {
      for (int i = 0; i < n; ++i) f.b[i] += it->t[i];
    } else {
      double M[4][4] = {};
      if (it->type == Step::kScale) {
        for (int i = 0; i < n; ++i) M[i][i] = it->s;
      } else {
        rotation(n, it->deg, it->axis, M);
      }
      Affine g;
      for (int i = 0; i < n; ++i) {
        g.b[i] = 0;
        for (int j = 0; j < n; ++j) {
          g.A[i][j] = 0;
          for (int l = 0; l < n; ++l) g.A[i][j] += M[i][l] * f.A[l][j];
          g.b[i] += M[i][j] * f.b[j];
        }
      }
      f = g;
    }
  }
  return f;
}

json wrap_chain(const std::vector<Step>& chain, int n, json shape, Tol& tol) {
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    json b = json::object();
    if (it->type == Step::kTranslate) {
      b["by"] = tol.vec(it->t, n, 0.05);
      b["shape"] = std::move(shape);
      shape = node("translate", std::move(b));
    } else if (it->type == Step::kRotate) {
      b["degrees"] = tol.sc(it->deg, 0.5);
      if (n == 3) b["axis"] = tol.vec(it->axis, 3, 0.02 * norm(it->axis, 3) / 3);
      b["shape"] = std::move(shape);
      shape = node("rotate", std::move(b));
    } else {
      b["by"] = it->s;
      b["shape"] = std::move(shape);
      shape = node("scale", std::move(b));
    }
  }
  return shape;
}

json scene_of(int n, json shape) {
  json s = json::object();
  s["dimension"] = n;
  json lo = json::array(), hi = json::array();
  for (int i = 0; i < n; ++i) {
    lo.push_back(0);
    hi.push_back(16);
  }
  s["domain"] = {{"min", lo}, {"max", hi}};
  s["shape"] = std::move(shape);
  return s;
}

// ---------------------------------------------------------------------------------------------
// CSG

class Csg {
 public:
  Csg(int n, Rng& rng) : n_(n), rng_(rng) {
    for (int i = 0; i < n; ++i) c0_[i] = uni(rng, 7, 9);
  }

  json build(int k) {
    if (k == 1) return wrap(leaf(), false);
    if (chance(rng_, 0.15)) {
      json special = chance(rng_, 0.5) ? touching() : shell();
      if (k == 2) return wrap(std::move(special), true);
      return wrap(combine({std::move(special), build(k - 2)}), true);
    }
    const int parts = k >= 3 && chance(rng_, 0.3) ? 3 : 2;
    // A random composition of k into `parts` positive parts.
    std::vector<int> sizes(static_cast<std::size_t>(parts), 1);
    for (int r = k - parts; r > 0; --r) ++sizes[static_cast<std::size_t>(pick(rng_, parts))];
    std::vector<json> kids;
    for (int s : sizes) kids.push_back(build(s));
    return wrap(combine(std::move(kids)), true);
  }

 private:
  json combine(std::vector<json> kids) {
    const double u = u01(rng_);
    const char* op = u < 0.4 ? "union" : u < 0.65 ? "intersection" : "difference";
    json arr = json::array();
    for (auto& kid : kids) arr.push_back(std::move(kid));
    return node(op, std::move(arr));
  }

  V4 near_centre(double spread) {
    V4 c{};
    for (int i = 0; i < n_; ++i) c[i] = c0_[i] + uni(rng_, -spread, spread);
    return c;
  }

  json leaf() {
    const auto kinds = primitive_kinds(n_);
    std::string kind;
    do {
      kind = kinds[static_cast<std::size_t>(pick(rng_, static_cast<int>(kinds.size())))];
    } while (kind == "half_space" && chance(rng_, 0.6));
    const bool thin = chance(rng_, 0.15);
    const Prim p = random_prim(kind, n_, rng_, thin, 0.7);
    const V4 c = near_centre(3);
    Tol none;
    json shape;
    if ((n_ == 2 || n_ == 3) && chance(rng_, 0.35)) {
      shape = emit(p, V4{}, 1, none);
      json rb = json::object();
      rb["degrees"] = random_degrees(rng_);
      if (n_ == 3) rb["axis"] = jvec(rotation_axis(rng_), 3);
      rb["shape"] = std::move(shape);
      json tb = json::object();
      tb["by"] = jvec(c, n_);
      tb["shape"] = node("rotate", std::move(rb));
      shape = node("translate", std::move(tb));
    } else {
      shape = emit(p, c, 1, none);
    }
    if (chance(rng_, 0.25)) {
      json ob = json::object();
      ob["by"] = chance(rng_, 0.5) ? uni(rng_, 0.05, 1.0) : -uni(rng_, 0.05, 0.45) * p.thick;
      ob["shape"] = std::move(shape);
      shape = node("offset", std::move(ob));
    }
    return shape;
  }

  json box(const V4& c, const V4& h) {
    return node("box", {{"center", jvec(c, n_)}, {"half", jvec(h, n_)}});
  }
  json ball(const V4& c, double r) {
    return node("ball", {{"center", jvec(c, n_)}, {"radius", r}});
  }

  // Two exactly touching primitives (1/8 grid): boxes sharing (part of) a face, tangent balls.
  json touching() {
    const int a = pick(rng_, n_);
    V4 c1{}, c2{};
    for (int i = 0; i < n_; ++i) c1[i] = snap8(c0_[i] + uni(rng_, -2, 2));
    c2 = c1;
    json p1, p2;
    if (chance(rng_, 0.5)) {
      V4 h1{}, h2{};
      for (int i = 0; i < n_; ++i) {
        h1[i] = snap8(uni(rng_, 0.5, 2.5));
        h2[i] = chance(rng_, 0.5) ? h1[i] : snap8(uni(rng_, 0.5, 2.5));
        if (i != a && chance(rng_, 0.3)) c2[i] += snap8(uni(rng_, -0.5, 0.5));
      }
      c2[a] += (chance(rng_, 0.5) ? 1 : -1) * (h1[a] + h2[a]);
      p1 = box(c1, h1);
      p2 = box(c2, h2);
    } else {
      const double r1 = snap8(uni(rng_, 1, 3)), r2 = snap8(uni(rng_, 0.5, 2.5));
      c2[a] += (chance(rng_, 0.5) ? 1 : -1) * (r1 + r2);
      p1 = ball(c1, r1);
      p2 = ball(c2, r2);
    }
    return node(chance(rng_, 0.6) ? "union" : "difference", json::array({p1, p2}));
  }

  // A thin shell: a ball or box minus a concentric smaller one.
  json shell() {
    const V4 c = near_centre(1.5);
    const double t = uni(rng_, 0.08, 0.3);
    if (chance(rng_, 0.5)) {
      const double r = uni(rng_, 1.5, 4);
      return node("difference", json::array({ball(c, r), ball(c, r - t)}));
    }
    V4 h{}, hi{};
    for (int i = 0; i < n_; ++i) {
      h[i] = uni(rng_, 1, 3);
      hi[i] = h[i] - t;
    }
    return node("difference", json::array({box(c, h), box(c, hi)}));
  }

  // Sometimes a complement and / or a transform of the subtree (about the cluster centre).
  json wrap(json shape, bool composite) {
    if (composite && chance(rng_, 0.1)) shape = node("complement", std::move(shape));
    if (!chance(rng_, composite ? 0.25 : 0.15)) return shape;
    const int t = pick(rng_, 4);
    auto about_centre = [&](json inner, const char* type, json params) {
      json neg = json::array(), pos = json::array();
      for (int i = 0; i < n_; ++i) {
        neg.push_back(-c0_[i]);
        pos.push_back(c0_[i]);
      }
      json b = std::move(params);
      b["shape"] = node("translate", {{"by", neg}, {"shape", std::move(inner)}});
      return node("translate", {{"by", pos}, {"shape", node(type, std::move(b))}});
    };
    if (t == 0) {
      V4 d{};
      for (int i = 0; i < n_; ++i) d[i] = uni(rng_, -1.5, 1.5);
      return node("translate", {{"by", jvec(d, n_)}, {"shape", std::move(shape)}});
    }
    if (t == 1 && (n_ == 2 || n_ == 3)) {
      json params = {{"degrees", random_degrees(rng_)}};
      if (n_ == 3) params["axis"] = jvec(rotation_axis(rng_), 3);
      return about_centre(std::move(shape), "rotate", std::move(params));
    }
    if (t == 2 || t == 1) {
      const double s = uni(rng_, 0.7, 1.4) * (chance(rng_, 0.1) ? -1 : 1);
      return about_centre(std::move(shape), "scale", {{"by", s}});
    }
    V4 s{};
    const bool equal = chance(rng_, 0.05);
    for (int i = 0; i < n_; ++i) s[i] = equal && i > 0 ? s[0] : uni(rng_, 0.6, 1.5);
    if (!equal && chance(rng_, 0.1)) s[pick(rng_, n_)] *= -1;
    return about_centre(std::move(shape), "scale", {{"by", jvec(s, n_)}});
  }

  int n_;
  Rng& rng_;
  V4 c0_{};
};

// True when a coarse lattice of the domain has both certainly-inside and certainly-outside points.
bool nontrivial(const json& shape, int n) {
  const Oracle o(shape, n);
  const int m = n <= 3 ? 17 : 9;
  std::vector<double> p(static_cast<std::size_t>(n));
  std::vector<int> j(static_cast<std::size_t>(n), 0);
  bool in = false, out = false;
  long long total = 1;
  for (int i = 0; i < n; ++i) total *= m;
  for (long long idx = 0; idx < total && !(in && out); ++idx) {
    for (int i = 0; i < n; ++i) p[i] = 0.5 + j[i] * (kDomain - 1) / (m - 1);
    const int s = o.membership(p);
    in = in || s < 0;
    out = out || s > 0;
    for (int i = 0; i < n && ++j[i] == m; ++i) j[i] = 0;
  }
  return in && out;
}

}  // namespace

std::vector<std::string> primitive_kinds(int dim) {
  check_dim(dim);
  std::vector<std::string> k = {"ball", "box", "rounded_box", "half_space", "capsule"};
  if (dim == 3) {
    k.emplace_back("cylinder");
    k.emplace_back("torus");
  }
  return k;
}

nlohmann::json dyadic_primitive_scene(int dim, std::string_view primitive, std::mt19937_64& rng,
                                      double sigma, double gamma) {
  if (!(sigma > 0) || !(gamma > 0)) bad("dyadic_primitive_scene: sigma and gamma must be > 0");
  const int n = dim;
  const double half = sigma / 2;  // centres and faces of cells of an origin-0 (or σ-aligned) grid
  // A point of the σ/2 lattice near the domain's centre, and a size that is a multiple of γ/2
  // (from 2σ to about 5σ): distances from cell centres to an axis-aligned boundary are then
  // multiples of γ/2 when γ/2 divides σ/2 — odd ones are exactly the thresholds γ(u − ½).
  auto lattice = [&](double around) {
    return std::round(around / half) * half + half * static_cast<double>(pick(rng, 5) - 2);
  };
  // Half the sizes are multiples of σ/2, so that c ± size lies on the σ/2 lattice (half of
  // those on cell centres).
  auto size = [&] {
    const double unit = chance(rng, 0.5) ? half : gamma / 2;
    return std::round(uni(rng, 2 * sigma, 5 * sigma) / unit) * unit;
  };
  json c = json::array(), h = json::array();
  for (int i = 0; i < n; ++i) {
    c.push_back(lattice(kDomain / 2));
    h.push_back(size());
  }
  json shape;
  if (primitive == "ball") {
    shape = {{"ball", {{"center", c}, {"radius", size()}}}};
  } else if (primitive == "box") {
    shape = {{"box", {{"center", c}, {"half", h}}}};
  } else if (primitive == "rounded_box") {
    json small = json::array();
    for (int i = 0; i < n; ++i) small.push_back(std::max(gamma / 2, h[i].get<double>() / 2));
    shape = {{"rounded_box", {{"center", c}, {"half", small}, {"radius", size() / 2}}}};
  } else if (primitive == "capsule") {  // along axis 0, end points on the lattice
    json a = c, b = c;
    a[0] = c[0].get<double>() - 2 * half * static_cast<double>(1 + pick(rng, 3));
    b[0] = c[0].get<double>() + 2 * half * static_cast<double>(1 + pick(rng, 3));
    shape = {{"capsule", {{"a", a}, {"b", b}, {"radius", size()}}}};
  } else {
    bad("dyadic_primitive_scene: no dyadic form of " + std::string(primitive));
  }
  return scene_of(n, shape);
}

nlohmann::json random_primitive_scene(int dim, std::string_view primitive, std::mt19937_64& rng,
                                      bool transforms, bool intervals) {
  check_dim(dim);
  const std::string kind(primitive);
  const auto kinds = primitive_kinds(dim);
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end())
    bad("primitive '" + kind + "' is not defined in dimension " + std::to_string(dim));
  const int n = dim;
  const std::vector<Step> chain = transforms ? random_chain(n, rng) : std::vector<Step>{};
  const Affine f = compose(chain, n);
  double sigma = 1;
  for (const auto& st : chain)
    if (st.type == Step::kScale) sigma *= st.s;
  const Prim p = random_prim(kind, n, rng, false, 1.0);
  // World centre C with the bounding ball inside the domain; local centre q = A⁻¹(C − b), with
  // A = σ·Q (Q orthogonal) so A⁻¹ = Aᵀ / σ².
  V4 C{}, q{};
  const double e = std::min(p.ext, 7.9);
  for (int i = 0; i < n; ++i) C[i] = uni(rng, e, kDomain - e);
  for (int i = 0; i < n; ++i) {
    q[i] = 0;
    for (int j = 0; j < n; ++j) q[i] += f.A[j][i] * (C[j] - f.b[j]);
    q[i] /= sigma * sigma;
  }
  Tol tol;
  tol.on = intervals;
  tol.rng = &rng;
  json shape = emit(p, q, 1 / std::fabs(sigma), tol);
  shape = wrap_chain(chain, n, std::move(shape), tol);
  return scene_of(n, std::move(shape));
}

nlohmann::json random_csg_scene(int dim, std::mt19937_64& rng, int min_primitives,
                                int max_primitives) {
  check_dim(dim);
  if (min_primitives < 1 || max_primitives < min_primitives || max_primitives > 16)
    bad("need 1 <= min_primitives <= max_primitives <= 16");
  json shape;
  for (int attempt = 0; attempt < 50; ++attempt) {
    const int k = min_primitives + pick(rng, max_primitives - min_primitives + 1);
    Csg g(dim, rng);
    shape = g.build(k);
    if (nontrivial(shape, dim)) break;
  }
  return scene_of(dim, std::move(shape));
}

void check_scene(const nlohmann::json& scene) {
  auto fail = [](const std::string& what) {
    throw std::runtime_error("cedar::oracle: check_scene: " + what);
  };
  if (!scene.is_object()) fail("a scene must be an object");
  for (auto it = scene.begin(); it != scene.end(); ++it)
    if (it.key() != "dimension" && it.key() != "domain" && it.key() != "shape" &&
        it.key() != "description")
      fail("unknown key '" + it.key() + "'");
  if (!scene.contains("dimension") || !scene["dimension"].is_number_integer())
    fail("dimension must be an integer");
  const int n = scene["dimension"].get<int>();
  if (n < 1 || n > 4) fail("dimension must be 1..4");
  if (scene.contains("description") && !scene["description"].is_string())
    fail("description must be a string");
  if (scene.contains("domain")) {
    const json& d = scene["domain"];
    if (!d.is_object() || d.size() != 2 || !d.contains("min") || !d.contains("max"))
      fail("domain must be {min, max}");
    for (const char* k : {"min", "max"})
      if (!d[k].is_array() || static_cast<int>(d[k].size()) != n)
        fail(std::string("domain.") + k + " must be an array of " + std::to_string(n));
    for (int i = 0; i < n; ++i) {
      if (!d["min"][i].is_number() || !d["max"][i].is_number()) fail("domain: numbers expected");
      const double lo = d["min"][i].get<double>(), hi = d["max"][i].get<double>();
      if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) fail("domain: need min < max");
    }
  }
  if (!scene.contains("shape")) fail("missing shape");
  std::mt19937_64 rng(12345);
  const Oracle o(instantiate(scene["shape"], n, rng), n);
  (void)o;
}

}  // namespace cedar::oracle
