// Issue 16, docs/slices.md "Pictures": one layer as a PNG mask over its 2-D domain. A pixel centre
// in a certified interior disc is white, in a certified exterior disc black; in the uncertain band
// the contours decide (nonzero winding, by scanline), or it is grey when asked.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/slice.hpp"
#include "slice/disc_gaps.hpp"

namespace cedar {

RgbImage layer_mask(const Layer& layer, const MaskOptions& options) {
  const Frame<2>& f = layer.section.frame;
  const double pixel = options.pixel > 0.0 ? options.pixel : f.sigma;
  if (!std::isfinite(pixel)) {
    throw Error("layer mask: pixel must be a finite number > 0, got " +
                detail::format_number(pixel));
  }
  std::array<double, 2> extent;
  std::array<std::int64_t, 2> count;
  std::array<double, 2> wide;
  for (int i = 0; i < 2; ++i) {
    extent[i] = f.sigma * static_cast<double>(f.size[i]);
    wide[i] = std::max(1.0, std::ceil(extent[i] / pixel * (1.0 - 1e-12)));
  }
  // Checked in double before the casts: at pixel 1e-300 the cast was undefined and drew 1 x 1.
  if (!(wide[0] * wide[1] <= static_cast<double>(std::int64_t{1} << 28))) {
    throw Error("layer mask: pixel " + detail::format_number(pixel) + " gives " +
                detail::format_number(wide[0]) + " x " + detail::format_number(wide[1]) +
                " pixels (at most 2^28)");
  }
  for (int i = 0; i < 2; ++i) count[i] = static_cast<std::int64_t>(wide[i]);
  const int width = static_cast<int>(count[0]), height = static_cast<int>(count[1]);
  RgbImage image = RgbImage::filled(width, height, 0, 0, 0);
  std::vector<std::pair<double, int>> crossings;
  for (int r = 0; r < height; ++r) {
    const double y = f.origin[1] + pixel * (static_cast<double>(height - r) - 0.5);
    // Winding number of the contours along the row: +1 for an upward edge right of x.
    crossings.clear();
    for (const Contour& c : layer.contours) {
      for (std::size_t i = 0, n = c.points.size(); i < n; ++i) {
        const Vec<2>& a = c.points[i];
        const Vec<2>& b = c.points[(i + 1) % n];
        const bool up = a[1] <= y && y < b[1], down = b[1] <= y && y < a[1];
        if (!up && !down) continue;
        const double t = (y - a[1]) / (b[1] - a[1]);
        crossings.emplace_back(a[0] + t * (b[0] - a[0]), up ? 1 : -1);
      }
    }
    std::sort(crossings.begin(), crossings.end());
    int total = 0;
    for (const auto& c : crossings) total += c.second;
    std::size_t next = 0;
    int left = 0;  // Σ dir of the crossings at or left of x
    for (int col = 0; col < width; ++col) {
      const double x = f.origin[0] + pixel * (static_cast<double>(col) + 0.5);
      while (next < crossings.size() && crossings[next].first <= x)
        left += crossings[next++].second;
      const int side = detail::certified_side(layer.section, Vec<2>{{x, y}});
      std::uint8_t value;
      if (side < 0) {
        value = 255;
      } else if (side > 0) {
        value = 0;
      } else if (options.uncertain) {
        value = 128;
      } else {
        value = total - left != 0 ? 255 : 0;
      }
      std::uint8_t* p = image.at(col, r);
      p[0] = p[1] = p[2] = value;
    }
  }
  return image;
}

}  // namespace cedar
