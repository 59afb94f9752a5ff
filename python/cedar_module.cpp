// The Python module `cedar` (issue 10 part 4, docs/python.md): the library's pipeline — scenes,
// make, images as numpy arrays, files by extension, checks, meshes — with numpy arrays in and
// out. Every long call releases the GIL; every cedar::Error becomes cedar.Error (a RuntimeError)
// carrying the library's message. Array inputs are taken as
// py::array_t<T, c_style | forcecast>, so a strided or transposed array is copied in its logical
// order, never read as if it were contiguous (OpenVDB issue #1743).
//
// Axis order: cedar's cell (i, j, k) is values()[k, j, i] — numpy's C order with the shape
// reversed, as scikit-image and pyopenvdb hold volumes; points, origins and mesh vertices keep
// cedar's (x, y, z) order, as scene files do.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "cedar/claims.hpp"
#include "cedar/convert.hpp"
#include "cedar/dense.hpp"
#include "cedar/error.hpp"
#include "cedar/image.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/io/native.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/mesh_import.hpp"
#include "cedar/properties.hpp"
#include "cedar/scene.hpp"
#include "cedar/version.hpp"
#include "module.hpp"

namespace cedar::python {
namespace {

template <class S>
struct SceneDimension;
template <int n>
struct SceneDimension<Scene<n>> {
  static constexpr int value = n;
};

// ---- scenes ---------------------------------------------------------------------------------

const PyScene& scene_arg(const py::object& scene, std::optional<PyScene>& loaded) {
  if (py::isinstance<PyScene>(scene)) return scene.cast<const PyScene&>();
  if (py::isinstance<py::str>(scene)) {
    const std::string path = scene.cast<std::string>();
    {
      py::gil_scoped_release release;
      loaded = PyScene{load_scene(path), path};
    }
    return *loaded;
  }
  throw py::type_error("scene: expected a cedar.Scene or a scene file path (str)");
}

py::object scene_domain(const PyScene& s) {
  return std::visit(
      [](const auto& scene) -> py::object {
        if (!scene.domain) return py::none();
        return py::make_tuple(py::tuple(py::cast(std::vector<double>(scene.domain->lo.c.begin(),
                                                                     scene.domain->lo.c.end()))),
                              py::tuple(py::cast(std::vector<double>(scene.domain->hi.c.begin(),
                                                                     scene.domain->hi.c.end()))));
      },
      s.scene);
}

// ---- make -----------------------------------------------------------------------------------

PyImage make_py(const py::object& scene_obj, std::optional<double> res, std::optional<double> sigma,
                const std::string& kind, std::optional<double> delta, std::optional<int> bits,
                std::optional<double> thicken, std::optional<std::vector<double>> domain,
                int threads) {
  const bool mesh =
      py::isinstance<py::str>(scene_obj) && is_mesh_path(scene_obj.cast<std::string>());
  if (res.has_value() == sigma.has_value()) {
    throw Error("make: give exactly one of res (cells per unit) and sigma (cell size)");
  }
  const double cell = sigma ? *sigma : 1.0 / *res;
  if (!(std::isfinite(cell) && cell > 0)) {
    throw Error(std::string("make: ") + (sigma ? "sigma" : "res") + ": must be finite and > 0");
  }
  if (kind != "cdr" && kind != "tir" && kind != "bir") {
    throw Error("make: kind: must be \"cdr\", \"tir\" or \"bir\", got \"" + kind + "\"");
  }
  if (kind != "cdr" && (delta || bits))
    throw Error("make: delta and bits apply to kind=\"cdr\" only");
  if (delta && !(std::isfinite(*delta) && *delta > 0)) {
    throw Error("make: delta: must be finite and > 0");
  }
  if (mesh) {
    return make_mesh_file(scene_obj.cast<std::string>(), cell, kind, delta, bits,
                          thicken.value_or(0.0), domain, threads);
  }
  if (thicken || domain) {
    throw Error("make: thicken and domain apply to mesh inputs only (.stl .obj .ply .3mf)");
  }
  std::optional<PyScene> loaded;
  const PyScene& s = scene_arg(scene_obj, loaded);
  // As `cedar make`: δ = 2σ unless given; TIR and BIR are framed as for δ = 2σ.
  const double clip = delta ? *delta : 2 * cell;
  ConvertOptions options;
  options.exec.threads = threads;
  py::gil_scoped_release release;
  return std::visit(
      [&](const auto& scene) -> PyImage {
        constexpr int n = SceneDimension<std::decay_t<decltype(scene)>>::value;
        const Frame<n> frame = frame_for<n>(scene, cell, clip);
        if (kind == "cdr") {
          const Quant q = Quant::from_delta(clip, bits.value_or(8));
          return {to_cdr<n>(scene.shape, frame, q, options), ""};
        }
        if (kind == "tir") return {to_tir<n>(scene.shape, frame, options), ""};
        return {to_bir<n>(scene.shape, frame, options), ""};
      },
      s.scene);
}

// ---- images ---------------------------------------------------------------------------------

py::tuple image_shape(const PyImage& im) {
  return visit_image(im, [](const auto& image) {
    constexpr int n = dim_of<std::decay_t<decltype(image)>>;
    py::tuple t(n);
    for (int i = 0; i < n; ++i) t[static_cast<std::size_t>(n - 1 - i)] = image.frame.size[i];
    return t;
  });
}

py::tuple image_origin(const PyImage& im) {
  return visit_image(im, [](const auto& image) {
    constexpr int n = dim_of<std::decay_t<decltype(image)>>;
    py::tuple t(n);
    for (int i = 0; i < n; ++i) t[static_cast<std::size_t>(i)] = image.frame.origin[i];
    return t;
  });
}

template <class Image>
const Quant* quant_of(const Image& image) {
  if constexpr (Image::kind == ImageKind::cdr) {
    return &image.quant;
  } else {
    (void)image;
    return nullptr;
  }
}

const Quant* image_quant(const PyImage& im) {
  return visit_image(im, [](const auto& image) { return quant_of(image); });
}

std::vector<py::ssize_t> numpy_shape_of(const PyImage& im) {
  return visit_image(im, [](const auto& image) {
    constexpr int n = dim_of<std::decay_t<decltype(image)>>;
    std::vector<py::ssize_t> shape(n);
    for (int i = 0; i < n; ++i) shape[static_cast<std::size_t>(n - 1 - i)] = image.frame.size[i];
    return shape;
  });
}

py::array_t<std::int32_t> image_values(const PyImage& im, int threads) {
  py::array_t<std::int32_t> out(numpy_shape_of(im));
  const std::span<std::int32_t> s(out.mutable_data(), static_cast<std::size_t>(out.size()));
  Exec exec;
  exec.threads = threads;
  py::gil_scoped_release release;
  visit_image(im, [&](const auto& image) {
    constexpr int n = dim_of<std::decay_t<decltype(image)>>;
    dense_values<n>(image, s, exec);
  });
  return out;
}

py::array_t<double> image_distances(const PyImage& im, int threads) {
  const Quant* q = image_quant(im);
  if (!q) {
    throw Error(std::string("distances: the image is a ") + image_kind_name(kind_of(im.image)) +
                "; only a cdr's values are distances");
  }
  py::array_t<std::int32_t> values = image_values(im, threads);
  py::array_t<double> out(numpy_shape_of(im));
  const std::int32_t* u = values.data();
  double* d = out.mutable_data();
  const auto count = static_cast<std::size_t>(out.size());
  const Quant quant = *q;
  py::gil_scoped_release release;
  // sign(u)·rad(u) with rad rounded down (Quant::rad's lower bound): a certified lower bound of
  // the distance's magnitude at the centre; 0 where u = 0 (no claim).
  std::vector<double> table;
  if (quant.m <= (1 << 20)) {
    table.resize(static_cast<std::size_t>(quant.m) + 1);
    for (std::int32_t v = 0; v <= quant.m; ++v)
      table[static_cast<std::size_t>(v)] = quant.rad(v).lo;
  }
  for (std::size_t k = 0; k < count; ++k) {
    const std::int32_t v = u[k];
    const std::int32_t a = v < 0 ? -v : v;
    const double r = table.empty() ? quant.rad(a).lo : table[static_cast<std::size_t>(a)];
    d[k] = v < 0 ? -r : r;
  }
  return out;
}

ImageKind kind_from(const std::string& kind) {
  if (kind == "bir") return ImageKind::bir;
  if (kind == "tir") return ImageKind::tir;
  if (kind == "cdr") return ImageKind::cdr;
  throw Error("from_values: kind: must be \"cdr\", \"tir\" or \"bir\", got \"" + kind + "\"");
}

/// The values of any integer array as int32, in C order (copied when strided or of another
/// integer type); floating-point arrays are refused rather than truncated.
InArray<std::int32_t> int32_values(const py::array& values) {
  const char k = values.dtype().kind();
  if (k != 'i' && k != 'u' && k != 'b') {
    throw Error("from_values: values: must be an integer array, got dtype " +
                py::str(values.dtype()).cast<std::string>());
  }
  if (values.dtype().itemsize() > 4 || (k == 'u' && values.dtype().itemsize() == 4)) {
    // Wider integers: refuse what int32 cannot hold instead of letting the cast wrap it.
    const auto wide = InArray<std::int64_t>::ensure(values);
    if (!wide) throw py::error_already_set();
    const std::int64_t* p = wide.data();
    for (py::ssize_t i = 0; i < wide.size(); ++i) {
      if (p[i] < std::numeric_limits<std::int32_t>::min() ||
          p[i] > std::numeric_limits<std::int32_t>::max()) {
        throw Error("from_values: values: flat element " + std::to_string(i) + " holds " +
                    std::to_string(p[i]) + ", outside every image's range");
      }
    }
  }
  auto out = InArray<std::int32_t>::ensure(values);
  if (!out) throw py::error_already_set();
  return out;
}

PyImage from_values(const py::array& values_in, const PyImage* like,  // None: nullptr, no copy
                    std::optional<std::string> kind, std::optional<double> sigma,
                    std::optional<std::vector<double>> origin, std::optional<double> gamma,
                    std::optional<std::int64_t> m, std::optional<std::int64_t> surround,
                    std::optional<int> bits, int threads) {
  const InArray<std::int32_t> values = int32_values(values_in);
  const int n = static_cast<int>(values.ndim());
  if (n < 1 || n > 4) {
    throw Error("from_values: values: must have 1 to 4 dimensions, got " + std::to_string(n));
  }
  if (like && dimension(like->image) != n) {
    throw Error("from_values: values: " + std::to_string(n) + "-D, but like is " +
                std::to_string(dimension(like->image)) + "-D");
  }
  const ImageKind k = kind ? kind_from(*kind) : like ? kind_of(like->image) : ImageKind::cdr;
  if (!kind && !like) throw Error("from_values: give like=image, or kind=, sigma=, ... ");
  const Quant* like_q = like ? image_quant(*like) : nullptr;
  std::optional<Quant> quant;
  if (k == ImageKind::cdr) {
    if (gamma || m || bits || !like_q) {
      const double g = gamma ? *gamma : like_q ? like_q->gamma : 0.0;
      const std::int64_t mm = m ? *m : like_q ? like_q->m : 0;
      if (!gamma && !like_q) throw Error("from_values: gamma: a cdr needs gamma");
      if (!m && !like_q) throw Error("from_values: m: a cdr needs m");
      const int b = bits ? *bits : (like_q && !m) ? like_q->bits : Quant::bits_for(mm);
      quant = Quant::make(g, mm, b);
    } else {
      quant = *like_q;
    }
  } else if (gamma || m || bits) {
    throw Error(std::string("from_values: gamma, m and bits apply to a cdr, not a ") +
                image_kind_name(k));
  }
  const double s = sigma  ? *sigma
                   : like ? visit_image(*like, [](const auto& i) { return i.frame.sigma; })
                          : 0.0;
  if (!sigma && !like) throw Error("from_values: sigma: required without like=");
  std::vector<double> o;
  if (origin) {
    o = *origin;
  } else if (like) {
    const py::tuple t = image_origin(*like);
    for (const auto& x : t) o.push_back(x.cast<double>());
  } else {
    o.assign(static_cast<std::size_t>(n), 0.0);
  }
  if (static_cast<int>(o.size()) != n) {
    throw Error("from_values: origin: " + std::to_string(o.size()) + " coordinates for " +
                std::to_string(n) + "-D values");
  }
  std::int64_t v;
  if (surround) {
    v = *surround;
  } else if (like && kind_of(like->image) == k && (!quant || !like_q || quant->m == like_q->m)) {
    v = visit_image(*like, [](const auto& i) { return static_cast<std::int64_t>(i.surround); });
  } else {
    throw Error("from_values: surround: required (like= has another kind or m)");
  }
  if (v < std::numeric_limits<std::int32_t>::min() ||
      v > std::numeric_limits<std::int32_t>::max()) {
    throw Error("from_values: surround: " + std::to_string(v) + " is out of range");
  }
  const std::span<const std::int32_t> flat(values.data(), static_cast<std::size_t>(values.size()));
  std::vector<std::int64_t> size(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) size[static_cast<std::size_t>(i)] = values.shape(n - 1 - i);
  Exec exec;
  exec.threads = threads;
  py::gil_scoped_release release;
  const auto build = [&](auto dim) -> PyImage {
    constexpr int d = decltype(dim)::value;
    Vec<d> org;
    Index<d> sz;
    for (int i = 0; i < d; ++i) {
      org[i] = o[static_cast<std::size_t>(i)];
      sz[i] = size[static_cast<std::size_t>(i)];
    }
    const Frame<d> frame = Frame<d>::make(s, org, sz);
    return {image_from_dense<d>(k, frame, static_cast<std::int32_t>(v), quant, flat, "from_values",
                                exec),
            ""};
  };
  switch (n) {
    case 1:
      return build(std::integral_constant<int, 1>{});
    case 2:
      return build(std::integral_constant<int, 2>{});
    case 3:
      return build(std::integral_constant<int, 3>{});
    default:
      return build(std::integral_constant<int, 4>{});
  }
}

py::array_t<double> image_claims_at(const PyImage& im, const InArray<double>& points, int threads) {
  const int n = dimension(im.image);
  if (!image_quant(im)) {
    throw Error(std::string("claims_at: the image is a ") + image_kind_name(kind_of(im.image)) +
                "; claims_at reads a cdr's balls");
  }
  if (points.ndim() != 2 || points.shape(1) != n) {
    std::string got = "(";
    for (py::ssize_t i = 0; i < points.ndim(); ++i)
      got += (i ? ", " : "") + std::to_string(points.shape(i));
    throw Error("claims_at: points: must have shape (N, " + std::to_string(n) + "), got " + got +
                (points.ndim() == 1 ? ",)" : ")"));
  }
  const auto count = static_cast<std::size_t>(points.shape(0));
  py::array_t<double> out(static_cast<py::ssize_t>(count));
  double* dst = out.mutable_data();
  const double* src = points.data();
  ClaimsOptions options;
  options.exec.threads = threads;
  py::gil_scoped_release release;
  visit_image(im, [&](const auto& image) {
    using I = std::decay_t<decltype(image)>;
    if constexpr (I::kind == ImageKind::cdr) {
      constexpr int d = dim_of<I>;
      std::vector<Vec<d>> p(count);
      for (std::size_t k = 0; k < count; ++k)
        for (int i = 0; i < d; ++i) p[k][i] = src[k * d + static_cast<std::size_t>(i)];
      const std::vector<double> r = claims_at<d>(image, p, options);
      std::copy(r.begin(), r.end(), dst);
    }
  });
  return out;
}

void image_write(const PyImage& im, const std::string& path, const std::string& values,
                 bool compress, int format_version, int threads) {
  ImageWriteOptions options;
  options.native_version = format_version;
  options.threads = threads;
  if (values == "distance") {
    options.values = VolumeValues::distance;
  } else if (values != "integers") {
    throw Error(path + ": values: must be \"integers\" or \"distance\", got \"" + values + "\"");
  }
  options.compress = compress;
  py::gil_scoped_release release;
  write_image(path, im.image, options);
}

py::tuple read_region_py(const std::string& path, std::vector<std::int64_t> lo,
                         std::vector<std::int64_t> hi, int threads) {
  Exec exec;
  exec.threads = threads;
  RegionRead r;
  {
    py::gil_scoped_release release;
    r = read_region(path, CellBox{std::move(lo), std::move(hi)}, exec);
  }
  py::dict cost;
  cost["bytes_read"] = r.bytes_read;
  cost["file_bytes"] = r.file_bytes;
  cost["chunks_read"] = r.chunks_read;
  return py::make_tuple(PyImage{std::move(r.image), path}, cost);
}

PyImage read_py(const std::string& path, std::optional<double> delta, std::optional<int> bits,
                std::optional<double> tolerance, std::optional<std::string> grid) {
  ImageReadOptions options;
  if (delta) options.delta = *delta;
  if (bits) options.bits = *bits;
  if (tolerance) options.tolerance = *tolerance;
  if (grid) options.grid = *grid;
  py::gil_scoped_release release;
  return {read_image(path, options), path};
}

py::object image_stats(const PyImage& im) {
  if (im.stats.empty()) return py::none();
  py::dict d;
  for (const auto& [key, value] : im.stats) {
    d[py::str(key)] = std::visit([](const auto& x) { return py::cast(x); }, value);
  }
  return d;
}

std::string image_repr(const PyImage& im) {
  return visit_image(im, [&](const auto& image) {
    using I = std::decay_t<decltype(image)>;
    constexpr int n = dim_of<I>;
    std::string s = std::string("<cedar.Image ") + image_kind_name(I::kind) +
                    " n=" + std::to_string(n) + " shape=(";
    for (int i = n - 1; i >= 0; --i) {
      s += std::to_string(image.frame.size[i]) + (i ? ", " : "");
    }
    s += n == 1 ? ",)" : ")";
    char buf[64];
    std::snprintf(buf, sizeof buf, " sigma=%g", image.frame.sigma);
    s += buf;
    if (const Quant* q = quant_of(image)) {
      std::snprintf(buf, sizeof buf, " gamma=%g m=%d", q->gamma, static_cast<int>(q->m));
      s += buf;
    }
    return s + " surround=" + std::to_string(image.surround) + ">";
  });
}

// ---- check (the dict of `cedar check --json`, docs/cli.md) ------------------------------------

py::dict report_dict(const PropertyReport& r, bool lost_steps, bool slack) {
  py::dict d;
  d["checked"] = r.checked;
  d["violated"] = r.violated;
  d["undecided"] = r.undecided;
  py::list worst;
  for (const CellReport& c : r.worst) {
    py::dict w;
    w["index"] = c.index;
    w["centre"] = c.centre;
    w["value"] = c.value;
    w["slack"] = c.slack;
    w["what"] = c.what;
    worst.append(w);
  }
  d["worst"] = worst;
  if (!r.note.empty()) d["note"] = r.note;
  if (lost_steps) {
    py::dict h;
    for (const auto& [k, v] : r.lost_steps) h[py::str(std::to_string(k))] = v;
    d["lost_steps"] = h;
  }
  if (slack) {
    d["improvable"] = r.improvable;
    d["mean_slack"] = r.mean_slack;
  }
  return d;
}

py::dict check_py(const PyImage& im, const py::object& shape, std::optional<double> thicken,
                  int threads) {
  // A mesh file (issue 13): correctness and tightness, as `cedar check FILE --shape MESH
  // [--thicken T]`.
  const bool mesh_shape = py::isinstance<py::str>(shape) && is_mesh_path(shape.cast<std::string>());
  if (thicken && !mesh_shape) throw Error("check: thicken applies to a mesh shape only");
  if (thicken && !(std::isfinite(*thicken) && *thicken >= 0)) {
    throw Error("check: thicken: must be finite and >= 0");
  }
  const std::string mesh_path = mesh_shape ? shape.cast<std::string>() : std::string();
  std::optional<PyScene> loaded;
  const PyScene* scene = shape.is_none() || mesh_shape ? nullptr : &scene_arg(shape, loaded);
  struct Reports {
    PropertyReport consistent, maximal, correct, tight;
  } r;
  CheckOptions options;
  options.exec.threads = threads;
  {
    py::gil_scoped_release release;
    visit_image(im, [&](const auto& image) {
      using I = std::decay_t<decltype(image)>;
      constexpr int n = dim_of<I>;
      if constexpr (I::kind == ImageKind::cdr) {
        r.consistent = check_consistent<n>(image, options);
        r.maximal = check_maximal<n>(image, options);
        if (scene) {
          const Scene<n>* s = std::get_if<Scene<n>>(&scene->scene);
          if (!s) {
            throw Error(scene->source + ": dimension: the scene is " +
                        std::to_string(dimension(scene->scene)) + "-D, the image " +
                        std::to_string(n) + "-D");
          }
          r.correct = check_correct<n>(image, s->shape, options);
          r.tight = check_tight<n>(image, s->shape, options);
        }
        if (mesh_shape) {
          if constexpr (n == 3) {
            const Mesh<3> mesh = read_mesh<3>(mesh_path);
            const MeshSolid solid{thicken.value_or(0.0)};
            r.correct = cedar::check_correct(image, mesh, solid, options);
            r.tight = cedar::check_tight(image, mesh, solid, options);
          } else {
            throw Error(mesh_path + ": a mesh is 3-D, the image " + std::to_string(n) + "-D");
          }
        }
      } else {
        throw Error((im.path.empty() ? std::string("check") : im.path) + ": holds a " +
                    image_kind_name(I::kind) +
                    "; check checks CDRs (convert it first: cedar convert FILE --to cdr -o ...)");
      }
    });
  }
  py::dict out;
  out["file"] = im.path.empty() ? py::object(py::none()) : py::object(py::str(im.path));
  out["consistent"] = report_dict(r.consistent, false, false);
  out["maximal"] = report_dict(r.maximal, false, true);
  if (scene || mesh_shape) out["correct"] = report_dict(r.correct, false, false);
  if (scene || mesh_shape) out["tight"] = report_dict(r.tight, true, false);
  return out;
}

// ---- meshes ---------------------------------------------------------------------------------

py::tuple to_mesh_py(const PyImage& im, int threads, bool allow_thin_band, std::uint64_t seed,
                     bool adaptive, double max_error) {
  MeshOptions options;
  options.exec.threads = threads;
  options.allow_thin_band = allow_thin_band;
  options.seed = seed;
  options.adaptive = adaptive;  // issue 14: 3-D CDRs only (checked below)
  options.max_error = max_error;
  return visit_image(im, [&](const auto& image) -> py::tuple {
    using I = std::decay_t<decltype(image)>;
    constexpr int n = dim_of<I>;
    if constexpr (n == 1) {
      throw Error("to_mesh: the image is 1-D; meshes are 2-D to 4-D");
    } else {
      if (adaptive && (n != 3 || I::kind != ImageKind::cdr)) {
        throw Error("to_mesh: adaptive=True needs a 3-D CDR");
      }
      Mesh<n> mesh;
      {
        py::gil_scoped_release release;
        mesh = to_mesh<n>(image, options);
      }
      return mesh_arrays<n>(mesh);
    }
  });
}

template <int n>
void write_mesh_n(const std::string& path, const InArray<double>& v,
                  const InArray<std::int64_t>& f) {
  const Mesh<n> mesh = mesh_from_arrays<n>(path, v, f);
  py::gil_scoped_release release;
  write_mesh<n>(path, mesh);
}

void write_mesh_py(const std::string& path, const InArray<double>& v,
                   const InArray<std::int64_t>& f) {
  if (v.ndim() != 2 || v.shape(1) < 2 || v.shape(1) > 3) {
    throw Error(path +
                ": vertices: must have shape (V, n) with n = 2 or 3 (mesh files are 2-D "
                "or 3-D)");
  }
  const auto n = static_cast<int>(v.shape(1));
  if (f.ndim() != 2 || f.shape(1) != n) {
    throw Error(path + ": faces: must have shape (F, " + std::to_string(n) + ") for " +
                std::to_string(n) + "-D vertices");
  }
  if (v.shape(0) > std::numeric_limits<std::uint32_t>::max()) {
    throw Error(path + ": vertices: more than 2^32 - 1");
  }
  if (n == 2) return write_mesh_n<2>(path, v, f);
  return write_mesh_n<3>(path, v, f);
}

}  // namespace
}  // namespace cedar::python

#ifdef CEDAR_MODULE_PLUGIN_DIR
namespace cedar::io_detail {
void add_plugin_directory(const char* dir);  // src/io/plugin_loader.hpp
}

namespace cedar::python {
namespace {
/// Adds <this module's directory>/CEDAR_MODULE_PLUGIN_DIR (the build tree's lib/cedar) to the
/// plugin search: the loader's own "next to the binary" rule is made for bin/ → lib/cedar, and
/// the compiled-in build path is wrong once the build tree is moved.
void add_module_plugin_directory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&add_module_plugin_directory), &info) == 0 ||
      info.dli_fname == nullptr || info.dli_fname[0] == '\0')
    return;
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::canonical(info.dli_fname, ec);
  if (ec) return;
  io_detail::add_plugin_directory((self.parent_path() / CEDAR_MODULE_PLUGIN_DIR).c_str());
}
}  // namespace
}  // namespace cedar::python
#endif

PYBIND11_MODULE(_cedar, mod) {
  using namespace cedar;
  using namespace cedar::python;
  using py::arg;
#ifdef CEDAR_MODULE_PLUGIN_DIR
  add_module_plugin_directory();
#endif
  mod.doc() = "cedar: certified clipped signed distance images of shapes (docs/python.md)";
  mod.attr("__version__") = version_string;
  py::register_exception<Error>(mod, "Error", PyExc_RuntimeError);

  py::class_<PyScene>(mod, "Scene", "A parsed scene file (docs/scene.md)")
      .def_property_readonly("n", [](const PyScene& s) { return dimension(s.scene); })
      .def_property_readonly("source", [](const PyScene& s) { return s.source; })
      .def_property_readonly("description",
                             [](const PyScene& s) {
                               return std::visit([](const auto& x) { return x.description; },
                                                 s.scene);
                             })
      .def_property_readonly("domain", &scene_domain,
                             "((min x, y, z), (max x, y, z)) when the scene gives one, else None")
      .def("__repr__", [](const PyScene& s) {
        return "<cedar.Scene n=" + std::to_string(dimension(s.scene)) + " source=" + s.source + ">";
      });

  mod.def(
      "load_scene",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return PyScene{load_scene(path), path};
      },
      arg("path"), "Reads and parses a scene file.");
  mod.def(
      "scene_from_json",
      [](const std::string& text, const std::string& source) {
        py::gil_scoped_release release;
        return PyScene{parse_scene(text, source), source};
      },
      arg("text"), arg("source") = "<string>",
      "Parses a scene from JSON text; `source` names it in error messages.");

  py::class_<PyImage>(mod, "Image", "A BIR, TIR or CDR of dimension 1 to 4")
      .def_property_readonly("kind",
                             [](const PyImage& im) { return image_kind_name(kind_of(im.image)); })
      .def_property_readonly("n", [](const PyImage& im) { return dimension(im.image); })
      .def_property_readonly("shape", &image_shape, "cells per axis, numpy order: (z, y, x)")
      .def_property_readonly("sigma",
                             [](const PyImage& im) {
                               return visit_image(im, [](const auto& i) { return i.frame.sigma; });
                             })
      .def_property_readonly("origin", &image_origin, "world corner of cell 0, (x, y, z)")
      .def_property_readonly("gamma",
                             [](const PyImage& im) -> py::object {
                               const Quant* q = image_quant(im);
                               return q ? py::object(py::float_(q->gamma)) : py::object(py::none());
                             })
      .def_property_readonly("m",
                             [](const PyImage& im) -> py::object {
                               const Quant* q = image_quant(im);
                               return q ? py::object(py::int_(q->m)) : py::object(py::none());
                             })
      .def_property_readonly("bits",
                             [](const PyImage& im) -> py::object {
                               const Quant* q = image_quant(im);
                               return q ? py::object(py::int_(q->bits)) : py::object(py::none());
                             })
      .def_property_readonly("delta",
                             [](const PyImage& im) -> py::object {
                               const Quant* q = image_quant(im);
                               return q ? py::object(py::float_(q->delta()))
                                        : py::object(py::none());
                             })
      .def_property_readonly("surround",
                             [](const PyImage& im) {
                               return visit_image(im, [](const auto& i) { return i.surround; });
                             })
      .def_property_readonly("path",
                             [](const PyImage& im) -> py::object {
                               return im.path.empty() ? py::object(py::none())
                                                      : py::object(py::str(im.path));
                             })
      .def(
          "values", &image_values, arg("threads") = 0,
          "The cell values as an int32 array of shape `shape`: values()[k, j, i] is cell (i, j, k)")
      .def("distances", &image_distances, arg("threads") = 0,
           "CDR: sign(u)·γ(|u| − ½) per cell as float64, rounded down in magnitude; 0 where u = 0")
      .def("claims_at", &image_claims_at, arg("points"), arg("threads") = 0,
           "CDR: the certified signed lower bound of the distance at each of the (N, n) world "
           "points (x, y, z) under the union-of-balls reading (SPEC §3.2)")
      .def("write", &image_write, arg("path"), py::kw_only(), arg("values") = "integers",
           arg("compress") = false, arg("format_version") = 0, arg("threads") = 0,
           "Writes the image by extension (.cedar .nrrd .mha .mhd .vdb); format_version: .cedar "
           "version 1 or 2 (0: the default, 2)")
      .def_static("from_values", &from_values, arg("values"), py::kw_only(),
                  arg("like") = py::none(), arg("kind") = py::none(), arg("sigma") = py::none(),
                  arg("origin") = py::none(), arg("gamma") = py::none(), arg("m") = py::none(),
                  arg("surround") = py::none(), arg("bits") = py::none(), arg("threads") = 0,
                  "An image from an integer array of shape (z, y, x), with the parameters of "
                  "`like` or the ones given")
      .def_property_readonly("stats", &image_stats,
                             "what the operation that made the image reported (the keys of the "
                             "CLI's --json), or None")
      .def("__repr__", &image_repr);

  mod.def("make", &make_py, arg("scene"), py::kw_only(), arg("res") = py::none(),
          arg("sigma") = py::none(), arg("kind") = "cdr", arg("delta") = py::none(),
          arg("bits") = py::none(), arg("thicken") = py::none(), arg("domain") = py::none(),
          arg("threads") = 0,
          "Rasterises a scene (cedar.Scene or a path) or a mesh file (.stl .obj .ply .3mf) as "
          "`cedar make` does");
  mod.def("read", &read_py, arg("path"), py::kw_only(), arg("delta") = py::none(),
          arg("bits") = py::none(), arg("tolerance") = py::none(), arg("grid") = py::none(),
          "Reads an image file by extension; the options say how a foreign volume is imported");
  mod.def("read_region", &read_region_py, arg("path"), arg("lo"), arg("hi"), py::kw_only(),
          arg("threads") = 0,
          "The cells lo <= p < hi (cell indices (x, y, z), n each; beyond the domain: the "
          "surround) of a .cedar file, reading only the chunks they touch (format version 2): "
          "(Image, {bytes_read, file_bytes, chunks_read})");
  mod.def("check", &check_py, arg("image"), arg("shape") = py::none(), py::kw_only(),
          arg("thicken") = py::none(), arg("threads") = 0,
          "The report of `cedar check --json` as a dict; shape: a scene, its path, or a mesh "
          "file (correctness and tightness; thicken: the mesh's thickening)");
  mod.def("to_mesh", &to_mesh_py, arg("image"), py::kw_only(), arg("threads") = 0,
          arg("allow_thin_band") = false, arg("seed") = 0, arg("adaptive") = false,
          arg("max_error") = 0.0,
          "The boundary mesh: (vertices (V, n) float64 in (x, y, z) order, faces (F, n) int64); "
          "adaptive=True (3-D CDR): the certified adaptive mesh within max_error (0: default)");
  mod.def("write_mesh", &write_mesh_py, arg("path"), arg("vertices"), arg("faces"),
          "Writes a mesh by extension (.stl .ply .obj .3mf, .svg in 2-D)");
#if CEDAR_HAVE_LIB3MF
  mod.attr("have_lib3mf") = true;
#else
  mod.attr("have_lib3mf") = false;
#endif

  bind_mesh_import(mod);
  bind_operations(mod);
  bind_slices(mod);
  bind_mesh_bound(mod);
}
