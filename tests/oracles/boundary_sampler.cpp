// BoundarySampler: lattice walk + membership bisection + bucket-grid nearest-point queries.
// See scene_oracle.hpp for the contract.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "oracles/scene_oracle.hpp"

namespace cedar::oracle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kBisectLength = 1e-12;
constexpr std::size_t kMaxLattice = 100'000'000;

[[noreturn]] void bad(const std::string& what) {
  throw std::runtime_error("cedar::oracle::BoundarySampler: " + what);
}

// The outcome of deciding a point's sign along an edge direction.
struct Resolved {
  enum What { kSign, kKeep, kDrop } what;
  int sign;    // for kSign
  double err;  // distance to a genuine point of that sign (kSign), or to ∂S (kKeep)
};

class Builder {
 public:
  Builder(const Oracle& o, int dim) : o_(o), n_(dim) {}

  // x's sign if certain. Otherwise membership is evaluated at the 2n axis nudges x ± δ·e_b and
  // the 2^n diagonal nudges x + δ·(±1, …, ±1), δ = 4·tolerance (all within δ√n <= 2δ of x):
  // both certain signs among them -> a crossing lies within 2δ of x (keep x); one certain sign
  // -> x counts as that sign, a genuine point of it lying within 2δ; none -> drop.
  Resolved resolve(std::vector<double>& x) const {
    const int s = o_.membership(x);
    if (s != 0) return {Resolved::kSign, s, 0.0};
    const double delta = 4 * Oracle::membership_tolerance(x);
    const std::vector<double> x0 = x;
    bool neg = false, pos = false;
    auto probe = [&]() {
      const int m = o_.membership(x);
      neg = neg || m < 0;
      pos = pos || m > 0;
    };
    for (int b = 0; b < n_ && !(neg && pos); ++b)
      for (double sg : {-1.0, 1.0}) {
        x[b] = x0[b] + sg * delta;
        probe();
        x[b] = x0[b];
      }
    for (int code = 0; code < (1 << n_) && !(neg && pos); ++code) {
      for (int b = 0; b < n_; ++b) x[b] = x0[b] + ((code >> b) & 1 ? delta : -delta);
      probe();
    }
    x = x0;
    // >= the nudges' length δ√n <= 2δ plus their rounding (< 2e-15·(1 + ‖x‖) << 0.01·δ).
    const double err = 2.02 * delta;
    if (neg && pos) return {Resolved::kKeep, 0, err};
    if (neg || pos) return {Resolved::kSign, neg ? -1 : 1, err};
    return {Resolved::kDrop, 0, 0.0};
  }

  void keep(const std::vector<double>& x, double err) {
    pts.insert(pts.end(), x.begin(), x.end());
    errs.push_back(err);
  }

  // Edge from x (coordinate ta along `axis`, resolved ra) to coordinate tb (resolved rb).
  void bisect(std::vector<double> x, int axis, double ta, double tb, Resolved ra, Resolved rb) {
    const int sa = ra.sign;
    double ea = ra.err, eb = rb.err;
    while (std::fabs(tb - ta) > kBisectLength) {
      const double tm = 0.5 * (ta + tb);
      if (tm == ta || tm == tb) break;
      x[axis] = tm;
      const Resolved r = resolve(x);
      if (r.what == Resolved::kKeep) {
        keep(x, r.err);
        return;
      }
      if (r.what == Resolved::kDrop) return;
      if (r.sign == sa) {
        ta = tm;
        ea = r.err;
      } else {
        tb = tm;
        eb = r.err;
      }
    }
    x[axis] = 0.5 * (ta + tb);
    // A genuine sa-point lies within ea of ta, a genuine sb-point within eb of tb; the segment
    // between them crosses ∂S, and every point of it is within |tb − ta|/2 + max(ea, eb) of the
    // midpoint (plus the rounding of the midpoint itself).
    const double err = 0.5 * std::fabs(tb - ta) * (1 + 1e-15) + std::max(ea, eb) +
                       4e-16 * (1 + std::fabs(x[axis]));
    keep(x, err);
  }

  const Oracle& o_;
  int n_;
  std::vector<double> pts;
  std::vector<double> errs;
};

}  // namespace

BoundarySampler::BoundarySampler(const Oracle& oracle, int dim, std::span<const double> lo,
                                 std::span<const double> hi, double spacing)
    : oracle_(oracle), dim_(dim) {
  if (dim != oracle.dimension())
    bad("dimension " + std::to_string(dim) + " differs from the oracle's " +
        std::to_string(oracle.dimension()));
  if (static_cast<int>(lo.size()) != dim || static_cast<int>(hi.size()) != dim)
    bad("lo and hi must have " + std::to_string(dim) + " coordinates");
  if (!(spacing > 0) || !std::isfinite(spacing)) bad("spacing must be positive and finite");
  lo_.assign(lo.begin(), lo.end());
  hi_.assign(hi.begin(), hi.end());
  const int n = dim;
  std::vector<long long> cells(n);
  std::vector<double> h(n);
  std::vector<std::size_t> stride(n);
  std::size_t total = 1;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(lo_[i]) || !std::isfinite(hi_[i]) || !(lo_[i] < hi_[i]))
      bad("need finite lo < hi on every axis");
    cells[i] = std::max(1LL, static_cast<long long>(std::ceil((hi_[i] - lo_[i]) / spacing)));
    h[i] = (hi_[i] - lo_[i]) / static_cast<double>(cells[i]);
    spacing_ = std::max(spacing_, h[i]);
    stride[i] = total;
    total *= static_cast<std::size_t>(cells[i] + 1);
    if (total > kMaxLattice) bad("lattice too large (more than 1e8 points)");
  }
  auto coord = [&](int i, long long j) {
    return j == cells[i] ? hi_[i] : lo_[i] + static_cast<double>(j) * h[i];
  };

  // Membership at every lattice point.
  std::vector<std::int8_t> sign(total);
  std::vector<long long> j(n, 0);
  std::vector<double> x(n);
  for (std::size_t idx = 0; idx < total; ++idx) {
    for (int i = 0; i < n; ++i) x[i] = coord(i, j[i]);
    sign[idx] = static_cast<std::int8_t>(oracle_.membership(x));
    for (int i = 0; i < n && ++j[i] > cells[i]; ++i) j[i] = 0;
  }

  // Edges with a sign change.
  Builder b(oracle_, n);
  std::unordered_map<std::size_t, Resolved> memo;  // undecided vertices (rare)
  std::fill(j.begin(), j.end(), 0);
  for (std::size_t idx = 0; idx < total; ++idx) {
    for (int a = 0; a < n; ++a) {
      if (j[a] == cells[a]) continue;
      const int sa = sign[idx], sb = sign[idx + stride[a]];
      if (sa != 0 && sa == sb) continue;  // same certain sign
      for (int i = 0; i < n; ++i) x[i] = coord(i, j[i]);
      const double ta = x[a], tb = coord(a, j[a] + 1);
      std::vector<double> y = x;
      y[a] = tb;
      // An undecided vertex is resolved once (it may be shared by 2n edges).
      auto vertex = [&](std::size_t v, int sv, std::vector<double>& at) -> Resolved {
        if (sv != 0) return {Resolved::kSign, sv, 0.0};
        auto it = memo.find(v);
        if (it == memo.end()) {
          it = memo.emplace(v, b.resolve(at)).first;
          if (it->second.what == Resolved::kKeep) b.keep(at, it->second.err);
        }
        return it->second;
      };
      const Resolved ra = vertex(idx, sa, x), rb = vertex(idx + stride[a], sb, y);
      if (ra.what != Resolved::kSign || rb.what != Resolved::kSign || ra.sign != -rb.sign) continue;
      b.bisect(x, a, ta, tb, ra, rb);
    }
    for (int i = 0; i < n && ++j[i] > cells[i]; ++i) j[i] = 0;
  }

  // Bucket grid (side 2h), points sorted by bucket.
  bucket_ = 2 * spacing_;
  nb_.resize(n);
  bstride_.resize(n);
  std::size_t nbuckets = 1;
  for (int i = 0; i < n; ++i) {
    nb_[i] = std::max(1LL, static_cast<long long>(std::ceil((hi_[i] - lo_[i]) / bucket_)));
    bstride_[i] = nbuckets;
    nbuckets *= static_cast<std::size_t>(nb_[i]);
  }
  const std::size_t npts = b.errs.size();
  std::vector<std::size_t> bucket_of(npts);
  start_.assign(nbuckets + 1, 0);
  for (std::size_t q = 0; q < npts; ++q) {
    std::size_t bi = 0;
    for (int i = 0; i < n; ++i) {
      const double f = std::floor((b.pts[q * n + i] - lo_[i]) / bucket_);
      const long long c = std::clamp(static_cast<long long>(f), 0LL, nb_[i] - 1);
      bi += static_cast<std::size_t>(c) * bstride_[i];
    }
    bucket_of[q] = bi;
    ++start_[bi + 1];
  }
  for (std::size_t i = 0; i < nbuckets; ++i) start_[i + 1] += start_[i];
  std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
  pts_.resize(npts * n);
  err_.resize(npts);
  for (std::size_t q = 0; q < npts; ++q) {
    const std::size_t dst = fill[bucket_of[q]]++;
    for (int i = 0; i < n; ++i) pts_[dst * n + i] = b.pts[q * n + i];
    err_[dst] = b.errs[q];
  }

  // Occupancy pyramid: level l groups 2^l × … × 2^l buckets; the top level has one cell.
  levels_.clear();
  {
    Level l0;
    l0.size = nb_;
    l0.stride = bstride_;
    l0.occupied.resize(nbuckets);
    for (std::size_t i = 0; i < nbuckets; ++i) l0.occupied[i] = start_[i + 1] > start_[i];
    levels_.push_back(std::move(l0));
  }
  while (true) {
    const Level& f = levels_.back();
    bool single = true;
    for (int i = 0; i < n; ++i) single = single && f.size[i] == 1;
    if (single) break;
    Level c;
    c.size.resize(n);
    c.stride.resize(n);
    std::size_t cells_here = 1;
    for (int i = 0; i < n; ++i) {
      c.size[i] = (f.size[i] + 1) / 2;
      c.stride[i] = cells_here;
      cells_here *= static_cast<std::size_t>(c.size[i]);
    }
    c.occupied.assign(cells_here, 0);
    std::size_t total_f = 1;
    for (int i = 0; i < n; ++i) total_f *= static_cast<std::size_t>(f.size[i]);
    for (std::size_t fi = 0; fi < total_f; ++fi) {
      if (!f.occupied[fi]) continue;
      std::size_t rem = fi, ci = 0;
      for (int i = 0; i < n; ++i) {
        const auto v = rem % static_cast<std::size_t>(f.size[i]);
        rem /= static_cast<std::size_t>(f.size[i]);
        ci += (v / 2) * c.stride[i];
      }
      c.occupied[ci] = 1;
    }
    levels_.push_back(std::move(c));
  }
}

double BoundarySampler::nearest(std::span<const double> p, double limit, std::size_t* which) const {
  if (static_cast<int>(p.size()) != dim_) bad("query point of the wrong dimension");
  for (double x : p)
    if (!std::isfinite(x)) bad("non-finite query point");
  if (err_.empty()) return kInf;
  const int n = dim_;
  double best = kInf;
  // Prune a cell when its box is certainly farther than min(best, limit) (errors e_q >= 0; the
  // slack covers the rounding of the box and of the bucket assignment).
  auto far = [&](double box) { return box * (1 - 1e-12) - 1e-12 > std::min(best, limit); };
  auto box_distance = [&](int level, const long long* cell) {
    const double side = bucket_ * static_cast<double>(1LL << level);
    double s2 = 0;
    for (int i = 0; i < n; ++i) {
      const double blo = lo_[i] + static_cast<double>(cell[i]) * side;
      const double e = std::max({blo - p[i], p[i] - (blo + side), 0.0});
      s2 += e * e;
    }
    return std::sqrt(s2);
  };
  auto scan = [&](std::size_t bi) {
    for (std::size_t q = start_[bi]; q < start_[bi + 1]; ++q) {
      double s2 = 0;
      for (int i = 0; i < n; ++i) {
        const double e = p[i] - pts_[q * n + i];
        s2 += e * e;
      }
      const double d = std::sqrt(s2) * (1 + 1e-15) + err_[q];
      if (d < best) {
        best = d;
        if (which) *which = q;
      }
    }
  };
  // Depth-first, nearer children first.
  auto search = [&](auto&& self, int level, const long long* cell) -> void {
    if (level == 0) {
      const Level& lv = levels_[0];
      std::size_t bi = 0;
      for (int i = 0; i < n; ++i) bi += static_cast<std::size_t>(cell[i]) * lv.stride[i];
      scan(bi);
      return;
    }
    const Level& fine = levels_[static_cast<std::size_t>(level - 1)];
    struct Child {
      double d;
      long long c[4];
    };
    Child kids[16];
    int nk = 0;
    for (int code = 0; code < (1 << n); ++code) {
      Child ch{};
      std::size_t fi = 0;
      bool ok = true;
      for (int i = 0; i < n && ok; ++i) {
        ch.c[i] = 2 * cell[i] + ((code >> i) & 1);
        ok = ch.c[i] < fine.size[i];
        fi += static_cast<std::size_t>(ch.c[i]) * fine.stride[i];
      }
      if (!ok || !fine.occupied[fi]) continue;
      ch.d = box_distance(level - 1, ch.c);
      if (far(ch.d)) continue;
      int at = nk++;
      while (at > 0 && kids[at - 1].d > ch.d) {
        kids[at] = kids[at - 1];
        --at;
      }
      kids[at] = ch;
    }
    for (int k = 0; k < nk; ++k) {
      if (far(kids[k].d)) break;
      self(self, level - 1, kids[k].c);
    }
  };
  const long long root[4] = {0, 0, 0, 0};
  search(search, static_cast<int>(levels_.size()) - 1, root);
  return best;
}

double BoundarySampler::upper_distance(std::span<const double> p) const {
  return nearest(p, kInf);
}

bool BoundarySampler::refutes(std::span<const double> p, int claimed_sign,
                              double claimed_lower_bound) const {
  if (claimed_sign == 0) return false;
  const int s = oracle_.membership(p);
  if (s != 0 && (s > 0) != (claimed_sign > 0)) return true;
  if (!(claimed_lower_bound > kRefuteSlack)) return false;
  const double v = nearest(p, claimed_lower_bound - kRefuteSlack);
  return claimed_lower_bound > v + kRefuteSlack;
}

bool BoundarySampler::refutes_ball(std::span<const double> p, int claimed_sign,
                                   double radius) const {
  if (refutes(p, claimed_sign, radius)) return true;
  if (claimed_sign == 0 || !(radius > kRefuteSlack) || err_.empty()) return false;
  // The kept boundary point nearest to p, if one lies within the claimed ball grown by two
  // lattice spacings (beyond that the ball cannot reach the boundary the sampler found).
  std::size_t q = err_.size();
  const double near = nearest(p, radius + 2 * spacing_, &q);
  if (q == err_.size() || !(near <= radius + 2 * spacing_)) return false;
  const int n = dim_;
  std::vector<double> w(static_cast<std::size_t>(n)), x(static_cast<std::size_t>(n));
  double len = 0;
  for (int i = 0; i < n; ++i) {
    w[static_cast<std::size_t>(i)] = pts_[q * static_cast<std::size_t>(n) + i] - p[i];
    len += w[static_cast<std::size_t>(i)] * w[static_cast<std::size_t>(i)];
  }
  len = std::sqrt(len);
  if (!(len > 0)) return false;
  for (double& c : w) c /= len;
  // Points strictly inside the open ball (at 1 − 1e-9 of its radius, so rounding cannot put them
  // on its sphere) towards that boundary point and tilted from it by about a lattice spacing.
  const double reach = radius * (1 - 1e-9);
  const double tilt = std::min(1.0, spacing_ / radius);
  auto opposite_at = [&](int axis, double by) {
    double norm = 0;
    for (int i = 0; i < n; ++i) {
      const double c = w[static_cast<std::size_t>(i)] + (i == axis ? by : 0.0);
      x[static_cast<std::size_t>(i)] = c;
      norm += c * c;
    }
    norm = std::sqrt(norm);
    if (!(norm > 0)) return false;
    for (int i = 0; i < n; ++i)
      x[static_cast<std::size_t>(i)] = p[i] + x[static_cast<std::size_t>(i)] / norm * reach;
    const int s = oracle_.membership(x);
    return s != 0 && (s > 0) != (claimed_sign > 0);
  };
  if (opposite_at(-1, 0.0)) return true;
  for (int i = 0; i < n; ++i)
    if (opposite_at(i, tilt) || opposite_at(i, -tilt)) return true;
  // The true nearest boundary point may lie off that direction by up to about a spacing seen
  // from p: directions in a cone around it, from a generator seeded by p (deterministic).
  std::uint64_t seed = 0x9E3779B97F4A7C15ull;
  for (int i = 0; i < n; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, &p[static_cast<std::size_t>(i)], sizeof bits);
    seed = (seed ^ bits) * 0xBF58476D1CE4E5B9ull;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double cone = std::min(1.5, 2 * spacing_ / std::max(len, spacing_));
  std::vector<double> dir(static_cast<std::size_t>(n));
  for (int k = 0; k < kBallSamples; ++k) {
    double norm = 0;
    for (int i = 0; i < n; ++i) {
      const double c = w[static_cast<std::size_t>(i)] + cone * unit(rng);
      dir[static_cast<std::size_t>(i)] = c;
      norm += c * c;
    }
    norm = std::sqrt(norm);
    if (!(norm > 0)) continue;
    for (int i = 0; i < n; ++i)
      x[static_cast<std::size_t>(i)] = p[i] + dir[static_cast<std::size_t>(i)] / norm * reach;
    const int s = oracle_.membership(x);
    if (s != 0 && (s > 0) != (claimed_sign > 0)) return true;
  }
  return false;
}

}  // namespace cedar::oracle
