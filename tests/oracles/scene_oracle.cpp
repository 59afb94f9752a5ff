// Independent scene oracle: parsing, instantiation, exact distances (MPFR intervals) and
// membership (long double). See scene_oracle.hpp for the contract and the format decisions.
//
// Formulations of the exact path (chosen to differ from the textbook SDFs, which the membership
// path uses, so that a shared formula mistake is unlikely, and so that an exact double result is
// reached exactly whenever the intermediates allow it):
// * ball:        (s − r²) / (√s + r) with s = ‖p − c‖² (no cancellation near the surface).
// * box:         outside: ‖p − clamp(p, c − h, c + h)‖, the residual p − clamp(p) split into its
//                monotone parts max(p − hi, 0) and max(lo − p, 0); inside: the smallest face
//                distance min_i min(p_i − lo_i, hi_i − p_i). d = outside − max(inside, 0).
// * rounded_box: box(h) − r.
// * half_space:  (n·p − offset) / ‖n‖.
// * capsule:     with w = p − a, v = b − a: Lagrange's identity ρ²|v|² = |w|²|v|² − (w·v)² for the
//                radial part and the overhang max(0, −w·v, w·v − |v|²)/|v| beyond the ends;
//                d = √((ρ²|v|² + overhang²|v|²) / |v|²) − r (one division, one square root).
// * cylinder:    the rectangle [−R, R] × [−H, H] in (radial ρ ≥ 0, axial t) coordinates, with
//                the box formulation; ρ is the length of the explicit perpendicular w − (w·u) u.
// * torus:       ‖(ρ − R, t)‖ − r, ρ as for the cylinder.
// * transforms:  a chain of translate / rotate / uniform scale is fused into one affine map
//                q = M·p + t; uniform scales are pushed into the primitives' parameters (exact
//                products), rotations about parallel axes are merged by adding their exact
//                angles, and Rᵀ = k kᵀ + c(I − k kᵀ) − s[k]× (Rodrigues) uses an enclosed sin / cos
//                (mpfr_const_pi, mpfr_sin_cos, and a proven error bound), exact at multiples of
//                90°. Complement: −d. Offset: d − by.
// All of it is interval arithmetic on MPFR numbers with outward (directed) rounding, so the
// result encloses the exact real distance; the enclosure is rounded outward to doubles.

#include "oracles/scene_oracle.hpp"

#include <gmp.h>
#include <mpfr.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace cedar::oracle {
namespace {

using json = nlohmann::json;
using V4 = std::array<double, 4>;
using LD = long double;
using LV = std::array<LD, 4>;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("cedar::oracle: " + path + ": " + what);
}

std::string type_name(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return "a value";
}

// ---------------------------------------------------------------------------------------------
// The schema (shared by instantiate and the compiler).

enum class Field { kScalar, kVector, kNode, kScaleBy };
struct FieldSpec {
  const char* name;
  Field type;
};

// The fields of an object-bodied node type; empty for list types, complement and unknown types.
std::vector<FieldSpec> fields_of(const std::string& type, int dim, const std::string& path) {
  using F = Field;
  if (type == "ball") return {{"center", F::kVector}, {"radius", F::kScalar}};
  if (type == "box") return {{"center", F::kVector}, {"half", F::kVector}};
  if (type == "rounded_box")
    return {{"center", F::kVector}, {"half", F::kVector}, {"radius", F::kScalar}};
  if (type == "half_space") return {{"normal", F::kVector}, {"offset", F::kScalar}};
  if (type == "capsule") return {{"a", F::kVector}, {"b", F::kVector}, {"radius", F::kScalar}};
  if (type == "cylinder" || type == "torus") {
    if (dim != 3) fail(path, type + " is defined only in 3 dimensions, not " + std::to_string(dim));
    if (type == "cylinder")
      return {{"center", F::kVector},
              {"axis", F::kVector},
              {"radius", F::kScalar},
              {"half_length", F::kScalar}};
    return {
        {"center", F::kVector}, {"axis", F::kVector}, {"major", F::kScalar}, {"minor", F::kScalar}};
  }
  if (type == "offset") return {{"by", F::kScalar}, {"shape", F::kNode}};
  if (type == "translate") return {{"by", F::kVector}, {"shape", F::kNode}};
  if (type == "rotate") {
    if (dim == 2) return {{"degrees", F::kScalar}, {"shape", F::kNode}};
    if (dim == 3) return {{"degrees", F::kScalar}, {"axis", F::kVector}, {"shape", F::kNode}};
    fail(path, "rotate is defined only in 2 and 3 dimensions, not " + std::to_string(dim));
  }
  if (type == "scale") return {{"by", F::kScaleBy}, {"shape", F::kNode}};
  return {};
}

bool is_list_type(const std::string& t) {
  return t == "union" || t == "intersection" || t == "difference";
}

// Checks that `body` is an object with exactly the keys of `spec`.
void check_keys(const json& body, const std::string& path, const std::vector<FieldSpec>& spec) {
  if (!body.is_object()) fail(path, "must be an object, got " + type_name(body));
  for (auto it = body.begin(); it != body.end(); ++it) {
    bool known = false;
    for (const auto& f : spec) known = known || it.key() == f.name;
    if (!known) {
      std::string expected;
      for (const auto& f : spec) expected += (expected.empty() ? "" : ", ") + std::string(f.name);
      fail(path + "." + it.key(), "unknown key (expected " + expected + ")");
    }
  }
  for (const auto& f : spec)
    if (!body.contains(f.name)) fail(path + "." + f.name, "missing");
}

void check_node_object(const json& j, const std::string& path) {
  if (!j.is_object() || j.size() != 1)
    fail(path, "a shape must be an object with exactly one key, its type; got " +
                   (j.is_object() ? std::to_string(j.size()) + " keys" : type_name(j)));
}

std::size_t min_list(const std::string& t) {
  return t == "difference" ? 2 : 1;
}

double finite_number(const json& j, const std::string& path) {
  if (!j.is_number()) fail(path, "must be a number, got " + type_name(j));
  const double x = j.get<double>();
  if (!std::isfinite(x)) fail(path, "must be finite");
  return x;
}

// A scalar: a number, or an interval [lo, hi] with lo <= hi. Returns {lo, hi}.
std::pair<double, double> scalar_range(const json& j, const std::string& path) {
  if (j.is_number()) {
    const double x = finite_number(j, path);
    return {x, x};
  }
  if (j.is_array() && j.size() == 2 && j[0].is_number() && j[1].is_number()) {
    const double lo = finite_number(j[0], path + "[0]");
    const double hi = finite_number(j[1], path + "[1]");
    if (!(lo <= hi)) fail(path, "an interval [lo, hi] needs lo <= hi");
    return {lo, hi};
  }
  fail(path, "must be a number or an interval [lo, hi], got " + type_name(j));
}

void check_vector(const json& j, int dim, const std::string& path) {
  if (!j.is_array() || static_cast<int>(j.size()) != dim)
    fail(path, "must be an array of " + std::to_string(dim) + " scalars, got " +
                   (j.is_array() ? "an array of " + std::to_string(j.size()) : type_name(j)));
}

void check_dim(int dim) {
  if (dim < 1 || dim > 4)
    throw std::runtime_error("cedar::oracle: dimension must be 1..4, got " + std::to_string(dim));
}

// ---------------------------------------------------------------------------------------------
// instantiate

double u01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

json inst_scalar(const json& j, const std::string& path, std::mt19937_64& rng) {
  const auto [lo, hi] = scalar_range(j, path);
  if (j.is_number()) return j;
  if (lo == hi) return json(lo);
  const double u = u01(rng);
  if (u < 0.25) return json(lo);
  if (u < 0.5) return json(hi);
  const double x = lo + (hi - lo) * u01(rng);
  return json(std::clamp(x, lo, hi));
}

json inst_vector(const json& j, int dim, const std::string& path, std::mt19937_64& rng) {
  check_vector(j, dim, path);
  json out = json::array();
  for (int i = 0; i < dim; ++i)
    out.push_back(inst_scalar(j[i], path + "[" + std::to_string(i) + "]", rng));
  return out;
}

json inst_node(const json& j, int dim, const std::string& path, std::mt19937_64& rng) {
  check_node_object(j, path);
  const std::string type = j.begin().key();
  const json& body = j.begin().value();
  const std::string p = path + "." + type;
  json out_body;
  if (is_list_type(type)) {
    if (!body.is_array()) fail(p, "must be an array of shapes, got " + type_name(body));
    if (body.size() < min_list(type))
      fail(p, "must list at least " + std::to_string(min_list(type)) + " shape(s)");
    out_body = json::array();
    for (std::size_t i = 0; i < body.size(); ++i)
      out_body.push_back(inst_node(body[i], dim, p + "[" + std::to_string(i) + "]", rng));
  } else if (type == "complement") {
    out_body = inst_node(body, dim, p, rng);
  } else {
    const auto spec = fields_of(type, dim, p);
    if (spec.empty()) fail(path, "unknown shape type '" + type + "'");
    check_keys(body, p, spec);
    out_body = json::object();
    for (const auto& f : spec) {
      const json& v = body[f.name];
      const std::string fp = p + "." + f.name;
      switch (f.type) {
        case Field::kScalar:
          out_body[f.name] = inst_scalar(v, fp, rng);
          break;
        case Field::kVector:
          out_body[f.name] = inst_vector(v, dim, fp, rng);
          break;
        case Field::kNode:
          out_body[f.name] = inst_node(v, dim, fp, rng);
          break;
        case Field::kScaleBy:
          out_body[f.name] = v.is_number() ? inst_scalar(v, fp, rng) : inst_vector(v, dim, fp, rng);
          break;
      }
    }
  }
  json out = json::object();
  out[type] = std::move(out_body);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The compiled tree.

enum class Kind {
  kBall,
  kBox,
  kRoundedBox,
  kHalfSpace,
  kCapsule,
  kCylinder,
  kTorus,  // last primitive
  kUnion,
  kIntersection,
  kDifference,
  kComplement,
  kOffset,
  kTranslate,
  kRotate,
  kScaleUniform,
  kScaleVector,
};

bool is_primitive(Kind k) {
  return k <= Kind::kTorus;
}

struct Node {
  Kind kind = Kind::kBall;
  std::vector<int> kids;
  // Double parameters, as read (see Compiler::node for which kind uses which).
  V4 c{}, h{}, a{}, b{}, nrm{}, ax{}, by{};
  double r = 0, R = 0, H = 0, off = 0, amount = 0, deg = 0, s = 1;
  bool degenerate = false;  // capsule with a == b
  // Long double precomputation for the membership path.
  LD lm[3][3] = {};  // rotate: Rᵀ
  LV lu{};           // unit axis (cylinder, torus)
  LV lv{};           // capsule b − a
  LD lvv = 0;        // capsule |b − a|²
  LD lnorm = 1;      // half-space ‖n‖
  LD lmin = 1;       // scale: min |s_i| (vector) or |s| (uniform)
};

constexpr LD kPiL = 3.141592653589793238462643383279502884L;

// sin and cos of `deg` degrees; exact at multiples of 90°. Returns the quadrant (0..3) or -1.
int exact_quadrant(double deg) {
  const double d = std::fmod(deg, 360.0);  // exact
  if (std::fmod(d, 90.0) != 0.0) return -1;
  const int q = static_cast<int>(d / 90.0);  // exact: d is a multiple of 90 in (-360, 360)
  return ((q % 4) + 4) % 4;
}

void sincos_ld(double deg, LD& s, LD& c) {
  const int q = exact_quadrant(deg);
  static constexpr int kS[4] = {0, 1, 0, -1}, kC[4] = {1, 0, -1, 0};
  if (q >= 0) {
    s = kS[q];
    c = kC[q];
    return;
  }
  const LD th = static_cast<LD>(std::fmod(deg, 360.0)) * (kPiL / 180.0L);
  s = std::sin(th);
  c = std::cos(th);
}

class Compiler {
 public:
  Compiler(int dim, std::vector<Node>& nodes) : n_(dim), nodes_(nodes) {}

  int node(const json& j, const std::string& path) {
    check_node_object(j, path);
    const std::string type = j.begin().key();
    const json& body = j.begin().value();
    const std::string p = path + "." + type;
    Node nd;
    if (is_list_type(type)) {
      if (!body.is_array()) fail(p, "must be an array of shapes, got " + type_name(body));
      if (body.size() < min_list(type))
        fail(p, "must list at least " + std::to_string(min_list(type)) + " shape(s)");
      nd.kind = type == "union"          ? Kind::kUnion
                : type == "intersection" ? Kind::kIntersection
                                         : Kind::kDifference;
      for (std::size_t i = 0; i < body.size(); ++i)
        nd.kids.push_back(node(body[i], p + "[" + std::to_string(i) + "]"));
      return push(std::move(nd));
    }
    if (type == "complement") {
      nd.kind = Kind::kComplement;
      nd.kids.push_back(node(body, p));
      return push(std::move(nd));
    }
    const auto spec = fields_of(type, n_, p);
    if (spec.empty()) fail(path, "unknown shape type '" + type + "'");
    check_keys(body, p, spec);
    auto at = [&](const char* k) { return p + "." + k; };
    if (type == "ball") {
      nd.kind = Kind::kBall;
      nd.c = vec(body["center"], at("center"));
      nd.r = nonneg(body["radius"], at("radius"));
    } else if (type == "box" || type == "rounded_box") {
      nd.kind = type == "box" ? Kind::kBox : Kind::kRoundedBox;
      nd.c = vec(body["center"], at("center"));
      nd.h = vec(body["half"], at("half"));
      for (int i = 0; i < n_; ++i)
        if (nd.h[i] < 0) fail(at("half") + "[" + std::to_string(i) + "]", "must be >= 0");
      if (nd.kind == Kind::kRoundedBox) nd.r = nonneg(body["radius"], at("radius"));
    } else if (type == "half_space") {
      nd.kind = Kind::kHalfSpace;
      nd.nrm = nonzero_vec(body["normal"], at("normal"));
      nd.off = scalar(body["offset"], at("offset"));
      LD s = 0;
      for (int i = 0; i < n_; ++i) s += static_cast<LD>(nd.nrm[i]) * nd.nrm[i];
      nd.lnorm = std::sqrt(s);
    } else if (type == "capsule") {
      nd.kind = Kind::kCapsule;
      nd.a = vec(body["a"], at("a"));
      nd.b = vec(body["b"], at("b"));
      nd.r = nonneg(body["radius"], at("radius"));
      nd.degenerate = nd.a == nd.b;
      for (int i = 0; i < n_; ++i) {
        nd.lv[i] = static_cast<LD>(nd.b[i]) - nd.a[i];
        nd.lvv += nd.lv[i] * nd.lv[i];
      }
    } else if (type == "cylinder" || type == "torus") {
      nd.kind = type == "cylinder" ? Kind::kCylinder : Kind::kTorus;
      nd.c = vec(body["center"], at("center"));
      nd.ax = nonzero_vec(body["axis"], at("axis"));
      unit_ld(nd.ax, nd.lu);
      if (nd.kind == Kind::kCylinder) {
        nd.r = nonneg(body["radius"], at("radius"));
        nd.H = nonneg(body["half_length"], at("half_length"));
      } else {
        nd.R = nonneg(body["major"], at("major"));
        nd.r = nonneg(body["minor"], at("minor"));
        if (nd.r > nd.R) fail(at("minor"), "must be <= major");
      }
    } else if (type == "offset") {
      nd.kind = Kind::kOffset;
      nd.amount = scalar(body["by"], at("by"));
      const int kid = node(body["shape"], at("shape"));
      if (primitive_under_similarity(kid) < 0)
        fail(p,
             "offset is supported only directly over a primitive (possibly under translate, "
             "rotate or uniform scale); its shape here is not");
      nd.kids.push_back(kid);
    } else if (type == "translate") {
      nd.kind = Kind::kTranslate;
      nd.by = vec(body["by"], at("by"));
      nd.kids.push_back(node(body["shape"], at("shape")));
    } else if (type == "rotate") {
      nd.kind = Kind::kRotate;
      nd.deg = scalar(body["degrees"], at("degrees"));
      LD s, c;
      sincos_ld(nd.deg, s, c);
      if (n_ == 2) {
        nd.lm[0][0] = c, nd.lm[0][1] = s;
        nd.lm[1][0] = -s, nd.lm[1][1] = c;
      } else {
        nd.ax = nonzero_vec(body["axis"], at("axis"));
        LV k;
        unit_ld(nd.ax, k);
        const LD kx[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
        for (int i = 0; i < 3; ++i)
          for (int jj = 0; jj < 3; ++jj)
            nd.lm[i][jj] = (i == jj ? c : 0.0L) + (1 - c) * k[i] * k[jj] - s * kx[i][jj];
      }
      nd.kids.push_back(node(body["shape"], at("shape")));
    } else if (type == "scale") {
      const json& by = body["by"];
      if (by.is_number()) {
        nd.kind = Kind::kScaleUniform;
        nd.s = scalar(by, at("by"));
        if (nd.s == 0) fail(at("by"), "must be non-zero");
      } else {
        nd.by = vec(by, at("by"));
        bool same = true;
        for (int i = 0; i < n_; ++i) {
          if (nd.by[i] == 0) fail(at("by") + "[" + std::to_string(i) + "]", "must be non-zero");
          same = same && nd.by[i] == nd.by[0];
        }
        nd.kind = same ? Kind::kScaleUniform : Kind::kScaleVector;
        nd.s = nd.by[0];
      }
      nd.lmin = std::fabs(static_cast<LD>(nd.s));
      if (nd.kind == Kind::kScaleVector)
        for (int i = 0; i < n_; ++i)
          nd.lmin = std::min(nd.lmin, std::fabs(static_cast<LD>(nd.by[i])));
      nd.kids.push_back(node(body["shape"], at("shape")));
    } else {
      fail(path, "unknown shape type '" + type + "'");
    }
    return push(std::move(nd));
  }

  // The index of the primitive at the end of a chain of translate / rotate / uniform scale
  // starting at node i, or -1.
  int primitive_under_similarity(int i) const {
    while (true) {
      const Node& nd = nodes_[i];
      if (is_primitive(nd.kind)) return i;
      if (nd.kind != Kind::kTranslate && nd.kind != Kind::kRotate && nd.kind != Kind::kScaleUniform)
        return -1;
      i = nd.kids[0];
    }
  }

 private:
  int push(Node&& nd) {
    nodes_.push_back(std::move(nd));
    return static_cast<int>(nodes_.size()) - 1;
  }

  static double scalar(const json& j, const std::string& path) {
    const auto [lo, hi] = scalar_range(j, path);
    if (lo != hi)
      fail(path, "is an interval [lo, hi] with lo < hi; call cedar::oracle::instantiate() first");
    return lo;
  }
  static double nonneg(const json& j, const std::string& path) {
    const double x = scalar(j, path);
    if (x < 0) fail(path, "must be >= 0");
    return x;
  }
  V4 vec(const json& j, const std::string& path) const {
    check_vector(j, n_, path);
    V4 v{};
    for (int i = 0; i < n_; ++i) v[i] = scalar(j[i], path + "[" + std::to_string(i) + "]");
    return v;
  }
  V4 nonzero_vec(const json& j, const std::string& path) const {
    const V4 v = vec(j, path);
    bool nz = false;
    for (int i = 0; i < n_; ++i) nz = nz || v[i] != 0;
    if (!nz) fail(path, "must be non-zero");
    return v;
  }
  void unit_ld(const V4& v, LV& u) const {
    LD s = 0;
    for (int i = 0; i < n_; ++i) s += static_cast<LD>(v[i]) * v[i];
    const LD norm = std::sqrt(s);
    for (int i = 0; i < n_; ++i) u[i] = v[i] / norm;
  }

  int n_;
  std::vector<Node>& nodes_;
};

// ---------------------------------------------------------------------------------------------
// MPFR interval arithmetic with inline storage (no allocation per temporary).

static_assert(GMP_NUMB_BITS == 64, "the oracle assumes 64-bit GMP limbs");

template <int L>
class Real {
 public:
  static constexpr mpfr_prec_t kPrec = 64 * L;
  Real() noexcept { init(); }
  Real(const Real& o) noexcept {
    init();
    mpfr_set(&x_, &o.x_, MPFR_RNDN);
  }
  Real& operator=(const Real& o) noexcept {
    mpfr_set(&x_, &o.x_, MPFR_RNDN);
    return *this;
  }
  ~Real() = default;
  mpfr_ptr m() noexcept { return &x_; }
  mpfr_srcptr m() const noexcept { return &x_; }

 private:
  void init() noexcept {
    mpfr_custom_init(limbs_, kPrec);
    mpfr_custom_init_set(&x_, MPFR_ZERO_KIND, 0, kPrec, limbs_);
  }
  mp_limb_t limbs_[L];
  __mpfr_struct x_;
};

template <int L>
struct IV {
  Real<L> lo, hi;
};

template <int L>
IV<L> ivd(double x) {
  IV<L> r;
  mpfr_set_d(r.lo.m(), x, MPFR_RNDD);  // exact: the precision is >= 128
  mpfr_set_d(r.hi.m(), x, MPFR_RNDU);
  return r;
}

template <int L>
IV<L> operator+(const IV<L>& a, const IV<L>& b) {
  IV<L> r;
  mpfr_add(r.lo.m(), a.lo.m(), b.lo.m(), MPFR_RNDD);
  mpfr_add(r.hi.m(), a.hi.m(), b.hi.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L>& operator+=(IV<L>& a, const IV<L>& b) {
  mpfr_add(a.lo.m(), a.lo.m(), b.lo.m(), MPFR_RNDD);
  mpfr_add(a.hi.m(), a.hi.m(), b.hi.m(), MPFR_RNDU);
  return a;
}

template <int L>
IV<L> operator-(const IV<L>& a, const IV<L>& b) {
  IV<L> r;
  mpfr_sub(r.lo.m(), a.lo.m(), b.hi.m(), MPFR_RNDD);
  mpfr_sub(r.hi.m(), a.hi.m(), b.lo.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L> operator-(const IV<L>& a) {
  IV<L> r;
  mpfr_neg(r.lo.m(), a.hi.m(), MPFR_RNDD);  // exact
  mpfr_neg(r.hi.m(), a.lo.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L> operator*(const IV<L>& a, const IV<L>& b) {
  IV<L> r;
  const int al = mpfr_sgn(a.lo.m()), ah = mpfr_sgn(a.hi.m());
  const int bl = mpfr_sgn(b.lo.m()), bh = mpfr_sgn(b.hi.m());
  auto set = [&](const Real<L>& x1, const Real<L>& y1, const Real<L>& x2, const Real<L>& y2) {
    mpfr_mul(r.lo.m(), x1.m(), y1.m(), MPFR_RNDD);
    mpfr_mul(r.hi.m(), x2.m(), y2.m(), MPFR_RNDU);
  };
  if (al >= 0) {
    if (bl >= 0)
      set(a.lo, b.lo, a.hi, b.hi);
    else if (bh <= 0)
      set(a.hi, b.lo, a.lo, b.hi);
    else
      set(a.hi, b.lo, a.hi, b.hi);
  } else if (ah <= 0) {
    if (bl >= 0)
      set(a.lo, b.hi, a.hi, b.lo);
    else if (bh <= 0)
      set(a.hi, b.hi, a.lo, b.lo);
    else
      set(a.lo, b.hi, a.lo, b.lo);
  } else {
    if (bl >= 0)
      set(a.lo, b.hi, a.hi, b.hi);
    else if (bh <= 0)
      set(a.hi, b.lo, a.lo, b.lo);
    else {
      Real<L> t;
      mpfr_mul(r.lo.m(), a.lo.m(), b.hi.m(), MPFR_RNDD);
      mpfr_mul(t.m(), a.hi.m(), b.lo.m(), MPFR_RNDD);
      mpfr_min(r.lo.m(), r.lo.m(), t.m(), MPFR_RNDD);
      mpfr_mul(r.hi.m(), a.lo.m(), b.lo.m(), MPFR_RNDU);
      mpfr_mul(t.m(), a.hi.m(), b.hi.m(), MPFR_RNDU);
      mpfr_max(r.hi.m(), r.hi.m(), t.m(), MPFR_RNDU);
    }
  }
  return r;
}

template <int L>
IV<L> operator/(const IV<L>& a, const IV<L>& b) {
  if (mpfr_sgn(b.hi.m()) < 0) return (-a) / (-b);
  if (mpfr_sgn(b.lo.m()) <= 0) throw std::logic_error("cedar::oracle: interval division by 0");
  IV<L> r;
  auto set = [&](const Real<L>& x1, const Real<L>& y1, const Real<L>& x2, const Real<L>& y2) {
    mpfr_div(r.lo.m(), x1.m(), y1.m(), MPFR_RNDD);
    mpfr_div(r.hi.m(), x2.m(), y2.m(), MPFR_RNDU);
  };
  if (mpfr_sgn(a.lo.m()) >= 0)
    set(a.lo, b.hi, a.hi, b.lo);
  else if (mpfr_sgn(a.hi.m()) <= 0)
    set(a.lo, b.lo, a.hi, b.hi);
  else
    set(a.lo, b.lo, a.hi, b.lo);
  return r;
}

template <int L>
IV<L> sqr(const IV<L>& a) {
  IV<L> r;
  if (mpfr_sgn(a.lo.m()) >= 0) {
    mpfr_sqr(r.lo.m(), a.lo.m(), MPFR_RNDD);
    mpfr_sqr(r.hi.m(), a.hi.m(), MPFR_RNDU);
  } else if (mpfr_sgn(a.hi.m()) <= 0) {
    mpfr_sqr(r.lo.m(), a.hi.m(), MPFR_RNDD);
    mpfr_sqr(r.hi.m(), a.lo.m(), MPFR_RNDU);
  } else {
    Real<L> t;
    mpfr_set_zero(r.lo.m(), 1);
    mpfr_sqr(r.hi.m(), a.lo.m(), MPFR_RNDU);
    mpfr_sqr(t.m(), a.hi.m(), MPFR_RNDU);
    mpfr_max(r.hi.m(), r.hi.m(), t.m(), MPFR_RNDU);
  }
  return r;
}

// √ of the non-negative part (callers only pass enclosures of non-negative reals).
template <int L>
IV<L> sqrt(const IV<L>& a) {
  if (mpfr_sgn(a.hi.m()) < 0) throw std::logic_error("cedar::oracle: sqrt of a negative interval");
  IV<L> r;
  if (mpfr_sgn(a.lo.m()) <= 0)
    mpfr_set_zero(r.lo.m(), 1);
  else
    mpfr_sqrt(r.lo.m(), a.lo.m(), MPFR_RNDD);
  mpfr_sqrt(r.hi.m(), a.hi.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L> min(const IV<L>& a, const IV<L>& b) {
  IV<L> r;
  mpfr_min(r.lo.m(), a.lo.m(), b.lo.m(), MPFR_RNDD);
  mpfr_min(r.hi.m(), a.hi.m(), b.hi.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L> max(const IV<L>& a, const IV<L>& b) {
  IV<L> r;
  mpfr_max(r.lo.m(), a.lo.m(), b.lo.m(), MPFR_RNDD);
  mpfr_max(r.hi.m(), a.hi.m(), b.hi.m(), MPFR_RNDU);
  return r;
}

template <int L>
IV<L> max0(const IV<L>& a) {
  IV<L> r = a;
  if (mpfr_sgn(r.lo.m()) < 0) mpfr_set_zero(r.lo.m(), 1);
  if (mpfr_sgn(r.hi.m()) < 0) mpfr_set_zero(r.hi.m(), 1);
  return r;
}

// An angle in degrees held exactly: a sum of doubles (rotations about the same axis add up).
class Degrees {
 public:
  static constexpr mpfr_prec_t kPrec = 2400;  // any sum of a few dozen doubles is exact
  explicit Degrees(double d) {
    mpfr_init2(x_, kPrec);
    mpfr_set_d(x_, d, MPFR_RNDN);
  }
  Degrees(const Degrees& o) {
    mpfr_init2(x_, kPrec);
    mpfr_set(x_, o.x_, MPFR_RNDN);
  }
  Degrees& operator=(const Degrees& o) {
    mpfr_set(x_, o.x_, MPFR_RNDN);
    return *this;
  }
  ~Degrees() { mpfr_clear(x_); }
  void add(double d, bool negate) {
    if (negate) d = -d;
    mpfr_add_d(x_, x_, d, MPFR_RNDN);
  }
  // The angle reduced modulo 360 (exact), and its quadrant if it is a multiple of 90, else -1.
  int reduce(mpfr_ptr r) const {
    mpfr_fmod_ui(r, x_, 360, MPFR_RNDN);
    mpfr_t q;
    mpfr_init2(q, kPrec);
    mpfr_fmod_ui(q, r, 90, MPFR_RNDN);
    int quadrant = -1;
    if (mpfr_zero_p(q)) {
      mpfr_div_ui(q, r, 90, MPFR_RNDN);
      quadrant = static_cast<int>(((mpfr_get_si(q, MPFR_RNDN) % 4) + 4) % 4);
    }
    mpfr_clear(q);
    return quadrant;
  }

 private:
  mpfr_t x_;
};

// A rigorous enclosure of sin and cos of an exact angle at level L.
template <int L>
void sincos_iv(const Degrees& deg, IV<L>& s, IV<L>& c) {
  mpfr_t d;
  mpfr_init2(d, Degrees::kPrec);
  const int q = deg.reduce(d);
  static constexpr int kS[4] = {0, 1, 0, -1}, kC[4] = {1, 0, -1, 0};
  if (q >= 0) {
    mpfr_clear(d);
    s = ivd<L>(kS[q]);
    c = ivd<L>(kC[q]);
    return;
  }
  // θ' = RN(RN(RN(d)·RN(π))/180) at precision P' = P + 32: four roundings, so
  // |θ' − θ| ≤ |θ|·5·2^−P' < 2^(5−P') since |θ| < 2π; sin/cos correctly rounded: error
  // ≤ 2^−P'. Both |sin'|, |cos'| ≤ 1, so |sin θ − s'| < 2^(6−P') and the same for cos.
  const mpfr_prec_t pp = Real<L>::kPrec + 32;
  mpfr_t pi, th, sv, cv, e;
  mpfr_inits2(pp, pi, th, sv, cv, e, static_cast<mpfr_ptr>(nullptr));
  mpfr_const_pi(pi, MPFR_RNDN);
  mpfr_set(th, d, MPFR_RNDN);
  mpfr_mul(th, th, pi, MPFR_RNDN);
  mpfr_div_ui(th, th, 180, MPFR_RNDN);
  mpfr_sin_cos(sv, cv, th, MPFR_RNDN);
  mpfr_set_ui_2exp(e, 1, 6 - pp, MPFR_RNDN);
  auto enclose = [&](mpfr_srcptr v, IV<L>& out) {
    mpfr_sub(out.lo.m(), v, e, MPFR_RNDD);
    mpfr_add(out.hi.m(), v, e, MPFR_RNDU);
    if (mpfr_cmp_si(out.lo.m(), -1) < 0) mpfr_set_si(out.lo.m(), -1, MPFR_RNDN);
    if (mpfr_cmp_si(out.hi.m(), 1) > 0) mpfr_set_si(out.hi.m(), 1, MPFR_RNDN);
  };
  enclose(sv, s);
  enclose(cv, c);
  mpfr_clears(pi, th, sv, cv, e, d, static_cast<mpfr_ptr>(nullptr));
}

// +1 / -1 when the 3-D axes a and b are parallel with the same / opposite direction (decided
// exactly), else 0.
int parallel(const V4& a, const V4& b) {
  mpfr_t x, y, dot;
  mpfr_inits2(256, x, y, dot, static_cast<mpfr_ptr>(nullptr));  // products of doubles: exact
  bool par = true;
  for (int i = 0; i < 3 && par; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    mpfr_set_d(x, a[j], MPFR_RNDN);
    mpfr_mul_d(x, x, b[k], MPFR_RNDN);
    mpfr_set_d(y, a[k], MPFR_RNDN);
    mpfr_mul_d(y, y, b[j], MPFR_RNDN);
    par = mpfr_equal_p(x, y) != 0;
  }
  int r = 0;
  if (par) {
    mpfr_set_zero(dot, 1);
    for (int i = 0; i < 3; ++i) {
      mpfr_set_d(x, a[i], MPFR_RNDN);
      mpfr_mul_d(x, x, b[i], MPFR_RNDN);
      mpfr_add(dot, dot, x, MPFR_RNDN);  // only the sign matters (a and b are non-zero)
    }
    r = mpfr_sgn(dot) > 0 ? 1 : -1;
  }
  mpfr_clears(x, y, dot, static_cast<mpfr_ptr>(nullptr));
  return r;
}

template <int L>
using IVec = std::array<IV<L>, 4>;

// Per-node constants of the exact path at level L.
//
// Uniform scales are pushed down to the primitives (scale(s, X) has the primitive parameters of X
// multiplied by s — exact in MPFR — translations below it multiplied by s, offsets by |s|), so
// the exact path never divides the point by s. A maximal chain of translate / rotate / scale
// nodes is fused into one affine map q = M·p + t stored at its top node (`below` is the node
// under the chain); consecutive rotations about parallel axes (all rotations, in 2-D) are merged
// into one by adding their exact angles, so that e.g. 135° + 135° is the exact 270° rotation.
template <int L>
struct NodeConsts {
  IVec<L> c, lo, hi, u, v, t;
  IV<L> r, r2, len, vv, R, H, norm, off, amount;
  std::array<std::array<IV<L>, 3>, 3> m;
  bool rot = false;  // chain: M is not the identity
  int below = -1;    // chain: the node under it
};

}  // namespace

// ---------------------------------------------------------------------------------------------

struct Oracle::Impl {
  int dim = 0;
  int root = -1;
  bool exact = false;
  std::vector<Node> nodes;
  std::vector<NodeConsts<2>> k2;
  std::vector<NodeConsts<4>> k4;
  std::vector<NodeConsts<16>> k16;
  mutable std::atomic<std::uint64_t> refined{0}, unresolved{0};

  template <int L>
  const std::vector<NodeConsts<L>>& consts() const {
    if constexpr (L == 2)
      return k2;
    else if constexpr (L == 4)
      return k4;
    else
      return k16;
  }
};

namespace {

using Impl = Oracle::Impl;

bool exact_tree(const std::vector<Node>& nodes, int i, const Compiler& comp) {
  const Node& nd = nodes[i];
  if (is_primitive(nd.kind)) return true;
  switch (nd.kind) {
    case Kind::kTranslate:
    case Kind::kRotate:
    case Kind::kScaleUniform:
    case Kind::kComplement:
      return exact_tree(nodes, nd.kids[0], comp);
    case Kind::kOffset: {
      if (nd.amount < 0) return false;
      const int prim = comp.primitive_under_similarity(nd.kids[0]);
      return prim >= 0 && nodes[prim].kind != Kind::kTorus;
    }
    default:
      return false;
  }
}

template <int L>
IV<L> abs_iv(const IV<L>& a) {
  return mpfr_sgn(a.lo.m()) >= 0 ? a : mpfr_sgn(a.hi.m()) <= 0 ? -a : max(a, -a);
}

template <int L>
class ConstBuilder {
 public:
  ConstBuilder(const Impl& im, std::vector<NodeConsts<L>>& out) : im_(im), out_(out), n_(im.dim) {
    out_.resize(im.nodes.size());
  }

  // Node i under the accumulated uniform scale sigma (signed).
  void build(int i, const IV<L>& sigma) {
    const Node& nd = im_.nodes[i];
    NodeConsts<L>& k = out_[i];
    const IV<L> as = abs_iv(sigma);
    auto scaled = [&](const V4& v, IVec<L>& out) {
      for (int j = 0; j < n_; ++j) out[j] = sigma * ivd<L>(v[j]);
    };
    switch (nd.kind) {
      case Kind::kBall:
        scaled(nd.c, k.c);
        k.r = as * ivd<L>(nd.r);
        k.r2 = sqr(k.r);
        return;
      case Kind::kBox:
      case Kind::kRoundedBox:
        scaled(nd.c, k.c);
        for (int j = 0; j < n_; ++j) {
          const IV<L> h = as * ivd<L>(nd.h[j]);
          k.lo[j] = k.c[j] - h;
          k.hi[j] = k.c[j] + h;
        }
        k.r = as * ivd<L>(nd.r);
        return;
      case Kind::kHalfSpace: {
        // |σ|·(n·(p/σ) − o)/‖n‖ = (sign(σ)·n·p − |σ|·o)/‖n‖.
        const bool neg = mpfr_sgn(sigma.hi.m()) < 0;
        IV<L> s2 = sqr(ivd<L>(nd.nrm[0]));
        for (int j = 1; j < n_; ++j) s2 = s2 + sqr(ivd<L>(nd.nrm[j]));
        k.norm = sqrt(s2);
        for (int j = 0; j < n_; ++j) k.u[j] = ivd<L>(neg ? -nd.nrm[j] : nd.nrm[j]);
        k.off = as * ivd<L>(nd.off);
        return;
      }
      case Kind::kCapsule: {
        IVec<L> b;
        scaled(nd.a, k.c);
        scaled(nd.b, b);
        for (int j = 0; j < n_; ++j) k.v[j] = b[j] - k.c[j];
        k.vv = sqr(k.v[0]);
        for (int j = 1; j < n_; ++j) k.vv = k.vv + sqr(k.v[j]);
        k.r = as * ivd<L>(nd.r);
        return;
      }
      case Kind::kCylinder:
      case Kind::kTorus:
        scaled(nd.c, k.c);
        unit(nd.ax, k.u);  // the direction's sign does not matter
        k.r = as * ivd<L>(nd.r);
        k.R = as * ivd<L>(nd.R);
        k.H = as * ivd<L>(nd.H);
        return;
      case Kind::kComplement:
        build(nd.kids[0], sigma);
        return;
      case Kind::kOffset:
        k.amount = as * ivd<L>(nd.amount);
        build(nd.kids[0], sigma);
        return;
      case Kind::kTranslate:
      case Kind::kRotate:
      case Kind::kScaleUniform: {
        // Fuse the chain: p_below = M·p + t. State: q = R_Aᵀ·(M·p + t) + t1, where R_A is the
        // open group of rotations about one axis with exact total angle A, and t1 collects the
        // translations met since the group opened.
        IV<L> sg = sigma;
        for (int j = 0; j < n_; ++j) k.t[j] = ivd<L>(0);
        k.rot = false;
        bool open = false;
        V4 axis{};
        Degrees angle(0.0);
        IVec<L> t1;
        auto rotate_vec = [&](const std::array<std::array<IV<L>, 3>, 3>& rt, IVec<L>& v) {
          IVec<L> w;
          for (int a = 0; a < n_; ++a) {
            w[a] = rt[a][0] * v[0];
            for (int b = 1; b < n_; ++b) w[a] = w[a] + rt[a][b] * v[b];
          }
          v = w;
        };
        auto close = [&]() {
          if (!open) return;
          std::array<std::array<IV<L>, 3>, 3> rt;
          rotation_transpose(axis, angle, rt);
          if (!k.rot) {
            k.m = rt;
          } else {
            std::array<std::array<IV<L>, 3>, 3> m2;
            for (int a = 0; a < n_; ++a)
              for (int b = 0; b < n_; ++b) {
                m2[a][b] = rt[a][0] * k.m[0][b];
                for (int l = 1; l < n_; ++l) m2[a][b] = m2[a][b] + rt[a][l] * k.m[l][b];
              }
            k.m = m2;
          }
          rotate_vec(rt, k.t);
          for (int j = 0; j < n_; ++j) k.t[j] = k.t[j] + t1[j];
          k.rot = true;
          open = false;
        };
        int cur = i;
        while (true) {
          const Node& c = im_.nodes[cur];
          if (c.kind == Kind::kTranslate) {
            IVec<L>& t = open ? t1 : k.t;
            for (int j = 0; j < n_; ++j) t[j] = t[j] - sg * ivd<L>(c.by[j]);
          } else if (c.kind == Kind::kScaleUniform) {
            sg = sg * ivd<L>(c.s);
          } else if (c.kind == Kind::kRotate) {
            const int par = !open ? 0 : n_ == 2 ? 1 : parallel(axis, c.ax);
            if (par != 0) {
              // Same axis: merge the angle; only the translations met inside the group turn
              // by this node alone.
              angle.add(c.deg, par < 0);
              std::array<std::array<IV<L>, 3>, 3> rt;
              rotation_transpose(c.ax, Degrees(c.deg), rt);
              rotate_vec(rt, t1);
            } else {
              close();
              open = true;
              axis = c.ax;
              angle = Degrees(c.deg);
              for (int j = 0; j < n_; ++j) t1[j] = ivd<L>(0);
            }
          } else {
            break;
          }
          cur = c.kids[0];
        }
        close();
        k.below = cur;
        build(cur, sg);
        return;
      }
      default:
        throw std::logic_error("cedar::oracle: node without an exact distance");
    }
  }

 private:
  void unit(const V4& a, IVec<L>& u) const {
    IV<L> s2 = sqr(ivd<L>(a[0]));
    for (int j = 1; j < n_; ++j) s2 = s2 + sqr(ivd<L>(a[j]));
    const IV<L> norm = sqrt(s2);
    for (int j = 0; j < n_; ++j) u[j] = ivd<L>(a[j]) / norm;
  }

  // Rᵀ of a rotate node: 2-D [[c, s], [−s, c]]; 3-D c·I − s·[k]× + (1 − c)·k kᵀ (Rodrigues).
  void rotation_transpose(const V4& axis, const Degrees& deg,
                          std::array<std::array<IV<L>, 3>, 3>& m) const {
    IV<L> s, c;
    sincos_iv<L>(deg, s, c);
    if (n_ == 2) {
      m[0][0] = c, m[0][1] = s;
      m[1][0] = -s, m[1][1] = c;
      return;
    }
    IVec<L> u;
    unit(axis, u);
    // Written as k kᵀ + c·(I − k kᵀ) − s·[k]×, so that for an axis-aligned k the entries of the
    // axis row and column are exactly 0 and 1 (c + (1 − c) would not be).
    const IV<L> zero = ivd<L>(0);
    const IV<L> kx[3][3] = {{zero, -u[2], u[1]}, {u[2], zero, -u[0]}, {-u[1], u[0], zero}};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const IV<L> kk = u[a] * u[b];
        m[a][b] = kk + c * (ivd<L>(a == b ? 1 : 0) - kk) - s * kx[a][b];
      }
  }

  const Impl& im_;
  std::vector<NodeConsts<L>>& out_;
  int n_;
};

template <int L>
void build_consts(const Impl& im, std::vector<NodeConsts<L>>& out) {
  ConstBuilder<L>(im, out).build(im.root, ivd<L>(1));
}

template <int L>
IV<L> dot(const IVec<L>& a, const IVec<L>& b, int n) {
  IV<L> s = a[0] * b[0];
  for (int j = 1; j < n; ++j) s += a[j] * b[j];
  return s;
}

template <int L>
IV<L> norm2(const IVec<L>& a, int n) {
  IV<L> s = sqr(a[0]);
  for (int j = 1; j < n; ++j) s += sqr(a[j]);
  return s;
}

// Axial coordinate t = w·u and radial distance ρ = ‖w − t u‖ (u an enclosure of a unit vector).
template <int L>
void axial_radial(const IVec<L>& w, const IVec<L>& u, int n, IV<L>& t, IV<L>& rho) {
  t = dot(w, u, n);
  IVec<L> perp;
  for (int j = 0; j < n; ++j) perp[j] = w[j] - t * u[j];
  rho = sqrt(norm2(perp, n));
}

// Distance to the box [lo, hi]: outside, the distance to the clamped point clamp(p, lo, hi),
// whose residual p − clamp(p) is split into its monotone parts max(p − hi, 0) − max(lo − p, 0)
// (at most one is non-zero; evaluating p − clamp(p) directly would lose the exact 0 of an
// interval p inside the slab); inside, the smallest face distance.
template <int L>
IV<L> box_clamp(const IV<L>* p, const IV<L>* lo, const IV<L>* hi, int n) {
  IV<L> out2, depth;
  for (int j = 0; j < n; ++j) {
    const IV<L> e2 = sqr(max0(p[j] - hi[j])) + sqr(max0(lo[j] - p[j]));
    const IV<L> f = min(p[j] - lo[j], hi[j] - p[j]);
    out2 = j == 0 ? e2 : out2 + e2;
    depth = j == 0 ? f : min(depth, f);
  }
  return sqrt(out2) - max0(depth);
}

template <int L>
IV<L> eval(const Impl& im, int i, const IVec<L>& p) {
  const Node& nd = im.nodes[i];
  const NodeConsts<L>& k = im.consts<L>()[i];
  const int n = im.dim;
  switch (nd.kind) {
    case Kind::kBall: {
      IVec<L> w;
      for (int j = 0; j < n; ++j) w[j] = p[j] - k.c[j];
      const IV<L> s = norm2(w, n);
      if (nd.r == 0) return sqrt(s);
      return (s - k.r2) / (sqrt(s) + k.r);
    }
    case Kind::kBox:
      return box_clamp(p.data(), k.lo.data(), k.hi.data(), n);
    case Kind::kRoundedBox:
      return box_clamp(p.data(), k.lo.data(), k.hi.data(), n) - k.r;
    case Kind::kHalfSpace:
      return (dot(k.u, p, n) - k.off) / k.norm;
    case Kind::kCapsule: {
      // Lagrange's identity: ρ²·|v|² = |w|²|v|² − (w·v)²; the overhang beyond the ends times |v|
      // is max(0, −w·v, w·v − |v|²); d = √((ρ²|v|² + overhang²|v|²) / |v|²) − r.
      IVec<L> w;
      for (int j = 0; j < n; ++j) w[j] = p[j] - k.c[j];  // c holds a
      const IV<L> ww = norm2(w, n);
      if (nd.degenerate) return sqrt(ww) - k.r;
      const IV<L> sw = dot(w, k.v, n);
      const IV<L> perp = max0(ww * k.vv - sqr(sw));
      const IV<L> over = max0(max(-sw, sw - k.vv));
      return sqrt((perp + sqr(over)) / k.vv) - k.r;
    }
    case Kind::kCylinder: {
      IVec<L> w;
      for (int j = 0; j < n; ++j) w[j] = p[j] - k.c[j];
      IV<L> t, rho;
      axial_radial(w, k.u, n, t, rho);
      const IV<L> q[2] = {rho, t};
      const IV<L> lo[2] = {-k.r, -k.H}, hi[2] = {k.r, k.H};
      return box_clamp(q, lo, hi, 2);
    }
    case Kind::kTorus: {
      IVec<L> w;
      for (int j = 0; j < n; ++j) w[j] = p[j] - k.c[j];
      IV<L> t, rho;
      axial_radial(w, k.u, n, t, rho);
      return sqrt(sqr(rho - k.R) + sqr(t)) - k.r;
    }
    case Kind::kComplement:
      return -eval<L>(im, nd.kids[0], p);
    case Kind::kOffset:
      return eval<L>(im, nd.kids[0], p) - k.amount;
    case Kind::kTranslate:
    case Kind::kRotate:
    case Kind::kScaleUniform: {
      IVec<L> q;
      if (k.rot) {
        for (int a = 0; a < n; ++a) {
          q[a] = k.m[a][0] * p[0];
          for (int b = 1; b < n; ++b) q[a] += k.m[a][b] * p[b];
          q[a] += k.t[a];
        }
      } else {
        for (int j = 0; j < n; ++j) q[j] = p[j] + k.t[j];
      }
      return eval<L>(im, k.below, q);
    }
    default:
      throw std::logic_error("cedar::oracle: node without an exact distance");
  }
}

template <int L>
Bracket exact_at(const Impl& im, std::span<const double> p) {
  IVec<L> q;
  for (int j = 0; j < im.dim; ++j) q[j] = ivd<L>(p[j]);
  const IV<L> d = eval<L>(im, im.root, q);
  return {mpfr_get_d(d.lo.m(), MPFR_RNDD), mpfr_get_d(d.hi.m(), MPFR_RNDU)};
}

bool tight(const Bracket& b) {
  return b.lo == b.hi || b.hi == std::nextafter(b.lo, std::numeric_limits<double>::infinity());
}

// ---------------------------------------------------------------------------------------------
// The long double (textbook) path.

LD prim_ld(const Node& nd, const LV& p, int n) {
  switch (nd.kind) {
    case Kind::kBall: {
      LD s = 0;
      for (int j = 0; j < n; ++j) s += (p[j] - nd.c[j]) * (p[j] - nd.c[j]);
      return std::sqrt(s) - nd.r;
    }
    case Kind::kBox:
    case Kind::kRoundedBox: {
      LD out = 0, inside = -std::numeric_limits<LD>::infinity();
      for (int j = 0; j < n; ++j) {
        const LD a = std::fabs(p[j] - nd.c[j]) - nd.h[j];
        out += a > 0 ? a * a : 0;
        inside = std::max(inside, a);
      }
      const LD d = std::sqrt(out) + std::min(inside, 0.0L);
      return nd.kind == Kind::kBox ? d : d - nd.r;
    }
    case Kind::kHalfSpace: {
      LD s = 0;
      for (int j = 0; j < n; ++j) s += nd.nrm[j] * p[j];
      return (s - nd.off) / nd.lnorm;
    }
    case Kind::kCapsule: {
      LV pa{};
      LD pv = 0;
      for (int j = 0; j < n; ++j) {
        pa[j] = p[j] - nd.a[j];
        pv += pa[j] * nd.lv[j];
      }
      const LD h = nd.degenerate ? 0.0L : std::clamp(pv / nd.lvv, 0.0L, 1.0L);
      LD s = 0;
      for (int j = 0; j < n; ++j) s += (pa[j] - h * nd.lv[j]) * (pa[j] - h * nd.lv[j]);
      return std::sqrt(s) - nd.r;
    }
    case Kind::kCylinder:
    case Kind::kTorus: {
      LV w{};
      LD t = 0;
      for (int j = 0; j < n; ++j) {
        w[j] = p[j] - nd.c[j];
        t += w[j] * nd.lu[j];
      }
      LD r2 = 0;
      for (int j = 0; j < n; ++j) r2 += (w[j] - t * nd.lu[j]) * (w[j] - t * nd.lu[j]);
      const LD rho = std::sqrt(r2);
      if (nd.kind == Kind::kTorus) return std::hypot(rho - nd.R, t) - nd.r;
      const LD dx = rho - nd.r, dy = std::fabs(t) - nd.H;
      return std::min(std::max(dx, dy), 0.0L) + std::hypot(std::max(dx, 0.0L), std::max(dy, 0.0L));
    }
    default:
      throw std::logic_error("cedar::oracle: not a primitive");
  }
}

void apply_transform(const Node& nd, const LV& p, LV& q, int n) {
  switch (nd.kind) {
    case Kind::kTranslate:
      for (int j = 0; j < n; ++j) q[j] = p[j] - nd.by[j];
      break;
    case Kind::kRotate:
      for (int a = 0; a < n; ++a) {
        q[a] = 0;
        for (int b = 0; b < n; ++b) q[a] += nd.lm[a][b] * p[b];
      }
      break;
    case Kind::kScaleUniform:
      for (int j = 0; j < n; ++j) q[j] = p[j] / nd.s;
      break;
    case Kind::kScaleVector:
      for (int j = 0; j < n; ++j) q[j] = p[j] / nd.by[j];
      break;
    default:
      throw std::logic_error("cedar::oracle: not a transform");
  }
}

// Signed distance of an exact tree (membership's offsets, approx_distance).
LD dist_ld(const Impl& im, int i, const LV& p) {
  const Node& nd = im.nodes[i];
  if (is_primitive(nd.kind)) return prim_ld(nd, p, im.dim);
  switch (nd.kind) {
    case Kind::kComplement:
      return -dist_ld(im, nd.kids[0], p);
    case Kind::kOffset:
      return dist_ld(im, nd.kids[0], p) - nd.amount;
    case Kind::kTranslate:
    case Kind::kRotate: {
      LV q{};
      apply_transform(nd, p, q, im.dim);
      return dist_ld(im, nd.kids[0], q);
    }
    case Kind::kScaleUniform: {
      LV q{};
      apply_transform(nd, p, q, im.dim);
      return nd.lmin * dist_ld(im, nd.kids[0], q);
    }
    default:
      throw std::logic_error("cedar::oracle: node without an exact distance");
  }
}

int decide(LD d, LD tol) {
  if (!(std::fabs(d) > tol)) return 0;
  return d < 0 ? -1 : 1;
}

// Three-valued membership. `k` is a lower bound of (world distance) / (local distance) for the
// transforms above node i, so that |k·d| > tol proves the point is more than tol from that
// boundary in world units.
int mem(const Impl& im, int i, const LV& p, LD k, LD tol) {
  const Node& nd = im.nodes[i];
  if (is_primitive(nd.kind)) return decide(k * prim_ld(nd, p, im.dim), tol);
  switch (nd.kind) {
    case Kind::kOffset:
      return decide(k * (dist_ld(im, nd.kids[0], p) - nd.amount), tol);
    case Kind::kComplement:
      return -mem(im, nd.kids[0], p, k, tol);
    case Kind::kTranslate:
    case Kind::kRotate:
    case Kind::kScaleUniform:
    case Kind::kScaleVector: {
      LV q{};
      apply_transform(nd, p, q, im.dim);
      const LD k2 = nd.kind == Kind::kTranslate || nd.kind == Kind::kRotate ? k : k * nd.lmin;
      return mem(im, nd.kids[0], q, k2, tol);
    }
    case Kind::kUnion: {
      int r = 1;
      for (int c : nd.kids) {
        const int m = mem(im, c, p, k, tol);
        if (m < 0) return -1;
        if (m == 0) r = 0;
      }
      return r;
    }
    case Kind::kIntersection: {
      int r = -1;
      for (int c : nd.kids) {
        const int m = mem(im, c, p, k, tol);
        if (m > 0) return 1;
        if (m == 0) r = 0;
      }
      return r;
    }
    case Kind::kDifference: {
      // first ∩ ¬(others₁ ∪ others₂ ∪ …)
      int r = mem(im, nd.kids[0], p, k, tol);
      if (r > 0) return 1;
      for (std::size_t c = 1; c < nd.kids.size(); ++c) {
        const int m = mem(im, nd.kids[c], p, k, tol);
        if (m < 0) return 1;
        if (m == 0) r = 0;
      }
      return r;
    }
    default:
      throw std::logic_error("cedar::oracle: unknown node");
  }
}

void check_point(const Impl& im, std::span<const double> p) {
  if (static_cast<int>(p.size()) != im.dim)
    throw std::runtime_error("cedar::oracle: point of dimension " + std::to_string(p.size()) +
                             " for a shape of dimension " + std::to_string(im.dim));
}

}  // namespace

// ---------------------------------------------------------------------------------------------

nlohmann::json instantiate(const nlohmann::json& shape, int dim, std::mt19937_64& rng) {
  check_dim(dim);
  return inst_node(shape, dim, "shape", rng);
}

Oracle::Oracle(const nlohmann::json& shape, int dim) {
  check_dim(dim);
  auto im = std::make_shared<Impl>();
  im->dim = dim;
  Compiler comp(dim, im->nodes);
  im->root = comp.node(shape, "shape");
  im->exact = exact_tree(im->nodes, im->root, comp);
  if (im->exact) {
    build_consts<2>(*im, im->k2);
    build_consts<4>(*im, im->k4);
    build_consts<16>(*im, im->k16);
  }
  impl_ = std::move(im);
}

int Oracle::dimension() const {
  return impl_->dim;
}

bool Oracle::has_exact_distance() const {
  return impl_->exact;
}

Bracket Oracle::exact_distance(std::span<const double> p) const {
  const Impl& im = *impl_;
  check_point(im, p);
  if (!im.exact)
    throw std::runtime_error(
        "cedar::oracle: exact_distance: this shape has no exact distance (it uses union, "
        "intersection, difference, non-uniform scale, a negative offset or an offset of a torus)");
  for (double x : p)
    if (!std::isfinite(x)) throw std::runtime_error("cedar::oracle: non-finite point");
  Bracket b = exact_at<2>(im, p);
  if (tight(b)) return b;
  im.refined.fetch_add(1, std::memory_order_relaxed);
  b = exact_at<4>(im, p);
  if (tight(b)) return b;
  b = exact_at<16>(im, p);
  if (!tight(b)) im.unresolved.fetch_add(1, std::memory_order_relaxed);
  return b;
}

double Oracle::membership_tolerance(std::span<const double> p) {
  double s = 0;
  for (double x : p) s += x * x;
  return 1e-12 * (1 + std::sqrt(s));
}

int Oracle::membership(std::span<const double> p) const {
  const Impl& im = *impl_;
  check_point(im, p);
  LV q{};
  for (int j = 0; j < im.dim; ++j) q[j] = p[j];
  return mem(im, im.root, q, 1.0L, membership_tolerance(p));
}

double Oracle::approx_distance(std::span<const double> p) const {
  const Impl& im = *impl_;
  check_point(im, p);
  if (!im.exact) throw std::runtime_error("cedar::oracle: approx_distance: no exact distance");
  LV q{};
  for (int j = 0; j < im.dim; ++j) q[j] = p[j];
  return static_cast<double>(dist_ld(im, im.root, q));
}

std::uint64_t Oracle::refinements() const {
  return impl_->refined.load();
}
std::uint64_t Oracle::unresolved() const {
  return impl_->unresolved.load();
}

}  // namespace cedar::oracle
