// Issue 16: a stack of layers — heights Z0 + (i + ½)H below the top of the domain, each cut by
// slice() (docs/slices.md) and contoured by contours(), in parallel over layers (each layer is
// computed on its own, so the result does not depend on the thread count).

#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/slice.hpp"
#include "core/parallel.hpp"

namespace cedar {

namespace {
constexpr std::int64_t kMaxLayers = 1000000;
}

std::vector<double> layer_heights(const Frame<3>& frame, int axis, double layer_height,
                                  double start) {
  slice_plane_axes(axis);  // checks the axis
  const double bottom = frame.origin[axis];
  const double extent = frame.sigma * static_cast<double>(frame.size[axis]);
  const double top = bottom + extent;
  using detail::format_number;
  if (!(layer_height > 0.0) || !std::isfinite(layer_height)) {
    throw Error("slice: layer height must be a finite number > 0, got " +
                format_number(layer_height));
  }
  if (layer_height > extent) {
    throw Error("slice: layer height " + format_number(layer_height) +
                " is larger than the domain's extent " + format_number(extent) + " along axis " +
                std::to_string(axis));
  }
  const double z0 = std::isnan(start) ? bottom : start;
  if (!std::isfinite(z0))
    throw Error("slice: start must be a finite number, got " + format_number(z0));
  if ((top - z0) / layer_height > static_cast<double>(kMaxLayers)) {
    throw Error("slice: layer height " + format_number(layer_height) + " from " +
                format_number(z0) + " gives more than " + std::to_string(kMaxLayers) + " layers");
  }
  std::vector<double> heights;
  for (std::int64_t i = 0;; ++i) {
    const double z = z0 + (static_cast<double>(i) + 0.5) * layer_height;
    if (!(z < top)) break;
    heights.push_back(z);
  }
  if (heights.empty()) {
    throw Error("slice: no layer: the first cut " + format_number(z0 + 0.5 * layer_height) +
                " is not below the top of the domain " + format_number(top));
  }
  return heights;
}

std::vector<Layer> slice_layers(const Cdr<3>& cdr, double layer_height,
                                const SliceLayersOptions& options) {
  const int axis = options.axis;
  const std::vector<double> heights = layer_heights(cdr.frame, axis, layer_height, options.start);
  const Frame<2> frame = options.sigma > 0.0 ? slice_frame(cdr.frame, axis, options.sigma)
                                             : slice_frame(cdr.frame, axis);
  std::vector<Layer> layers(heights.size());
  std::mutex lock;
  std::int64_t failed_at = std::numeric_limits<std::int64_t>::max();
  std::exception_ptr failure;
  Exec inner;  // the caller's arena; no progress per layer
  inner.cancel = options.exec.cancel;
  SliceOptions slice_options;
  slice_options.exec = inner;
  detail::parallel_chunks_in_arena(
      static_cast<std::int64_t>(heights.size()), options.exec, [&](std::int64_t i) {
        try {
          Layer& l = layers[static_cast<std::size_t>(i)];
          l.z = heights[static_cast<std::size_t>(i)];
          l.section = slice(cdr, axis, l.z, frame, cdr.quant, slice_options);
          l.contours = contours(l.section, inner);
          for (const Contour& c : l.contours) {
            (c.hole ? l.holes : l.outer) += 1;
            l.area += c.area;
            l.perimeter += c.perimeter;
            l.bound = std::max(l.bound, c.bound);
          }
          if (!options.keep_sections) l.section = Cdr<2>{};
        } catch (...) {
          const std::lock_guard<std::mutex> guard(lock);
          if (i < failed_at) {
            failed_at = i;
            failure = std::current_exception();
          }
        }
      });
  if (failure) std::rethrow_exception(failure);
  return layers;
}

}  // namespace cedar
