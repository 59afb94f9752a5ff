#pragma once
// SPEC §3, §8 "Pictures", §9: pictures of images like the seed's 2-D figures (Fig 1.2, 1.3, 3.1,
// 3.2, 6.1–6.4, 7.2, 8.1): a square of P × P pixels per cell, thin grid lines, a colour bar,
// world-coordinate ticks, and optionally the true boundary of a shape traced in green.
//
// Colours (blue inside, red / white outside, as SPEC §0: distance negative inside):
//  * CDR, value u, t = u/m: a diverging map, white at u = 0, blue for u < 0, red for u > 0,
//    deeper with |t|. Saturated cells (|u| = m, "distance ≥ δ", SPEC §3.1) are marked by a darker
//    shade of their side that no unsaturated value reaches (kCdrSaturatedInside / Outside).
//  * TIR: −1 blue (certainly inside), 0 grey (boundary or unknown), +1 white (outside).
//  * BIR: 1 blue (interior), 0 white (exterior).
// The colour bar of a CDR is labelled in world units, distance γ·u, from −δ (bottom) to +δ
// (top), with the saturated shades as caps beyond ±δ; for a BIR or TIR it is a legend.
//
// Layout (pixels; x to the right, y down as in the PNG): the plot's top-left corner is
// (kMarginLeft, kMarginTop); cell (i, j) of the displayed plane fills the pixels
//   x ∈ [kMarginLeft + i·P, kMarginLeft + (i+1)·P],  y ∈ [top + (ny−1−j)·P, top + (ny−j)·P]
// (y axis up: row j = 0 of the image at the bottom), and a grid line of one pixel lies on every
// cell border, so the plot is nx·P + 1 by ny·P + 1 pixels. Picture size:
//   width  = kMarginLeft + nx·P + 1 + kBarGap + kBarWidth + kBarLabels
//   height = kMarginTop + ny·P + 1 + kMarginBottom, but at least kMinHeight
//
// The boundary: per pixel, the shape's point distance d (double tape, SPEC §2) at the pixel
// centre gives the coverage clamp(1 − |d| / (w·s), 0, 1), s = world size of a pixel, w = 1.5
// pixels; the interval tape first discards 16 × 16 pixel blocks that the curve cannot reach, so
// only pixels near the curve are evaluated. Coverage blends kBoundaryGreen over the cell colour.
// Only the boundary is drawn, never a fill.

#include <cstdint>
#include <optional>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/picture.hpp"
#include "cedar/shape.hpp"
#include "cedar/tir.hpp"

namespace cedar {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

inline constexpr int kMarginLeft = 64;
inline constexpr int kMarginTop = 24;
inline constexpr int kMarginBottom = 40;
inline constexpr int kBarGap = 24;
inline constexpr int kBarWidth = 24;
inline constexpr int kBarLabels = 152;
inline constexpr int kMinHeight = 200;

inline constexpr Rgb kBirInterior{67, 147, 195};
inline constexpr Rgb kBirExterior{255, 255, 255};
inline constexpr Rgb kTirInside{67, 147, 195};
inline constexpr Rgb kTirBoundary{190, 190, 190};
inline constexpr Rgb kTirOutside{255, 255, 255};
inline constexpr Rgb kCdrZero{255, 255, 255};
inline constexpr Rgb kCdrSaturatedInside{8, 29, 88};
inline constexpr Rgb kCdrSaturatedOutside{103, 0, 13};
inline constexpr Rgb kGridLine{96, 96, 96};
inline constexpr Rgb kBoundaryGreen{0, 190, 0};

/// The colour of an unsaturated CDR value u (|u| < m), or the saturated shade when |u| = m.
Rgb cdr_colour(std::int32_t u, std::int32_t m) noexcept;

struct RenderOptions {
  int cell_px = 0;  ///< P, pixels per cell side; 0: about 800 pixels wide, at least 4
  int axis = 2;     ///< 3-D: the axis across which the slice is taken (0, 1 or 2)
  /// 3-D: the cell index of the slice along `axis`; empty: the middle slice, N/2.
  std::optional<std::int64_t> slice;
};

/// The P that RenderOptions::cell_px = 0 stands for: round(800 / max(nx, ny)), at least 4,
/// at most 64; smaller when the plot would exceed kPngMaxSide.
int default_cell_px(std::int64_t nx, std::int64_t ny) noexcept;

/// A picture of a 2-D image, or of one slice of a 3-D image, with the boundary of `shape` (of
/// the image's dimension; in 3-D cut by the plane through the slice's cell centres) when given.
/// Throws cedar::Error ("render: axis: ...", "render: slice: ...", "render: cell_px: ...") for a
/// dimension other than 2 or 3, an axis or slice out of range, or a picture beyond kPngMaxSide.
template <int n>
RgbImage render(const Bir<n>& image, const RenderOptions& options = {},
                const Shape<n>* shape = nullptr);
template <int n>
RgbImage render(const Tir<n>& image, const RenderOptions& options = {},
                const Shape<n>* shape = nullptr);
template <int n>
RgbImage render(const Cdr<n>& image, const RenderOptions& options = {},
                const Shape<n>* shape = nullptr);

#define CEDAR_RENDER_EXTERN(n)                                                              \
  extern template RgbImage render<n>(const Bir<n>&, const RenderOptions&, const Shape<n>*); \
  extern template RgbImage render<n>(const Tir<n>&, const RenderOptions&, const Shape<n>*); \
  extern template RgbImage render<n>(const Cdr<n>&, const RenderOptions&, const Shape<n>*);
CEDAR_RENDER_EXTERN(1)
CEDAR_RENDER_EXTERN(2)
CEDAR_RENDER_EXTERN(3)
CEDAR_RENDER_EXTERN(4)
#undef CEDAR_RENDER_EXTERN

}  // namespace cedar
