#pragma once
// Issue 16: the files a printer takes from a stack of layers (include/cedar/slice.hpp).
//
//   .svg  one <g> per layer (id layer_0000…, data-z the cut height, data-outer / data-holes the
//         counts), holding one <path> of all the layer's contours (fill-rule nonzero: holes are
//         clockwise), in world units (mm) with the viewBox the 2-D domain; SVG's y points down,
//         so the file holds (u, −v).
//   .cli  the Common Layer Interface 2.0, ASCII: $$HEADERSTART, $$ASCII, $$UNITS/u (millimetres
//         per file unit; cedar writes 1: coordinates in world units), $$VERSION/200, $$LAYERS/n,
//         $$HEADEREND, $$GEOMETRYSTART, per layer $$LAYER/z and one
//         $$POLYLINE/id,dir,n,x1,y1,…,xn,yn per contour (id 1; dir 1 counterclockwise outer,
//         0 clockwise hole; the first point repeated at the end, so n = points + 1),
//         $$GEOMETRYEND. Numbers are the shortest decimals that read back to the same doubles.
//   dir/  one PNG mask per layer, layer_0000.png …, by layer_mask (include/cedar/slice.hpp).
//
// Every writer builds its whole output first and writes atomically (a failure leaves no file).

#include <string>
#include <vector>

#include "cedar/slice.hpp"

namespace cedar {

/// `domain`: the layers' 2-D frame (slice_frame); its domain is the viewBox.
std::string encode_layer_svg(const std::vector<Layer>& layers, int axis, const Frame<2>& domain);
void write_layer_svg(const std::string& path, const std::vector<Layer>& layers, int axis,
                     const Frame<2>& domain);

std::string encode_cli_layers(const std::vector<Layer>& layers);
void write_cli_layers(const std::string& path, const std::vector<Layer>& layers);

/// Creates `directory` if absent and writes layer_0000.png … into it (all masks are encoded
/// before the first is written). Needs each layer's section.
void write_layer_masks(const std::string& directory, const std::vector<Layer>& layers,
                       const MaskOptions& options = {});

}  // namespace cedar
