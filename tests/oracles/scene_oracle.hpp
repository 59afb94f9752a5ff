#pragma once
// Independent test oracle for cedar's scenes (SPEC §2).
//
// This code reads the scene JSON itself and never includes or calls a cedar header: a shared
// mistake between cedar and its oracle would hide a defect. It depends only on nlohmann/json,
// MPFR/GMP and the standard library.
//
// Three services:
//
// * instantiate(): a scene whose scalars are intervals [lo, hi] (tolerances) stands for every
//   member; instantiate() picks one member scene at random.
//
// * Oracle: a compiled evaluator of one instantiated shape.
//   - exact_distance(p): the exact real signed distance (negative inside), enclosed in a Bracket
//     of adjacent-or-equal doubles. It is computed in MPFR interval arithmetic (every operation
//     rounded outward) at 128 bits, retried at 256 and 1024 bits when the enclosure does not round
//     to adjacent doubles, so the Bracket is rigorous (see exact_distance below).
//     Defined (has_exact_distance()) for trees made only of primitives, translate, rotate, uniform
//     scale, complement, and offset with by >= 0 directly over a convex primitive (ball, box,
//     rounded_box, half_space, capsule, cylinder) possibly under translate / rotate / uniform
//     scale. The formulas deliberately differ from the textbook SDFs (see scene_oracle.cpp).
//   - membership(p): -1 inside, +1 outside, 0 undecided, for every tree (CSG and non-uniform
//     scale included), from the signs of the primitives' distances in long double combined with
//     three-valued (Kleene) logic. The textbook SDF formulas are used here, so the two paths
//     cross-check each other.
//
// * BoundarySampler: a brute-force, sound upper bound of the distance to the boundary of any
//   scene, from boundary points found by bisection on a lattice.
//
// Scene format decisions (where the format is silent, this oracle decides as follows):
// * A node is an object with exactly one key; each node's object must have exactly its keys
//   (below). Numbers must be finite. A scalar is a number or [lo, hi] with lo <= hi.
// * "scale.by": a JSON number is a uniform factor; an array is a vector of n scalars (never an
//   interval: in 2-D [a, b] would be ambiguous). A vector whose entries are all the same number
//   is a uniform scale. Factors must be non-zero; negative factors (reflections) are allowed.
// * "difference" needs at least 2 shapes, "union" / "intersection" at least 1.
// * Radii, half extents, half_length, major and minor must be >= 0, minor <= major; a zero
//   normal or axis is an error (their length does not matter). A capsule with a == b is a ball.
// * A torus with minor = major (horn) is accepted; its distance formula is exact for any
//   minor <= major.
// * "rotate" has "axis" exactly in 3-D and no "axis" in 2-D; degrees are reduced modulo 360,
//   and multiples of 90 degrees use the exact sine and cosine (0, +-1).
// * offset is accepted only over a primitive under translate / rotate / uniform scale (anything
//   else throws, even where a formula would exist); offset(by) is the set {d <= by} where d is the
//   exact signed distance of that (transformed) primitive. It has an exact distance only for
//   by >= 0 over a convex primitive (not the torus).
// * Anything not supported throws std::runtime_error naming the JSON path.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

namespace cedar::oracle {

/// The exact real value lies in [lo, hi]. For exact_distance, lo and hi are adjacent-or-equal
/// doubles except in the rare degenerate cases documented at Oracle::exact_distance.
struct Bracket {
  double lo;
  double hi;
};

/// Replaces every interval scalar [lo, hi] of `shape` (a node, not the whole scene) by a member:
/// lo with probability 1/4, hi with probability 1/4, else uniform in [lo, hi]. Numbers stay as
/// they are. Throws std::runtime_error for a malformed tree (unknown node, wrong arity...).
nlohmann::json instantiate(const nlohmann::json& shape, int dim, std::mt19937_64& rng);

/// A compiled evaluator of one shape (a node, not the whole scene) of dimension `dim` (1..4).
/// The shape must be instantiated: an interval scalar [lo, hi] with lo < hi throws ([x, x] is x).
/// Cheap to copy (shares its immutable compiled form); thread-safe.
class Oracle {
 public:
  Oracle(const nlohmann::json& shape, int dim);

  int dimension() const;

  /// True when the tree has an exact distance (see the file comment).
  bool has_exact_distance() const;

  /// The exact signed distance at p (p.size() == dimension()), rigorously enclosed: interval
  /// arithmetic over MPFR with outward rounding at 128 bits; if the enclosure does not round to
  /// adjacent-or-equal doubles it is recomputed at 256 and then 1024 bits. Translations, uniform
  /// scales (folded into the primitives), rotations by multiples of 90° (also after merging
  /// rotations about one axis) and the primitives' formulas are exact whenever their results
  /// are representable, so an exactly representable distance normally comes out as [x, x].
  /// If even 1024 bits do not separate the enclosure (the exact value is a double reached only
  /// through irrational intermediates, e.g. exactly 0 on a face after a 45° rotation, or it is
  /// within ~2^-1000 of a double) the result is still rigorous but wider: typically
  /// [pred(x), succ(x)] around the exact double x, or [−tiny, +tiny] around an exact 0 (tiny ≈
  /// 2^-1000·‖p‖); unresolved() counts these.
  /// Throws std::runtime_error if !has_exact_distance().
  Bracket exact_distance(std::span<const double> p) const;

  /// -1 inside, +1 outside, 0 when p is within membership_tolerance(p) of the boundary of a
  /// primitive (or of an offset's level set) that decides the answer. A non-zero answer is
  /// certain. Works for every tree. Under a non-uniform scale S the test uses
  /// min|s_i|·|d_local| (a lower bound of the world distance), so 0 may also come a little farther
  /// than the tolerance from such a boundary. Touching parts: a point on a face shared by two
  /// primitives of a union is 0 (both are undecided), although it is inside.
  int membership(std::span<const double> p) const;

  /// The tolerance of membership(): 1e-12 * (1 + ||p||).
  static double membership_tolerance(std::span<const double> p);

  /// The textbook-formula signed distance in long double (the membership path), for exact trees
  /// only (throws otherwise). Not certified; for cross-checks against exact_distance.
  double approx_distance(std::span<const double> p) const;

  /// How many exact_distance calls needed 256 bits, and how many still were not adjacent at
  /// 1024 bits (per Oracle object, shared by its copies; for reports).
  std::uint64_t refinements() const;
  std::uint64_t unresolved() const;

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

/// A brute-force upper bound of the distance to the boundary ∂S of the oracle's shape S.
///
/// Construction walks the lattice lo + i·h (h = (hi - lo) / ceil((hi - lo) / spacing) per axis,
/// so h <= spacing; the last lattice point of each axis is hi) and evaluates membership at every
/// lattice point. On every lattice edge whose two ends have opposite certain membership it
/// bisects along the edge with membership only, until the bracket is <= 1e-12 long, and keeps the
/// bracket's midpoint q. A point whose membership is 0 (undecided: within the tolerance of some
/// primitive's boundary) is resolved by evaluating membership at the 2n axis nudges x ± δ·e_i and
/// the 2^n diagonal nudges x + δ·(±1, …, ±1), δ = 4·membership_tolerance(x): both certain signs
/// among them -> a crossing lies within 2δ, x itself is kept; one certain sign -> x counts as that
/// sign (this is what makes internal faces of touching parts, lying on a lattice plane, vanish);
/// none -> the edge is dropped. Each kept q carries a rigorous error bound e_q >= d(q, ∂S),
/// because a segment from a certainly-inside to a certainly-outside point always crosses ∂S:
/// e_q <= 0.5e-12 after plain bisection, <= 2.02·δ + 0.5e-12 when a nudge was involved
/// (δ <= 1.2e-10, so e_q <= 2.4e-10, over [0,16]^3).
///
/// upper_distance(p) = min over kept q of (‖p − q‖ + e_q), with a relative slack of 1e-15 for the
/// double evaluation: a sound upper bound of d(p, ∂S). Points are stored in a uniform bucket grid
/// (bucket side 2h) with an occupancy pyramid over it (2^n buckets per cell and level); a query
/// descends the pyramid nearest-cell-first and prunes cells farther than the best point so far,
/// so it costs about the number of points near p plus a logarithmic descent.
///
/// What it misses (these make the bound larger, never wrong): any part of ∂S near which no lattice
/// edge has certainly-opposite signs at its ends: features thinner than the lattice spacing
/// (plates, needles or gaps that fit between lattice points, so that an edge crosses ∂S twice or
/// not at all), components smaller than a lattice cell, tangential contacts; boundary outside the
/// box [lo, hi]; and edges dropped because both ends are undecided (boundary lying exactly along a
/// lattice line, e.g. a box face on a lattice plane — the edges across that plane still find it).
/// For a smooth boundary with curvature radius >> h, upper_distance(p) <= d(p, ∂S) + ~h.
///
/// It holds a copy of the Oracle (cheap), so the Oracle passed in need not outlive it.
class BoundarySampler {
 public:
  /// The margin used by refutes(): a claimed lower bound L is refuted if
  /// L > upper_distance(p) + kRefuteSlack.
  static constexpr double kRefuteSlack = 1e-9;
  /// The directions refutes_ball tries in a cone around the nearest kept boundary point.
  static constexpr int kBallSamples = 48;

  BoundarySampler(const Oracle& oracle, int dim, std::span<const double> lo,
                  std::span<const double> hi, double spacing);

  /// A sound upper bound of d(p, ∂S) (see the class comment); +inf when no point was kept.
  double upper_distance(std::span<const double> p) const;

  /// True when the claim "p has membership claimed_sign (-1 inside, +1 outside) and
  /// d(p, ∂S) >= claimed_lower_bound" is certainly false: membership(p) is certainly the opposite
  /// sign, or claimed_lower_bound > upper_distance(p) + kRefuteSlack. claimed_sign 0 claims
  /// nothing (false). The distance search is bounded by the claim, so it is cheap.
  bool refutes(std::span<const double> p, int claimed_sign, double claimed_lower_bound) const;

  /// refutes(), or else (issue 18) membership at points inside the claimed open ball: towards
  /// the kept boundary point nearest to p, tilted from it by about a lattice spacing, and in
  /// kBallSamples directions of a cone around it (seeded by p: deterministic), at
  /// 1 − 1e-9 of the radius. A point there of certain opposite membership refutes the claim that
  /// the whole ball lies on the claimed side — this sees over-claims far smaller than the lattice
  /// spacing (refutes() alone misses those up to about one spacing).
  bool refutes_ball(std::span<const double> p, int claimed_sign, double radius) const;

  /// The effective lattice spacing (max over axes of h <= the requested spacing).
  double spacing() const { return spacing_; }
  /// The number of boundary points kept.
  std::size_t points() const { return err_.size(); }
  /// The kept points (dimension() doubles each) and their error bounds, for inspection.
  std::span<const double> point_coordinates() const { return pts_; }
  std::span<const double> point_errors() const { return err_; }

 private:
  double nearest(std::span<const double> p, double limit, std::size_t* which = nullptr) const;

  Oracle oracle_;
  int dim_;
  double spacing_ = 0;
  double bucket_ = 0;
  std::vector<double> lo_, hi_;
  std::vector<long long> nb_;         // buckets per axis
  std::vector<std::size_t> bstride_;  // bucket index stride per axis
  std::vector<std::size_t> start_;    // bucket -> first point (sorted by bucket), size+1
  struct Level {                      // occupancy pyramid over the buckets
    std::vector<long long> size;
    std::vector<std::size_t> stride;
    std::vector<char> occupied;
  };
  std::vector<Level> levels_;  // levels_[0]: the buckets; back(): a single cell
  std::vector<double> pts_;    // sorted by bucket, dim_ per point
  std::vector<double> err_;    // e_q per point
};

}  // namespace cedar::oracle
