// SPEC §9 (interchange): the mesh file a path names, by its extension. The formats themselves are
// stl.cpp, ply.cpp, obj.cpp and svg.cpp; this file only dispatches, and refuses, before anything is
// written, an unknown extension or a format that cannot hold an n-D mesh.

#include "cedar/io/mesh_io.hpp"

#include "mesh_common.hpp"

namespace cedar {
namespace {

[[noreturn]] void unknown_extension(const std::string& path, const std::string& ext,
                                    const char* choices) {
  throw Error(path + ": unknown mesh file extension " +
              (ext.empty() ? std::string("(none)") : io_detail::quote(ext)) + " (use " + choices +
              ")");
}

}  // namespace

template <int n>
void check_mesh_path(const std::string& path) {
  static_assert(n == 2 || n == 3, "mesh files hold 2-D and 3-D meshes");
  const std::string ext = io_detail::lower_extension(path);
  if (ext == ".ply" || ext == ".obj") return;
  if constexpr (n == 3) {
    if (ext == ".stl") return;
    if (ext == ".3mf") {
#if CEDAR_HAVE_LIB3MF
      return;
#else
      throw Error(path + ": this cedar was built without lib3mf: no .3mf files");
#endif
    }
    if (ext == ".svg")
      throw Error(path +
                  ": SVG draws 2-D meshes (contours); this mesh is 3-D (use .stl, .ply or .obj)");
  } else {
    if (ext == ".svg") return;
    if (ext == ".stl")
      throw Error(path +
                  ": STL holds triangles (3-D meshes); this mesh is 2-D (use .svg, .ply or .obj)");
  }
  unknown_extension(path, ext, ".stl, .ply, .obj or .svg");
}

template <int n>
void write_mesh(const std::string& path, const Mesh<n>& mesh) {
  check_mesh_path<n>(path);
  const std::string ext = io_detail::lower_extension(path);
  if (ext == ".ply") return write_ply<n>(path, mesh);
  if (ext == ".obj") return write_obj<n>(path, mesh);
  if constexpr (n == 3) {
#if CEDAR_HAVE_LIB3MF
    if (ext == ".3mf") return write_3mf(path, mesh);
#endif
    write_stl(path, mesh);
  } else {
    write_svg(path, mesh);
  }
}

template <int n>
Mesh<n> read_mesh(const std::string& path) {
  static_assert(n == 2 || n == 3, "mesh files hold 2-D and 3-D meshes");
  const std::string ext = io_detail::lower_extension(path);
  if (ext == ".ply") return read_ply<n>(path);
  if (ext == ".obj") return read_obj<n>(path);
  if constexpr (n == 3) {
    if (ext == ".stl") return read_stl(path);
    if (ext == ".3mf") {
#if CEDAR_HAVE_LIB3MF
      return read_3mf(path);
#else
      throw Error(path + ": this cedar was built without lib3mf: no .3mf files");
#endif
    }
    unknown_extension(path, ext, ".stl, .ply, .obj or .3mf");
  } else {
    unknown_extension(path, ext, ".ply or .obj");
  }
}

template void check_mesh_path<2>(const std::string&);
template void check_mesh_path<3>(const std::string&);
template void write_mesh<2>(const std::string&, const Mesh<2>&);
template void write_mesh<3>(const std::string&, const Mesh<3>&);
template Mesh<2> read_mesh<2>(const std::string&);
template Mesh<3> read_mesh<3>(const std::string&);

}  // namespace cedar
