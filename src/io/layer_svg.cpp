// Issue 16 (include/cedar/io/layer_files.hpp): a stack of layers as one SVG, one <g> per layer,
// in world units (mm), like the per-layer SVGs of SLA printers' archives.

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/io/files.hpp"
#include "cedar/io/layer_files.hpp"

namespace cedar {

std::string encode_layer_svg(const std::vector<Layer>& layers, int axis, const Frame<2>& domain) {
  using detail::format_number;
  const auto plane = slice_plane_axes(axis);
  const char* names = "xyz";
  const double lo_u = domain.origin[0], lo_v = domain.origin[1];
  const double width = domain.sigma * static_cast<double>(domain.size[0]);
  const double height = domain.sigma * static_cast<double>(domain.size[1]);
  const double hi_v = lo_v + height;
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + format_number(width) +
       "mm\" height=\"" + format_number(height) + "mm\" viewBox=\"" + format_number(lo_u) + " " +
       format_number(-hi_v) + " " + format_number(width) + " " + format_number(height) + "\">\n";
  s += std::string("<desc>cedar slice: ") + std::to_string(layers.size()) + " layers across " +
       names[axis] + "; plane coordinates (" + names[plane[0]] + ", " + names[plane[1]] +
       ") in mm, stored as (" + names[plane[0]] + ", -" + names[plane[1]] +
       ") because SVG's y points down</desc>\n";
  char id[32];
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const Layer& l = layers[i];
    std::snprintf(id, sizeof id, "layer_%04zu", i);
    s += std::string("<g id=\"") + id + "\" data-z=\"" + format_number(l.z) + "\" data-outer=\"" +
         std::to_string(l.outer) + "\" data-holes=\"" + std::to_string(l.holes) +
         "\" data-bound=\"" + format_number(l.bound) + "\">\n";
    if (!l.contours.empty()) {
      s += "<path fill=\"black\" fill-rule=\"nonzero\" d=\"";
      for (std::size_t k = 0; k < l.contours.size(); ++k) {
        const Contour& c = l.contours[k];
        for (std::size_t j = 0; j < c.points.size(); ++j) {
          s += j == 0 ? (k == 0 ? "M" : " M") : " L";
          s += format_number(c.points[j][0]) + "," + format_number(-c.points[j][1]);
        }
        s += " Z";
      }
      s += "\"/>\n";
    }
    s += "</g>\n";
  }
  s += "</svg>\n";
  return s;
}

void write_layer_svg(const std::string& path, const std::vector<Layer>& layers, int axis,
                     const Frame<2>& domain) {
  write_text_file(path, encode_layer_svg(layers, axis, domain));
}

}  // namespace cedar
