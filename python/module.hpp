#pragma once
// What the files of the Python module share (docs/python.md): the wrapped scene and image types,
// the array conventions, mesh arrays, and the functions that register each topic's bindings
// (cedar_module.cpp: scenes, make, images, check, meshes out; bind_mesh_import.cpp: meshes in;
// bind_operations.cpp: CSG, offset, shell; bind_slices.cpp: slices and layers).
//
// The types live in a named namespace (not an anonymous one) so that every file names the same
// C++ type and pybind11 finds the one registration of cedar.Image and cedar.Scene.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/image.hpp"
#include "cedar/mesh.hpp"
#include "cedar/scene.hpp"

namespace cedar::python {

namespace py = pybind11;

template <class T>
using InArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

/// A parsed scene and where it came from.
struct PyScene {
  AnyScene scene;
  std::string source;
};

/// One value of an operation's report (the keys and values of the CLI's --json).
using StatValue = std::variant<std::int64_t, double, bool>;
using Stats = std::vector<std::pair<std::string, StatValue>>;

/// An image, the file it was read from (empty when made in memory): check() reports it as
/// `cedar check --json` reports its FILE; and what the operation that made it reported (empty
/// for an image read or made from a scene): Image.stats.
struct PyImage {
  PyImage(AnyImage i, std::string p = {}, Stats s = {})
      : image(std::move(i)), path(std::move(p)), stats(std::move(s)) {}
  AnyImage image;
  std::string path;
  Stats stats;
};

template <class Image>
constexpr int dim_of = image_dimension<Image>;

template <class F>
decltype(auto) visit_image(const PyImage& im, F&& f) {
  return std::visit(std::forward<F>(f), im.image);
}

/// (vertices (V, n) float64, faces (F, n) int64) of a mesh.
template <int n>
py::tuple mesh_arrays(const Mesh<n>& mesh) {
  py::array_t<double> v({static_cast<py::ssize_t>(mesh.vertices.size()), py::ssize_t{n}});
  py::array_t<std::int64_t> f({static_cast<py::ssize_t>(mesh.simplices.size()), py::ssize_t{n}});
  double* pv = v.mutable_data();
  for (const Vec<n>& x : mesh.vertices)
    for (int i = 0; i < n; ++i) *pv++ = x[i];
  std::int64_t* pf = f.mutable_data();
  for (const auto& s : mesh.simplices)
    for (int i = 0; i < n; ++i) *pf++ = s[static_cast<std::size_t>(i)];
  return py::make_tuple(v, f);
}

/// The mesh of (V, n) vertices and (F, n) faces; `what` names the source in errors ("faces[2, 1]:
/// vertex index 4 is not in 0..3"). The shapes must have been checked.
template <int n>
Mesh<n> mesh_from_arrays(const std::string& what, const InArray<double>& v,
                         const InArray<std::int64_t>& f) {
  Mesh<n> mesh;
  const auto nv = static_cast<std::size_t>(v.shape(0));
  const auto nf = static_cast<std::size_t>(f.shape(0));
  if (v.shape(0) > std::numeric_limits<std::uint32_t>::max()) {
    throw Error(what + ": vertices: more than 2^32 - 1");
  }
  mesh.vertices.resize(nv);
  const double* pv = v.data();
  for (std::size_t k = 0; k < nv; ++k)
    for (int i = 0; i < n; ++i) mesh.vertices[k][i] = *pv++;
  mesh.simplices.resize(nf);
  const std::int64_t* pf = f.data();
  for (std::size_t k = 0; k < nf; ++k) {
    for (int i = 0; i < n; ++i) {
      const std::int64_t x = *pf++;
      if (x < 0 || static_cast<std::size_t>(x) >= nv) {
        throw Error(what + ": faces[" + std::to_string(k) + ", " + std::to_string(i) +
                    "]: vertex index " + std::to_string(x) + " is not in 0.." +
                    std::to_string(static_cast<std::int64_t>(nv) - 1));
      }
      mesh.simplices[k][static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(x);
    }
  }
  return mesh;
}

/// `cedar.make` of a mesh file (.stl .obj .ply .3mf), as `cedar make MESH` (bind_mesh_import.cpp).
PyImage make_mesh_file(const std::string& path, double sigma, const std::string& kind,
                       std::optional<double> delta, std::optional<int> bits, double thicken,
                       const std::optional<std::vector<double>>& domain, int threads);
/// True when the path names a mesh file by its extension (any case), as `cedar make` decides.
bool is_mesh_path(const std::string& path);

void bind_mesh_import(py::module_& mod);
void bind_operations(py::module_& mod);
void bind_slices(py::module_& mod);
void bind_mesh_bound(py::module_& mod);  // bind_mesh_bound.cpp: the certificate (issue 14)

}  // namespace cedar::python
