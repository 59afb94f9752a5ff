// Issue 16 (include/cedar/io/layer_files.hpp): a stack of layers in the Common Layer Interface
// 2.0, ASCII — the slice format of powder-bed machines. Units: 1 mm per file unit.

#include <cstddef>
#include <string>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/io/files.hpp"
#include "cedar/io/layer_files.hpp"

namespace cedar {

std::string encode_cli_layers(const std::vector<Layer>& layers) {
  using detail::format_number;
  std::string s;
  s += "$$HEADERSTART\n$$ASCII\n$$UNITS/1\n$$VERSION/200\n";
  s += "$$LAYERS/" + std::to_string(layers.size()) + "\n$$HEADEREND\n$$GEOMETRYSTART\n";
  for (const Layer& l : layers) {
    s += "$$LAYER/" + format_number(l.z) + "\n";
    for (const Contour& c : l.contours) {
      s += "$$POLYLINE/1," + std::string(c.hole ? "0" : "1") + "," +
           std::to_string(c.points.size() + 1);
      for (std::size_t j = 0; j <= c.points.size(); ++j) {
        const Vec<2>& p = c.points[j % c.points.size()];
        s += "," + format_number(p[0]) + "," + format_number(p[1]);
      }
      s += "\n";
    }
  }
  s += "$$GEOMETRYEND\n";
  return s;
}

void write_cli_layers(const std::string& path, const std::vector<Layer>& layers) {
  write_text_file(path, encode_cli_layers(layers));
}

}  // namespace cedar
