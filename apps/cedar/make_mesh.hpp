#pragma once
// cedar make MESH.{stl,obj,ply,3mf} (issue 13, docs/mesh_import.md): the mesh path of `cedar
// make`, chosen by the input's extension (make_command.cpp keeps the scene path).

#include <cstdint>
#include <string>
#include <vector>

namespace cedar::cli {

struct MeshMakeArgs {
  std::string mesh, output, kind = "cdr";
  double sigma = 0, delta = 0;  ///< delta 0: the default for the output (default_delta)
  double delta_cells = 0;
  int bits = 8, threads = 0;
  double thicken = 0;
  std::vector<double> domain;      ///< empty, or x0 y0 z0 x1 y1 z1
  bool json = false;               ///< --json: the summary as one object (docs/cli.md)
  bool stream = false;             ///< --stream: window by window of chunks (stream_make.hpp)
  std::uint64_t memory_bytes = 0;  ///< --memory-limit, 0: none (streams when the image may not fit)
};

/// True when `path` names a mesh file by its extension (.stl .obj .ply .3mf, any case).
bool is_mesh_path(const std::string& path);

/// Reads the mesh, checks it (closed unless thickened), rasterises it and writes the image;
/// prints the summary (triangles, closed, cells evaluated, time). Throws cedar::Error.
void make_from_mesh(const MeshMakeArgs& a);

}  // namespace cedar::cli
