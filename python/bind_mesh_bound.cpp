// The Python module's certificate of a mesh (issue 14, docs/mesh_bound.md): cedar.mesh_bound(cdr,
// mesh) — the keys `cedar mesh --certify --json` prints, as a dict — and the adaptive mesh with
// what the mesher did (cedar.adaptive_mesh: the keys --adaptive adds, coarse_start among them). The
// library does the work (include/cedar/mesh_bound.hpp); this file moves the arrays, with the GIL
// released.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/error.hpp"
#include "cedar/mesh_bound.hpp"
#include "module.hpp"

namespace cedar::python {
namespace {

py::dict mesh_bound_py(const PyImage& im, const py::tuple& mesh, int threads) {
  const Cdr<3>* cdr = std::get_if<Cdr<3>>(&im.image);
  if (!cdr) {
    throw Error((im.path.empty() ? std::string("mesh_bound") : im.path) + ": holds " +
                describe(im.image) + "; mesh_bound needs a 3-D CDR (its balls bound the mesh)");
  }
  if (mesh.size() != 2) {
    throw py::type_error(
        "mesh_bound: mesh: expected (vertices (V, 3), faces (F, 3)), as to_mesh "
        "returns");
  }
  const auto v = mesh[0].cast<InArray<double>>();
  const auto f = mesh[1].cast<InArray<std::int64_t>>();
  if (v.ndim() != 2 || v.shape(1) != 3) {
    throw Error("mesh_bound: mesh: vertices must have shape (V, 3)");
  }
  if (f.ndim() != 2 || f.shape(1) != 3) {
    throw Error("mesh_bound: mesh: faces must have shape (F, 3)");
  }
  const Mesh<3> m = mesh_from_arrays<3>("mesh_bound: mesh", v, f);
  MeshBound b;
  {
    py::gil_scoped_release release;
    Exec exec;
    exec.threads = threads;
    b = mesh_bound(*cdr, m, exec);
  }
  py::dict d;
  d["hausdorff_bound"] = b.hausdorff_bound;
  d["hausdorff_bound_reverse"] =
      b.hausdorff_bound_reverse ? py::object(py::float_(*b.hausdorff_bound_reverse)) : py::none();
  d["separates"] = b.separates;
  d["min_angle_p1"] = b.min_angle_p1;
  d["triangles"] = b.triangles;
  return d;
}

py::dict adaptive_mesh_py(const PyImage& im, double max_error, int threads) {
  const Cdr<3>* cdr = std::get_if<Cdr<3>>(&im.image);
  if (!cdr) {
    throw Error((im.path.empty() ? std::string("adaptive_mesh") : im.path) + ": holds " +
                describe(im.image) + "; adaptive_mesh needs a 3-D CDR");
  }
  MeshOptions options;
  options.exec.threads = threads;
  options.adaptive = true;
  options.max_error = max_error;
  AdaptiveStats stats;
  Mesh<3> mesh;
  {
    py::gil_scoped_release release;
    mesh = adaptive_mesh(*cdr, options, &stats);
  }
  const py::tuple arrays = mesh_arrays<3>(mesh);
  py::dict d;
  d["vertices"] = arrays[0];
  d["faces"] = arrays[1];
  d["max_error"] = stats.max_error;
  d["plain_triangles"] = stats.plain_triangles;
  d["coarse_start"] = stats.coarse_factor;
  d["coarse_triangles"] = stats.coarse_triangles;
  d["coarse_splits"] = stats.coarse_splits;
  d["collapses"] = stats.collapses;
  d["flips"] = stats.flips;
  d["relocations"] = stats.relocations;
  return d;
}

}  // namespace

void bind_mesh_bound(py::module_& mod) {
  using py::arg;
  mod.def("mesh_bound", &mesh_bound_py, arg("cdr"), arg("mesh"), py::kw_only(), arg("threads") = 0,
          "The certificate of a mesh (vertices, faces) against a 3-D CDR: a dict with "
          "hausdorff_bound (every point of the mesh within it of the boundary of every shape the "
          "CDR is correct for), hausdorff_bound_reverse (every point of that boundary within it of "
          "the mesh; None: not proven), separates, "
          "min_angle_p1 (degrees) and triangles — the keys of `cedar mesh --certify --json`");
  mod.def("adaptive_mesh", &adaptive_mesh_py, arg("cdr"), py::kw_only(), arg("max_error") = 0.0,
          arg("threads") = 0,
          "The certified adaptive mesh of a 3-D CDR (to_mesh(image, adaptive=True)) and what the "
          "mesher did, as a dict: vertices, faces, max_error (the E kept; 0 asks for the default), "
          "plain_triangles, coarse_start (the factor k of the coarse lattice the collapses began "
          "from; 1: the plain mesh), coarse_triangles, coarse_splits (the edges the coarse "
          "start's repair split), collapses, flips, relocations");
}

}  // namespace cedar::python
