#pragma once
// Issue 16, docs/slices.md: certified print slices. A 3-D CDR cut by the plane x_axis = h gives a
// 2-D CDR of the section (each 2-D cell claims the largest disc the 3-D balls certify: one ball's
// disc √(rad² − t²), or the union of saturated cells, SPEC §6.4 in the plane), and its contours
// (marching simplices on the 2-D CDR, SPEC §7), closed, outer boundaries counterclockwise and holes
// clockwise, nested, each edge carrying a certified bound ε on its distance to the section's
// boundary for every shape the 3-D CDR is correct for.
//
// Plane coordinates (u, v) are the two remaining axes in increasing order: axis 2 (z) → (x, y),
// axis 1 (y) → (x, z), axis 0 (x) → (y, z).

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/frame.hpp"
#include "cedar/picture.hpp"
#include "cedar/vec.hpp"

namespace cedar {

struct SliceOptions {
  Exec exec;          ///< threads, progress, cancellation
  bool prune = true;  ///< saturated 2-D tiles at once (false: every cell by the rule; for tests)
};

/// The in-plane axes (u, v) of a cut across `axis` (0, 1 or 2).
std::array<int, 2> slice_plane_axes(int axis);

/// The default 2-D frame of a cut across `axis`: the 3-D frame's cells on the plane (σ, origin
/// and size along u and v). Throws cedar::Error for an axis not in 0..2.
Frame<2> slice_frame(const Frame<3>& frame, int axis);
/// A frame of cell size sigma (> 0) covering the same cross-section (origin the 3-D origin along
/// u and v, ⌈extent/σ⌉ cells).
Frame<2> slice_frame(const Frame<3>& frame, int axis, double sigma);

/// docs/slices.md: the 2-D CDR of the section of `cdr` by the plane x_axis = h, on `frame`
/// (whose domain must hold the 3-D domain's cross-section) with quantisation `quant`. Correct
/// for A ∩ P for every A that `cdr` is correct for, and consistent. Throws cedar::Error for an
/// axis not in 0..2, a non-finite h, a frame that does not hold the cross-section, a 3-D
/// surround of 0, an inconsistent input (discs of both signs hold a centre), or a surround value
/// that cannot be certified.
Cdr<2> slice(const Cdr<3>& cdr, int axis, double h, const Frame<2>& frame, const Quant& quant,
             const SliceOptions& options = {});
/// The same on the default frame with the 3-D quantisation.
Cdr<2> slice(const Cdr<3>& cdr, int axis, double h, const SliceOptions& options = {});

/// One closed contour of a layer, in plane coordinates (u, v).
struct Contour {
  std::vector<Vec<2>> points;  ///< closed: the last point joins the first (not repeated)
  bool hole = false;           ///< clockwise (a hole); counterclockwise otherwise (outer)
  int parent = -1;             ///< the innermost contour of the layer around this one, or −1
  int depth = 0;               ///< how many contours of the layer lie around this one
  double area = 0.0;           ///< signed (shoelace): > 0 outer, < 0 hole
  double perimeter = 0.0;
  /// ε of each edge (points[i], points[i + 1 mod n]): every point p of the edge has
  /// d(p, ∂section) ≤ bound for every shape the 3-D CDR is correct for (docs/slices.md Lemma 4).
  std::vector<double> edge_bound;
  double bound = 0.0;  ///< the largest edge bound
};

/// One layer: its height, its 2-D CDR and its contours.
struct Layer {
  double z = 0.0;  ///< the cut height (along the axis, world units)
  Cdr<2> section;
  std::vector<Contour> contours;
  int outer = 0;           ///< contours that are outer boundaries
  int holes = 0;           ///< contours that are holes
  double area = 0.0;       ///< Σ signed areas: the area of the contours' region
  double perimeter = 0.0;  ///< Σ perimeters
  double bound = 0.0;      ///< the largest contour bound (0 for a layer without contours)
};

/// The contours of a 2-D CDR (to_mesh + polylines), oriented, nested and bounded (ε per edge
/// from the CDR's own discs). The 2-D CDR's δ must be ≥ σ√2 (to_mesh refuses thinner bands).
std::vector<Contour> contours(const Cdr<2>& section, const Exec& exec = {});

/// ε(p) = max(d(p, int K), d(p, ext K)) rounded up (docs/slices.md Lemma 3): for every shape K
/// is correct for, d(p, ∂A) ≤ ε(p).
double contour_point_bound(const Cdr<2>& section, const Vec<2>& p);

struct SliceLayersOptions {
  Exec exec;  ///< threads (layers are cut in parallel), progress, cancellation
  int axis = 2;
  double start = std::numeric_limits<double>::quiet_NaN();  ///< Z0; NaN: the domain's bottom
  double sigma = 0.0;         ///< in-plane cell size; 0: the 3-D σ (the default frame)
  bool keep_sections = true;  ///< keep each layer's 2-D CDR in Layer::section
};

/// The heights Z0 + (i + ½)H, i = 0, 1, … while below the top of the domain along the axis.
/// Throws cedar::Error when H ≤ 0 or not finite, H larger than the domain's extent, Z0 not finite
/// or no layer lies in the domain.
std::vector<double> layer_heights(const Frame<3>& frame, int axis, double layer_height,
                                  double start);

/// docs/slices.md: every layer of `cdr` cut at layer_heights(…), with its 2-D CDR and contours.
std::vector<Layer> slice_layers(const Cdr<3>& cdr, double layer_height,
                                const SliceLayersOptions& options = {});

/// A PNG mask of one layer (docs/slices.md "Pictures").
struct MaskOptions {
  double pixel = 0.0;      ///< pixel pitch in world units; 0: the layer's σ
  bool uncertain = false;  ///< grey (128) where no certified disc holds the pixel centre
};
/// The mask over the layer's 2-D domain (⌈extent / pixel⌉ pixels per axis, row 0 at the top,
/// i.e. the largest v): white (255) when the pixel centre lies in a certified interior disc,
/// black (0) in a certified exterior disc, otherwise by the contours' nonzero winding (or grey).
/// Needs layer.section (SliceLayersOptions::keep_sections).
RgbImage layer_mask(const Layer& layer, const MaskOptions& options = {});

}  // namespace cedar
