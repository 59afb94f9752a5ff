// The Python module's certificate of a mesh (issue 14, docs/mesh_bound.md): cedar.mesh_bound(cdr,
// mesh) — the keys `cedar mesh --certify --json` prints, as a dict. The library does the work
// (include/cedar/mesh_bound.hpp); this file moves the arrays, with the GIL released.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>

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

}  // namespace

void bind_mesh_bound(py::module_& mod) {
  using py::arg;
  mod.def("mesh_bound", &mesh_bound_py, arg("cdr"), arg("mesh"), py::kw_only(), arg("threads") = 0,
          "The certificate of a mesh (vertices, faces) against a 3-D CDR: a dict with "
          "hausdorff_bound (every point of the mesh within it of the boundary of every shape the "
          "CDR is correct for), hausdorff_bound_reverse (every point of that boundary within it of "
          "the mesh; None: not proven), separates, "
          "min_angle_p1 (degrees) and triangles — the keys of `cedar mesh --certify --json`");
}

}  // namespace cedar::python
