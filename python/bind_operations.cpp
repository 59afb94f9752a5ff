// The Python module's operations on images (issue 15, docs/python.md "Operations"):
// cedar.unite / intersect / subtract / complement, cedar.offset, cedar.shell — the library's
// include/cedar/operations.hpp, the same images as `cedar csg / offset / shell` write, with the
// operation's report in Image.stats (the numbers of the CLI's --json).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/operations.hpp"
#include "module.hpp"

namespace cedar::python {
namespace {

Stats stats_of(const OperationStats& s) {
  return {{"cells", s.cells},
          {"cells_changed", s.cells_changed},
          {"cells_uncertified", s.cells_uncertified}};
}

/// The CLI's warning (larger_delta_advice) as a Python UserWarning: |r| + 2σ > δ.
template <int n>
void warn_about_delta(const std::string& what, const Cdr<n>& cdr, double r, bool shell) {
  const std::string advice = larger_delta_advice<n>(cdr, r, shell);
  if (advice.empty()) return;
  const std::string message = what + ": " + advice;
  if (PyErr_WarnEx(PyExc_UserWarning, message.c_str(), 2) != 0) throw py::error_already_set();
}

PyImage csg_py(const char* name, CsgOperation operation, const py::args& args,
               std::optional<double> sigma, std::optional<int> bits, int threads) {
  std::vector<const PyImage*> in;
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (!py::isinstance<PyImage>(args[k])) {
      throw py::type_error(std::string(name) + ": argument " + std::to_string(k + 1) +
                           " is not a cedar.Image");
    }
    in.push_back(&args[k].cast<const PyImage&>());
  }
  if (in.size() < 2) {
    throw Error(std::string(name) + ": takes two or more images, got " + std::to_string(in.size()));
  }
  if (sigma && !(std::isfinite(*sigma) && *sigma > 0)) {
    throw Error(std::string(name) + ": sigma: must be finite and > 0");
  }
  if (bits && (*bits < 2 || *bits > 32)) {
    throw Error(std::string(name) + ": bits: must be in 2..32, got " + std::to_string(*bits));
  }
  py::gil_scoped_release release;
  return std::visit(
      [&](const auto& first) -> PyImage {
        using Image = std::decay_t<decltype(first)>;
        std::vector<Image> images;
        images.reserve(in.size());
        for (std::size_t k = 0; k < in.size(); ++k) {
          const Image* im = std::get_if<Image>(&in[k]->image);
          if (!im) {
            // The CLI's words, with each image named by its file (else by its place).
            const auto label = [&](std::size_t i) {
              return in[i]->path.empty() ? "image " + std::to_string(i + 1) : in[i]->path;
            };
            const bool files = !in[k]->path.empty() && !in[0]->path.empty();
            throw Error((files ? std::string() : std::string(name) + ": ") + label(k) + ": " +
                        describe(in[k]->image) + ", but " + label(0) + " is " +
                        describe(in[0]->image) +
                        " (csg combines images of one kind and dimension)");
          }
          images.push_back(*im);
        }
        if constexpr (Image::kind != ImageKind::cdr) {
          if (sigma || bits) {
            throw Error(std::string(name) + ": sigma and bits apply to CDRs only (image 1 is " +
                        describe(in[0]->image) + ")");
          }
        }
        CsgOptions options;
        options.exec.threads = threads;
        options.sigma = sigma.value_or(0.0);
        options.bits = bits.value_or(0);
        auto done = csg<Image>(operation, images, options);
        return {std::move(done.image), "", stats_of(done.stats)};
      },
      in[0]->image);
}

PyImage complement_py(const PyImage& a, int threads) {
  Exec exec;
  exec.threads = threads;
  py::gil_scoped_release release;
  return visit_image(a, [&](const auto& image) -> PyImage {
    using Image = std::decay_t<decltype(image)>;
    auto done = complement_with_stats<Image>(image, exec);
    return {std::move(done.image), "", stats_of(done.stats)};
  });
}

/// The CDR inside `a`, or the CLI's error for another kind.
template <class F>
PyImage with_cdr(const char* name, const PyImage& a, F&& f) {
  return visit_image(a, [&](const auto& image) -> PyImage {
    using Image = std::decay_t<decltype(image)>;
    if constexpr (Image::kind != ImageKind::cdr) {
      // The CLI's words, the image named by its file (else by the function).
      throw Error((a.path.empty() ? std::string(name) : a.path) + ": " + describe(a.image) +
                  ": cedar " + name + " takes a CDR (convert it with cedar convert --to cdr)");
    } else {
      return f(image);
    }
  });
}

PyImage offset_py(const PyImage& a, double by, int threads) {
  if (!std::isfinite(by)) throw Error("offset: by: must be a finite number");
  return with_cdr("offset", a, [&](const auto& cdr) -> PyImage {
    constexpr int n = dim_of<std::decay_t<decltype(cdr)>>;
    warn_about_delta<n>("offset", cdr, by, false);
    OffsetOptions options;
    options.exec.threads = threads;
    py::gil_scoped_release release;
    const std::int64_t grown = offset_growth<n>(cdr, by);
    auto done = offset_with_stats<n>(cdr, by, options);
    Stats stats = stats_of(done.stats);
    stats.emplace_back("by", by);
    stats.emplace_back("grown_cells", grown);
    return {std::move(done.image), "", std::move(stats)};
  });
}

/// A drain as the CLI's --drain takes it: (x, y, z, d) or (x, y, z, d, ax, ay, az) in 3-D.
template <int n>
Drain<n> drain_of(const std::vector<double>& v, std::size_t k) {
  if (v.size() != static_cast<std::size_t>(n + 1) &&
      v.size() != static_cast<std::size_t>(2 * n + 1)) {
    throw Error("shell: drains[" + std::to_string(k) + "]: expected " + std::to_string(n + 1) +
                " or " + std::to_string(2 * n + 1) + " numbers for a " + std::to_string(n) +
                "-D image (point, diameter[, axis]), got " + std::to_string(v.size()));
  }
  Drain<n> d;
  for (int i = 0; i < n; ++i) d.point[i] = v[static_cast<std::size_t>(i)];
  d.diameter = v[static_cast<std::size_t>(n)];
  for (int i = 0; i < n; ++i) {
    d.axis[i] = v.size() > static_cast<std::size_t>(n + 1) ? v[static_cast<std::size_t>(n + 1 + i)]
                                                           : (i == n - 1 ? 1.0 : 0.0);
  }
  for (double x : v) {
    if (!std::isfinite(x)) {
      throw Error("shell: drains[" + std::to_string(k) + "]: every number must be finite");
    }
  }
  return d;
}

PyImage shell_py(const PyImage& a, double thickness, bool outward,
                 const std::vector<std::vector<double>>& drains, int threads) {
  if (!(std::isfinite(thickness) && thickness > 0)) {
    throw Error("shell: thickness: must be a finite number > 0");
  }
  return with_cdr("shell", a, [&](const auto& cdr) -> PyImage {
    constexpr int n = dim_of<std::decay_t<decltype(cdr)>>;
    ShellOptions<n> options;
    options.exec.threads = threads;
    options.outward = outward;
    for (std::size_t k = 0; k < drains.size(); ++k)
      options.drains.push_back(drain_of<n>(drains[k], k));
    warn_about_delta<n>("shell", cdr, thickness, true);
    py::gil_scoped_release release;
    auto done = shell_with_stats<n>(cdr, thickness, options);
    Stats stats = stats_of(done.stats);
    stats.emplace_back("thickness", thickness);
    stats.emplace_back("outward", outward);
    stats.emplace_back("drains", static_cast<std::int64_t>(drains.size()));
    return {std::move(done.image), "", std::move(stats)};
  });
}

}  // namespace

void bind_operations(py::module_& mod) {
  using py::arg;
  const auto def_csg = [&](const char* name, CsgOperation op, const char* doc) {
    mod.def(
        name,
        [name, op](const py::args& images, std::optional<double> sigma, std::optional<int> bits,
                   int threads) { return csg_py(name, op, images, sigma, bits, threads); },
        arg("sigma") = py::none(), arg("bits") = py::none(), arg("threads") = 0, doc);
  };
  def_csg("unite", CsgOperation::unite,
          "unite(a, b, *more, sigma=None, bits=None, threads=0): A ∪ B ∪ … as `cedar csg union`");
  def_csg("intersect", CsgOperation::intersect,
          "intersect(a, b, *more, sigma=None, bits=None, threads=0): A ∩ B ∩ … as `cedar csg "
          "intersection`");
  def_csg("subtract", CsgOperation::subtract,
          "subtract(a, b, *more, sigma=None, bits=None, threads=0): A ∖ (B ∪ …) as `cedar csg "
          "difference`");
  mod.def("complement", &complement_py, arg("image"), py::kw_only(), arg("threads") = 0,
          "The complement (−u; a BIR's 1 − b) as `cedar csg complement`");
  mod.def("offset", &offset_py, arg("image"), py::kw_only(), arg("by"), arg("threads") = 0,
          "A CDR of A ⊕ B_R (by = R > 0) or A ⊖ B_|R| (R < 0) as `cedar offset --by R`");
  mod.def("shell", &shell_py, arg("image"), py::kw_only(), arg("thickness"), arg("outward") = false,
          arg("drains") = std::vector<std::vector<double>>{}, arg("threads") = 0,
          "A ∖ (A ⊖ B_T) (outward: (A ⊕ B_T) ∖ A) minus the drains, as `cedar shell`");
}

}  // namespace cedar::python
