// The Python module's slices (issue 16, docs/python.md "Slices"): cedar.slice — the 2-D CDR of a
// plane section of a 3-D CDR —, cedar.slice_layers — the layers `cedar slice` writes, each with
// its contours as numpy arrays —, and cedar.contours of a 2-D CDR. The library does the work
// (include/cedar/slice.hpp); this file moves arrays and options, with the GIL released.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/slice.hpp"
#include "module.hpp"

namespace cedar::python {
namespace {

/// An axis as `cedar slice --axis` takes it: 0, 1, 2 or "x", "y", "z" (also "0", "1", "2").
int axis_of(const char* name, const py::object& axis) {
  if (py::isinstance<py::str>(axis)) {
    const std::string t = axis.cast<std::string>();
    if (t == "x" || t == "0") return 0;
    if (t == "y" || t == "1") return 1;
    if (t == "z" || t == "2") return 2;
    throw Error(std::string(name) + ": axis: expected x, y, z, 0, 1 or 2, got \"" + t + "\"");
  }
  if (py::isinstance<py::int_>(axis) && !py::isinstance<py::bool_>(axis)) {
    const long a = axis.cast<long>();
    if (a >= 0 && a <= 2) return static_cast<int>(a);
    throw Error(std::string(name) + ": axis: expected x, y, z, 0, 1 or 2, got " +
                std::to_string(a));
  }
  throw py::type_error(std::string(name) + ": axis: expected an int 0..2 or \"x\", \"y\", \"z\"");
}

const Cdr<3>& cdr3_of(const char* name, const PyImage& im) {
  const Cdr<3>* cdr = std::get_if<Cdr<3>>(&im.image);
  if (!cdr) {
    // The CLI's words, the image named by its file (else by the function).
    throw Error((im.path.empty() ? std::string(name) : im.path) + ": holds " + describe(im.image) +
                "; cedar slice cuts 3-D CDRs (make one with cedar make or convert)");
  }
  return *cdr;
}

void check_sigma(const char* name, std::optional<double> sigma) {
  if (sigma && !(std::isfinite(*sigma) && *sigma > 0)) {
    throw Error(std::string(name) + ": sigma: must be a finite number > 0");
  }
}

PyImage slice_py(const PyImage& im, const py::object& axis_obj, double h,
                 std::optional<double> sigma, bool prune, int threads) {
  const Cdr<3>& cdr = cdr3_of("slice", im);
  const int axis = axis_of("slice", axis_obj);
  check_sigma("slice", sigma);
  SliceOptions options;
  options.exec.threads = threads;
  options.prune = prune;
  py::gil_scoped_release release;
  if (!sigma) return {slice(cdr, axis, h, options)};
  return {slice(cdr, axis, h, slice_frame(cdr.frame, axis, *sigma), cdr.quant, options)};
}

py::dict contour_dict(const Contour& c) {
  py::array_t<double> points({static_cast<py::ssize_t>(c.points.size()), py::ssize_t{2}});
  double* p = points.mutable_data();
  for (const Vec<2>& x : c.points) {
    *p++ = x[0];
    *p++ = x[1];
  }
  py::array_t<double> edge_bound(static_cast<py::ssize_t>(c.edge_bound.size()));
  std::copy(c.edge_bound.begin(), c.edge_bound.end(), edge_bound.mutable_data());
  py::dict d;
  d["points"] = points;
  d["hole"] = c.hole;
  d["parent"] = c.parent;
  d["depth"] = c.depth;
  d["area"] = c.area;
  d["perimeter"] = c.perimeter;
  d["edge_bound"] = edge_bound;
  d["bound"] = c.bound;
  return d;
}

py::list contour_list(const std::vector<Contour>& contours) {
  py::list l;
  for (const Contour& c : contours) l.append(contour_dict(c));
  return l;
}

py::list contours_py(const PyImage& im, int threads) {
  const Cdr<2>* cdr = std::get_if<Cdr<2>>(&im.image);
  if (!cdr) {
    throw Error(std::string("contours: the image is a ") + std::to_string(dimension(im.image)) +
                "-D " + image_kind_name(kind_of(im.image)) + "; contours are of 2-D CDRs");
  }
  Exec exec;
  exec.threads = threads;
  std::vector<Contour> c;
  {
    py::gil_scoped_release release;
    c = contours(*cdr, exec);
  }
  return contour_list(c);
}

/// A mask as a (height, width, channels) uint8 array, row 0 at the top (as the PNG).
py::array_t<std::uint8_t> mask_array(const RgbImage& mask) {
  py::array_t<std::uint8_t> a(
      {py::ssize_t{mask.height}, py::ssize_t{mask.width}, py::ssize_t{mask.channels}});
  std::copy(mask.pixels.begin(), mask.pixels.end(), a.mutable_data());
  return a;
}

py::list slice_layers_py(const PyImage& im, double layer, std::optional<double> start,
                         const py::object& axis_obj, std::optional<double> sigma, bool sections,
                         bool masks, std::optional<double> pixel, bool uncertain, int threads) {
  if (pixel && !(std::isfinite(*pixel) && *pixel > 0)) {
    throw Error("slice_layers: pixel: must be a finite number > 0");
  }
  if ((pixel || uncertain) && !masks) {
    throw Error("slice_layers: pixel and uncertain apply with masks=True only");
  }
  const Cdr<3>& cdr = cdr3_of("slice_layers", im);
  check_sigma("slice_layers", sigma);
  SliceLayersOptions options;
  options.exec.threads = threads;
  options.axis = axis_of("slice_layers", axis_obj);
  options.start = start.value_or(std::numeric_limits<double>::quiet_NaN());
  if (start && !std::isfinite(*start)) throw Error("slice_layers: start: must be finite");
  options.sigma = sigma.value_or(0.0);
  options.keep_sections = sections || masks;
  std::vector<Layer> layers;
  std::vector<RgbImage> pictures;
  {
    py::gil_scoped_release release;
    layers = slice_layers(cdr, layer, options);
    if (masks) {
      MaskOptions mask;
      mask.pixel = pixel.value_or(0.0);
      mask.uncertain = uncertain;
      for (const Layer& l : layers) pictures.push_back(layer_mask(l, mask));
    }
  }
  py::list out;
  for (std::size_t k = 0; k < layers.size(); ++k) {
    Layer& l = layers[k];
    py::dict d;
    d["z"] = l.z;
    d["outer"] = l.outer;
    d["holes"] = l.holes;
    d["area"] = l.area;
    d["perimeter"] = l.perimeter;
    d["bound"] = l.bound;
    d["contours"] = contour_list(l.contours);
    if (masks) d["mask"] = mask_array(pictures[k]);
    if (sections) d["section"] = py::cast(PyImage{std::move(l.section)});
    out.append(d);
  }
  return out;
}

}  // namespace

void bind_slices(py::module_& mod) {
  using py::arg;
  mod.def("slice", &slice_py, arg("image"), arg("axis"), arg("h"), py::kw_only(),
          arg("sigma") = py::none(), arg("prune") = true, arg("threads") = 0,
          "The 2-D CDR of the section of a 3-D CDR by the plane x_axis = h (plane axes: z → (x, "
          "y), y → (x, z), x → (y, z)); sigma: its cell size (default the CDR's)");
  mod.def("slice_layers", &slice_layers_py, arg("image"), py::kw_only(), arg("layer"),
          arg("start") = py::none(), arg("axis") = 2, arg("sigma") = py::none(),
          arg("sections") = false, arg("masks") = false, arg("pixel") = py::none(),
          arg("uncertain") = false, arg("threads") = 0,
          "The layers of `cedar slice`: a list of dicts {z, outer, holes, area, perimeter, bound, "
          "contours[, section][, mask]}");
  mod.def("contours", &contours_py, arg("image"), py::kw_only(), arg("threads") = 0,
          "The closed, oriented, nested contours of a 2-D CDR with their certified bounds");
}

}  // namespace cedar::python
