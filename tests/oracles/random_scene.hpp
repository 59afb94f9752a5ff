#pragma once
// Seeded random scene generators for cedar's tests. Independent of cedar (JSON only).
//
// Every generator returns a whole scene object
//   {"dimension": n, "domain": {"min": [0, …], "max": [16, …]}, "shape": node}
// that follows the scene format of scene_oracle.hpp (and cedar's parser). The output depends
// only on the generator's state (the same seed gives the same JSON on every platform: the
// generators draw from std::mt19937_64 directly, not through std:: distributions).

#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace cedar::oracle {

/// The primitive kinds of dimension `dim` (1..4): ball, box, rounded_box, half_space, capsule,
/// and in 3-D also cylinder and torus.
std::vector<std::string> primitive_kinds(int dim);

/// One primitive of the named kind, its bounding ball inside the domain [0, 16]^dim; its
/// characteristic sizes (ball radius 0.5..6; box half extents 0.5..4, rounded box 0.5..3.5 plus a
/// radius 0.1..1.5; capsule half-length 0.5..4 — 0, a ball, in 3% of the cases — and radius
/// 0.5..3; cylinder radius and half_length 0.5..4; torus major 1..5 and minor 0.25..0.8·major) are
/// in world units, all shrunk together when the bounding radius would exceed 7.5. Half-spaces
/// pass through a random point of the domain, with a normal of length 0.5..3. With `transforms`, it
/// is wrapped in a random chain of 1–3 translate / rotate (2-D and 3-D) / uniform scale (factor
/// 0.5..2 in magnitude, sometimes negative) nodes, with the primitive's own parameters chosen so
/// that the world-space shape lands at the chosen place and size. With `intervals`, about a third
/// of the scalars (and always the first size parameter) become narrow intervals [x − t, x + t]:
/// radii stay strictly positive, half extents
/// >= 0, torus minor < major for every member; scale factors never become intervals.
/// Throws std::runtime_error for an unknown kind or a kind not defined in `dim`.
nlohmann::json random_primitive_scene(int dim, std::string_view primitive, std::mt19937_64& rng,
                                      bool transforms, bool intervals);

/// Issue 18, item 10: a primitive (ball, box, rounded_box, or capsule along axis 0) whose
/// boundary lies on the grid: centre (and capsule ends) on the σ/2 lattice near the domain's
/// centre, sizes between about 2σ and 5σ, multiples of σ/2 or of γ/2 (even odds), no transforms. On
/// a grid whose cell centres lie on the σ/2 lattice, with γ/2 dividing σ/2, the boundary then
/// passes through cell centres and axis-aligned distances fall exactly on the quantisation
/// thresholds γ(u − ½) — cases random primitives almost never produce. Throws for another kind.
nlohmann::json dyadic_primitive_scene(int dim, std::string_view primitive, std::mt19937_64& rng,
                                      double sigma, double gamma);

/// A CSG tree of min_primitives..max_primitives primitives (1 <= min <= max <= 16) clustered
/// around the domain's centre: union / intersection / difference (2–3 operands), complement,
/// translate and — about the cluster's centre — rotate, uniform and non-uniform scale (sometimes
/// a reflection, sometimes a vector of equal factors) on subtrees, and offset of either sign only
/// directly over a primitive (possibly under translate / rotate). Sometimes thin parts (plates,
/// needles, shells of thickness 0.08–0.3) and exactly touching parts (boxes sharing a face,
/// tangent balls, on a 1/8 grid). No intervals. Retries (deterministically) until the shape has
/// both inside and outside points on a coarse lattice of the domain.
nlohmann::json random_csg_scene(int dim, std::mt19937_64& rng, int min_primitives,
                                int max_primitives);

/// Validates a whole scene by the oracle's rules: keys (dimension 1..4, optional domain with
/// min < max, shape, optional description string; nothing else), then instantiates the shape
/// and compiles it into an Oracle. Throws std::runtime_error naming the problem.
void check_scene(const nlohmann::json& scene);

}  // namespace cedar::oracle
