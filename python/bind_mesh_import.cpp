// The Python module's mesh import (issue 13, docs/python.md "Meshes in"): cedar.make of a mesh
// file as `cedar make MESH` does (the same frame, δ, solid, bytes), cedar.make_from_mesh of numpy
// arrays, cedar.read_mesh. The library does the work (include/cedar/mesh_import.hpp); this file
// only moves arrays and options, with the GIL released while it works.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/error.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh_import.hpp"
#include "module.hpp"

namespace cedar::python {
namespace {

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot);
  for (char& c : e) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return e;
}

Stats stats_of(const MeshConvertStats& s) {
  return {{"triangles", s.triangles},
          {"block_tests", s.block_tests},
          {"cell_evaluations", s.cell_evaluations},
          {"distance_evaluations", s.distance_evaluations},
          {"rays", s.rays},
          {"unproven_cells", s.unproven_cells}};
}

/// Checks, frames and rasterises `mesh` as `cedar make MESH` (apps/cedar/make_mesh.cpp) does,
/// with δ = 2σ unless given (the CLI's default for every output but .vdb). Called without the GIL.
PyImage make_mesh(const Mesh<3>& mesh, const std::string& source, double sigma,
                  const std::string& kind, std::optional<double> delta, std::optional<int> bits,
                  double thicken, const std::optional<std::vector<double>>& domain, int threads) {
  if (!(std::isfinite(thicken) && thicken >= 0)) {
    throw Error("make: thicken: must be finite and >= 0");
  }
  const MeshSolid solid{thicken};
  check_mesh_input(mesh, source, !(thicken > 0));
  const double clip = delta ? *delta : 2 * sigma;
  Frame<3> frame;
  if (!domain) {
    frame = frame_for(mesh, sigma, clip, solid);
  } else {
    if (domain->size() != 6) {
      throw Error("make: domain: expected (x0, y0, z0, x1, y1, z1), 6 numbers, got " +
                  std::to_string(domain->size()));
    }
    Box<3> box;
    for (int i = 0; i < 3; ++i) {
      box.lo[i] = (*domain)[static_cast<std::size_t>(i)];
      box.hi[i] = (*domain)[static_cast<std::size_t>(i + 3)];
    }
    frame = frame_covering<3>(box, sigma);
  }
  ConvertOptions options;
  options.exec.threads = threads;
  if (kind == "cdr") {
    const Quant q = Quant::from_delta(clip, bits.value_or(8));
    auto made = to_cdr_with_stats(mesh, frame, q, options, solid);
    return {std::move(made.image), "", stats_of(made.stats)};
  }
  if (kind == "tir") {
    auto made = to_tir_with_stats(mesh, frame, options, solid);
    return {std::move(made.image), "", stats_of(made.stats)};
  }
  auto made = to_bir_with_stats(mesh, frame, options, solid);
  return {std::move(made.image), "", stats_of(made.stats)};
}

/// make's checks of the options shared with scenes (cedar_module.cpp checks them for make()).
double cell_size(std::optional<double> res, std::optional<double> sigma, const std::string& kind,
                 std::optional<double> delta, std::optional<int> bits) {
  if (res.has_value() == sigma.has_value()) {
    throw Error("make_from_mesh: give exactly one of res (cells per unit) and sigma (cell size)");
  }
  const double cell = sigma ? *sigma : 1.0 / *res;
  if (!(std::isfinite(cell) && cell > 0)) {
    throw Error(std::string("make_from_mesh: ") + (sigma ? "sigma" : "res") +
                ": must be finite and > 0");
  }
  if (kind != "cdr" && kind != "tir" && kind != "bir") {
    throw Error("make_from_mesh: kind: must be \"cdr\", \"tir\" or \"bir\", got \"" + kind + "\"");
  }
  if (kind != "cdr" && (delta || bits)) {
    throw Error("make_from_mesh: delta and bits apply to kind=\"cdr\" only");
  }
  if (delta && !(std::isfinite(*delta) && *delta > 0)) {
    throw Error("make_from_mesh: delta: must be finite and > 0");
  }
  return cell;
}

PyImage make_from_mesh_py(const InArray<double>& vertices, const InArray<std::int64_t>& faces,
                          std::optional<double> res, std::optional<double> sigma,
                          const std::string& kind, std::optional<double> delta,
                          std::optional<int> bits, double thicken,
                          const std::optional<std::vector<double>>& domain, int threads) {
  const double cell = cell_size(res, sigma, kind, delta, bits);
  if (vertices.ndim() != 2 || vertices.shape(1) != 3) {
    throw Error("make_from_mesh: vertices: must have shape (V, 3)");
  }
  if (faces.ndim() != 2 || faces.shape(1) != 3) {
    throw Error("make_from_mesh: faces: must have shape (F, 3) (triangles)");
  }
  const Mesh<3> mesh = mesh_from_arrays<3>("make_from_mesh", vertices, faces);
  py::gil_scoped_release release;
  return make_mesh(mesh, "make_from_mesh", cell, kind, delta, bits, thicken, domain, threads);
}

py::tuple read_mesh_py(const std::string& path, int n) {
  if (n != 2 && n != 3)
    throw Error(path + ": n: mesh files hold 2-D or 3-D meshes, not " + std::to_string(n) + "-D");
  if (n == 2) {
    Mesh<2> mesh;
    {
      py::gil_scoped_release release;
      mesh = read_mesh<2>(path);
    }
    return mesh_arrays<2>(mesh);
  }
  Mesh<3> mesh;
  {
    py::gil_scoped_release release;
    mesh = read_mesh<3>(path);
  }
  return mesh_arrays<3>(mesh);
}

}  // namespace

bool is_mesh_path(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".stl" || e == ".obj" || e == ".ply" || e == ".3mf";
}

PyImage make_mesh_file(const std::string& path, double sigma, const std::string& kind,
                       std::optional<double> delta, std::optional<int> bits, double thicken,
                       const std::optional<std::vector<double>>& domain, int threads) {
  py::gil_scoped_release release;
  const Mesh<3> mesh = read_mesh<3>(path);
  PyImage made = make_mesh(mesh, path, sigma, kind, delta, bits, thicken, domain, threads);
  return made;
}

void bind_mesh_import(py::module_& mod) {
  using py::arg;
  mod.def("make_from_mesh", &make_from_mesh_py, arg("vertices"), arg("faces"), py::kw_only(),
          arg("res") = py::none(), arg("sigma") = py::none(), arg("kind") = "cdr",
          arg("delta") = py::none(), arg("bits") = py::none(), arg("thicken") = 0.0,
          arg("domain") = py::none(), arg("threads") = 0,
          "Rasterises a triangle mesh — vertices (V, 3) float64 in (x, y, z) order, faces (F, 3) "
          "int64 — as `cedar make` rasterises a mesh file");
  mod.def("read_mesh", &read_mesh_py, arg("path"), py::kw_only(), arg("n") = 3,
          "Reads a mesh by extension (.stl .ply .obj .3mf; 2-D .ply .obj with n=2): (vertices (V, "
          "n) float64, faces (F, n) int64)");
}

}  // namespace cedar::python
