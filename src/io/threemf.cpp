// 3MF (issue 13, docs/mesh_import.md "Input"): triangle meshes in the 3D Manufacturing Format,
// through lib3mf 1.8 (Debian's lib3mf-dev, the library's v1 C interface). Built only when CMake
// finds lib3mf (CEDAR_HAVE_LIB3MF, as OpenVDB is optional).
//
// Reading: every build item, its object (a mesh, or components — nested up to kMaxDepth, each
// component's transform applied before its parent's), the item's transform applied; a transform
// with a negative determinant (a mirrored item) reverses its triangles so that they stay outward;
// coordinates converted from the model's unit to millimetres. The items are concatenated into one
// mesh: the non-zero rule makes its solid the union of the items' solids (docs/mesh_import.md).
// Writing: one mesh object in millimetres, one build item without transform; lib3mf writes the
// archive into memory and core/atomic_file.hpp puts it in place; fixed UUIDs make the bytes
// deterministic.
// lib3mf's v1 interface is C on plain data (opaque handles, C structs), so lib3MF.so is its own
// plugin: libcedar does not link it but dlopens it (plugin_loader.hpp) on the first .3mf and takes
// the functions below from it, so that programs that never touch a .3mf do not pay its loading
// (libzip, libcrypto, ~7 000 relocations, ~4 ms; docs/decisions.md "OpenVDB as a plugin").

#include <array>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "cedar/io/mesh_io.hpp"
#include "core/atomic_file.hpp"
#include "io/plugin_loader.hpp"
#include "mesh_common.hpp"

#include <Model/COM/NMR_DLLInterfaces.h>

#ifndef CEDAR_LIB3MF_SONAME
#error "CEDAR_LIB3MF_SONAME (lib3MF.so.1) comes from src/CMakeLists.txt"
#endif

namespace cedar {
namespace {

// The lib3mf functions cedar calls, taken from the library when it is first needed.
#define CEDAR_LIB3MF_FUNCTIONS(X)       \
  X(builditem_getobjectresource)        \
  X(builditem_getobjecttransform)       \
  X(builditem_hasobjecttransform)       \
  X(builditem_setuuidutf8)              \
  X(builditemiterator_getcurrent)       \
  X(builditemiterator_movenext)         \
  X(component_getobjectresource)        \
  X(component_gettransform)             \
  X(component_hastransform)             \
  X(componentsobject_getcomponent)      \
  X(componentsobject_getcomponentcount) \
  X(createmodel)                        \
  X(getlasterror)                       \
  X(meshobject_gettrianglecount)        \
  X(meshobject_gettriangleindices)      \
  X(meshobject_getvertexcount)          \
  X(meshobject_getvertices)             \
  X(meshobject_setgeometry)             \
  X(model_addbuilditem)                 \
  X(model_addmeshobject)                \
  X(model_getbuilditems)                \
  X(model_getunit)                      \
  X(model_queryreader)                  \
  X(model_querywriter)                  \
  X(model_setbuilduuidutf8)             \
  X(model_setunit)                      \
  X(object_iscomponentsobject)          \
  X(object_ismeshobject)                \
  X(object_setuuidutf8)                 \
  X(reader_readfrombuffer)              \
  X(release)                            \
  X(writer_getstreamsize)               \
  X(writer_writetobuffer)

struct Lib3mf {
#define CEDAR_LIB3MF_MEMBER(f) decltype(&NMR::lib3mf_##f) f = nullptr;
  CEDAR_LIB3MF_FUNCTIONS(CEDAR_LIB3MF_MEMBER)
#undef CEDAR_LIB3MF_MEMBER
};

/// lib3mf, loaded on first use; cedar::Error "<source>: .3mf files need lib3mf: cannot load …".
const Lib3mf& lib3mf(const std::string& source) {
  static std::mutex mutex;
  static Lib3mf table;
  static bool loaded = false;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!loaded) {
    Lib3mf t;
#define CEDAR_LIB3MF_LOAD(f)                                       \
  t.f = reinterpret_cast<decltype(t.f)>(io_detail::library_symbol( \
      CEDAR_LIB3MF_SONAME, "lib3mf_" #f, source, ".3mf files need lib3mf"));
    CEDAR_LIB3MF_FUNCTIONS(CEDAR_LIB3MF_LOAD)
#undef CEDAR_LIB3MF_LOAD
    table = t;
    loaded = true;
  }
  return table;
}

constexpr int kMaxDepth = 32;

// A lib3mf v1 handle (PLib3MFBase*, the type its functions take).
using Obj = NMR::PLib3MFBase*;

// Owns one lib3mf object.
class Handle {
 public:
  Handle() = default;
  ~Handle() {
    if (p_) lib3mf("").release(p_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Obj* out() noexcept { return &p_; }
  Obj get() const noexcept { return p_; }

 private:
  Obj p_ = nullptr;
};

[[noreturn]] void fail(const std::string& source, const std::string& what, Obj instance) {
  std::string detail;
  if (instance) {
    DWORD code = 0;
    LPCSTR message = nullptr;
    if (lib3mf(source).getlasterror(instance, &code, &message) == LIB3MF_OK && message && *message)
      detail = std::string(": ") + message;
    else if (code != 0)
      detail = ": lib3mf error " + std::to_string(code);
  }
  throw Error(source + ": " + what + detail);
}

void check(HRESULT r, const std::string& source, const char* what, Obj instance) {
  if (r != LIB3MF_OK) fail(source, what, instance);
}

// An affine map x ↦ A x + t (3MF's matrices act on row vectors: x' = x·M, M's last row t).
struct Affine {
  std::array<std::array<double, 3>, 3> a{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::array<double, 3> t{0, 0, 0};
  static Affine of(const NMR::MODELTRANSFORM& m) {
    Affine f;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) f.a[i][j] = m.m_fFields[i][j];
      f.t[i] = m.m_fFields[i][3];
    }
    return f;
  }
  // this ∘ inner (inner applied first).
  Affine after(const Affine& inner) const {
    Affine r;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        r.a[i][j] = 0;
        for (int k = 0; k < 3; ++k) r.a[i][j] += a[i][k] * inner.a[k][j];
      }
      r.t[i] = t[i];
      for (int k = 0; k < 3; ++k) r.t[i] += a[i][k] * inner.t[k];
    }
    return r;
  }
  double determinant() const {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  }
  Vec<3> apply(const Vec<3>& x) const {
    Vec<3> y;
    for (int i = 0; i < 3; ++i) y[i] = a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2] + t[i];
    return y;
  }
};

class Reader3mf {
 public:
  Reader3mf(std::string source, double scale) : source_(std::move(source)), scale_(scale) {}

  void add_object(Obj object, const Affine& f, int depth, Mesh<3>& out) {
    if (depth > kMaxDepth)
      throw Error(source_ + ": components nested deeper than " + std::to_string(kMaxDepth) +
                  " levels (a cycle?)");
    BOOL is_mesh = false, is_components = false;
    check(lib3mf(source_).object_ismeshobject(object, &is_mesh), source_, "object", object);
    check(lib3mf(source_).object_iscomponentsobject(object, &is_components), source_, "object",
          object);
    if (is_mesh) return add_mesh(object, f, out);
    if (!is_components)
      throw Error(source_ +
                  ": a build item refers to an object that is neither "
                  "a mesh nor components");
    DWORD count = 0;
    check(lib3mf(source_).componentsobject_getcomponentcount(object, &count), source_, "components",
          object);
    for (DWORD k = 0; k < count; ++k) {
      Handle component, child;
      check(lib3mf(source_).componentsobject_getcomponent(object, k, component.out()), source_,
            "component", object);
      if (lib3mf(source_).component_getobjectresource(component.get(), child.out()) != LIB3MF_OK ||
          !child.get())
        fail(source_, "component " + std::to_string(k) + ": missing object reference",
             component.get());
      NMR::MODELTRANSFORM m;
      BOOL has = false;
      Affine g;
      check(lib3mf(source_).component_hastransform(component.get(), &has), source_, "component",
            component.get());
      if (has) {
        check(lib3mf(source_).component_gettransform(component.get(), &m), source_, "component",
              component.get());
        g = Affine::of(m);
      }
      add_object(child.get(), f.after(g), depth + 1, out);
    }
  }

 private:
  void add_mesh(Obj object, const Affine& f, Mesh<3>& out) {
    DWORD nv = 0, nt = 0;
    check(lib3mf(source_).meshobject_getvertexcount(object, &nv), source_, "mesh", object);
    check(lib3mf(source_).meshobject_gettrianglecount(object, &nt), source_, "mesh", object);
    const auto total_v = static_cast<std::int64_t>(out.vertices.size()) + nv;
    const auto total_t = static_cast<std::int64_t>(out.simplices.size()) + nt;
    if (total_v > kMaxMeshVertices || total_t > kMaxMeshSimplices)
      throw Error(source_ + ": " + std::to_string(total_v) + " vertices and " +
                  std::to_string(total_t) + " triangles, more than a mesh may hold (" +
                  std::to_string(kMaxMeshVertices) + ")");
    std::vector<NMR::MODELMESHVERTEX> v(nv);
    std::vector<NMR::MODELMESHTRIANGLE> t(nt);
    DWORD got = 0;
    if (nv)
      check(lib3mf(source_).meshobject_getvertices(object, v.data(), nv, &got), source_, "vertices",
            object);
    if (nt)
      check(lib3mf(source_).meshobject_gettriangleindices(object, t.data(), nt, &got), source_,
            "triangles", object);
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (const auto& p : v) {
      const Vec<3> y = f.apply(Vec<3>{p.m_fPosition[0], p.m_fPosition[1], p.m_fPosition[2]});
      out.vertices.push_back(Vec<3>{y[0] * scale_, y[1] * scale_, y[2] * scale_});
    }
    const bool mirrored = f.determinant() < 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      std::array<std::uint32_t, 3> s;
      for (int i = 0; i < 3; ++i) {
        const DWORD idx = t[k].m_nIndices[i];
        if (idx >= nv)
          throw Error(source_ + ": triangle " + std::to_string(k) + ": vertex index " +
                      std::to_string(idx) + " out of range (" + std::to_string(nv) + " vertices)");
        s[static_cast<std::size_t>(i)] = base + idx;
      }
      if (mirrored) std::swap(s[1], s[2]);
      out.simplices.push_back(s);
    }
  }

  std::string source_;
  double scale_;
};

double millimetres_per_unit(DWORD unit) {
  switch (unit) {
    case NMR::MODELUNIT_MICROMETER:
      return 0.001;
    case NMR::MODELUNIT_MILLIMETER:
      return 1.0;
    case NMR::MODELUNIT_CENTIMETER:
      return 10.0;
    case NMR::MODELUNIT_INCH:
      return 25.4;
    case NMR::MODELUNIT_FOOT:
      return 304.8;
    case NMR::MODELUNIT_METER:
      return 1000.0;
    default:
      return 0.0;
  }
}

}  // namespace

Mesh<3> decode_3mf(std::span<const std::byte> bytes, const std::string& source) {
  if (bytes.empty()) throw Error(source + ": empty file (a 3MF is a zip archive)");
  if (bytes.size() < 4 || std::memcmp(bytes.data(), "PK\x03\x04", 4) != 0)
    throw Error(source +
                ": not a 3MF file: a 3MF is a zip archive, and this one does not start "
                "with the zip signature \"PK\"");
  Handle model, reader;
  check(lib3mf(source).createmodel(model.out()), source, "cannot create a lib3mf model", nullptr);
  check(lib3mf(source).model_queryreader(model.get(), "3mf", reader.out()), source,
        "cannot create a 3MF reader", model.get());
  std::vector<BYTE> copy(bytes.size());
  std::memcpy(copy.data(), bytes.data(), bytes.size());
  if (lib3mf(source).reader_readfrombuffer(reader.get(), copy.data(), copy.size()) != LIB3MF_OK)
    fail(source, "not a readable 3MF file", reader.get());
  DWORD unit = 0;
  check(lib3mf(source).model_getunit(model.get(), &unit), source, "unit", model.get());
  const double scale = millimetres_per_unit(unit);
  if (scale == 0) throw Error(source + ": unit: unknown unit code " + std::to_string(unit));
  Handle items;
  check(lib3mf(source).model_getbuilditems(model.get(), items.out()), source, "build", model.get());
  Reader3mf r(source, scale);
  Mesh<3> mesh;
  std::size_t count = 0;
  for (;;) {
    BOOL more = false;
    check(lib3mf(source).builditemiterator_movenext(items.get(), &more), source, "build",
          items.get());
    if (!more) break;
    Handle item, object;
    check(lib3mf(source).builditemiterator_getcurrent(items.get(), item.out()), source,
          "build item", items.get());
    if (lib3mf(source).builditem_getobjectresource(item.get(), object.out()) != LIB3MF_OK ||
        !object.get())
      fail(source, "build item " + std::to_string(count) + ": missing object reference",
           item.get());
    Affine f;
    BOOL has = false;
    check(lib3mf(source).builditem_hasobjecttransform(item.get(), &has), source, "build item",
          item.get());
    if (has) {
      NMR::MODELTRANSFORM m;
      check(lib3mf(source).builditem_getobjecttransform(item.get(), &m), source, "build item",
            item.get());
      f = Affine::of(m);
    }
    r.add_object(object.get(), f, 0, mesh);
    ++count;
  }
  if (count == 0) throw Error(source + ": the 3MF has no build items (nothing to make)");
  return mesh;
}

std::vector<std::byte> encode_3mf(const Mesh<3>& mesh, const std::string& name) {
  io_detail::check_writable<3>(mesh, name);
  Handle model, object, item, writer;
  check(lib3mf(name).createmodel(model.out()), name, "cannot create a lib3mf model", nullptr);
  check(lib3mf(name).model_setunit(model.get(), NMR::MODELUNIT_MILLIMETER), name, "unit",
        model.get());
  check(lib3mf(name).model_addmeshobject(model.get(), object.out()), name, "mesh", model.get());
  std::vector<NMR::MODELMESHVERTEX> v(mesh.vertices.size());
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int i = 0; i < 3; ++i)
      v[k].m_fPosition[i] = io_detail::to_float(mesh.vertices[k][i], name, k);
  std::vector<NMR::MODELMESHTRIANGLE> t(mesh.simplices.size());
  for (std::size_t k = 0; k < t.size(); ++k)
    for (int i = 0; i < 3; ++i) t[k].m_nIndices[i] = mesh.simplices[k][static_cast<std::size_t>(i)];
  check(lib3mf(name).meshobject_setgeometry(object.get(), v.data(), static_cast<DWORD>(v.size()),
                                            t.data(), static_cast<DWORD>(t.size())),
        name, "mesh geometry", object.get());
  check(lib3mf(name).model_addbuilditem(model.get(), object.get(), nullptr, item.out()), name,
        "build item", model.get());
  // lib3mf gives the build, the object and the item random UUIDs (3MF production extension):
  // fixed ones keep the same mesh the same bytes.
  check(lib3mf(name).model_setbuilduuidutf8(model.get(), "0cedab00-0000-4000-8000-000000000001"),
        name, "build UUID", model.get());
  check(lib3mf(name).object_setuuidutf8(object.get(), "0cedab00-0000-4000-8000-000000000002"), name,
        "object UUID", object.get());
  check(lib3mf(name).builditem_setuuidutf8(item.get(), "0cedab00-0000-4000-8000-000000000003"),
        name, "item UUID", item.get());
  check(lib3mf(name).model_querywriter(model.get(), "3mf", writer.out()), name,
        "cannot create a 3MF writer", model.get());
  ULONG64 size = 0;
  check(lib3mf(name).writer_getstreamsize(writer.get(), &size), name, "3MF size", writer.get());
  std::vector<std::byte> out(static_cast<std::size_t>(size));
  check(lib3mf(name).writer_writetobuffer(writer.get(), reinterpret_cast<BYTE*>(out.data()), size),
        name, "3MF output", writer.get());
  return out;
}

void write_3mf(const std::string& path, const Mesh<3>& mesh) {
  io_detail::write_file_atomic(path, encode_3mf(mesh, path));
}

Mesh<3> read_3mf(const std::string& path) {
  return decode_3mf(io_detail::read_whole_file(path), path);
}

}  // namespace cedar
