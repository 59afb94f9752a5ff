#pragma once
// The C interface between libcedar and its OpenVDB plugin (libcedar_vdb.so, src/io/vdb_plugin.cpp;
// docs/decisions.md "OpenVDB as a plugin"). libopenvdb and its ten libraries cost ~40 ms of
// dynamic loading and static initialisation at every start of a program that links them, so
// libcedar links none of them: the plugin does, and plugin_loader.cpp dlopens it on the first use
// of a .vdb file. Only plain data crosses this boundary (C types, callbacks, buffers the caller
// owns): the plugin links nothing of libcedar and shares none of its statics, so one plugin serves
// every copy of the static library (the CLI, the Python module, a find_package consumer).
//
// Errors: a function returns 0 on success; on failure, nonzero and the message (without the
// file name, which the caller puts in front) in `error`, at most error_size bytes with the NUL.

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Bumped whenever a struct or a function of this file changes; the loader refuses a plugin of
/// another version (a stale plugin next to a newer libcedar).
#define CEDAR_VDB_PLUGIN_ABI 1
/// The one symbol the plugin exports; it returns the table below.
#define CEDAR_VDB_PLUGIN_ENTRY "cedar_vdb_plugin"

/// What write_grid writes: the grid of include/cedar/io/vdb.hpp, cell by cell from `tile`.
typedef struct cedar_vdb_write_args {
  const char* path;  ///< where OpenVDB writes the file (the caller's temporary file)
  float delta;       ///< the background +δ (float32, as the grid stores it)
  double gamma;      ///< an active voxel holds (float)(gamma · u)
  int32_t m;         ///< +m: background, −m: inactive −δ, else active
  double sigma;      ///< the voxel size
  double origin[3];  ///< the image's origin: voxel p ↔ origin + σ(p + ½)
  int64_t size[3];   ///< cells
  int64_t tiles[3];  ///< 8³ tiles (cedar's Grid<3>)
  size_t key_count;  ///< metadata, written as string metadata "cedar_<key>"
  const char* const* keys;
  const char* const* values;
  void* tile_context;
  /// Tile t: returns 1 when the tile is uniform (its value in *fill, `values` untouched), else
  /// 0 with its 512 values (x fastest) in `values`.
  int (*tile)(void* context, const int64_t t[3], int32_t* values, int32_t* fill);
} cedar_vdb_write_args;

/// An open grid (read_open … read_close).
typedef struct cedar_vdb_reader cedar_vdb_reader;

/// The OpenVDB rows of the accuracy study (experiments/openvdb_ball.hpp): createLevelSetSphere,
/// volumeToMesh, memory and the half-float file at `file`. Freed by ball_free.
typedef struct cedar_vdb_ball {
  const float* points;  ///< 3 per point
  size_t point_count;
  const uint32_t* triangles;  ///< 3 per triangle, as volumeToMesh winds them (inward)
  size_t triangle_count;
  const uint32_t* quads;  ///< 4 per quad
  size_t quad_count;
  int64_t active_voxels;
  int64_t memory_bytes;
  double image_seconds;
  double mesh_seconds;
  void* owner;  ///< the plugin's storage
} cedar_vdb_ball;

typedef struct cedar_vdb_plugin_api {
  int abi;                       ///< CEDAR_VDB_PLUGIN_ABI
  const char* (*version)(void);  ///< OpenVDB's ABI version string
  int (*write_grid)(const cedar_vdb_write_args* args, char* error, size_t error_size);
  /// Opens `path`, takes the float grid named `grid` (or the first float grid when `grid` is
  /// ""), checks its class and transform and collects its cedar_ string metadata. NULL on error.
  cedar_vdb_reader* (*read_open)(const char* path, const char* grid, char* error,
                                 size_t error_size);
  const char* (*read_name)(const cedar_vdb_reader* r);
  double (*read_voxel_size)(const cedar_vdb_reader* r);
  size_t (*read_key_count)(const cedar_vdb_reader* r);
  /// Key i without its "cedar_" prefix, and its value.
  const char* (*read_key)(const cedar_vdb_reader* r, size_t i);
  const char* (*read_value)(const cedar_vdb_reader* r, size_t i);
  /// The active voxels' bounding box: 0 when there are none, else 1.
  int (*read_active_box)(const cedar_vdb_reader* r, int32_t min[3], int32_t max[3]);
  /// The dense box lo ≤ p < lo + size as little-endian float32 samples (x fastest) into `out`
  /// (4 · size[0] · size[1] · size[2] bytes, the caller's).
  int (*read_dense)(const cedar_vdb_reader* r, const int32_t lo[3], const int64_t size[3],
                    unsigned char* out, char* error, size_t error_size);
  void (*index_to_world)(const cedar_vdb_reader* r, const double index[3], double world[3]);
  void (*read_close)(cedar_vdb_reader* r);
  int (*ball)(double radius, const double centre[3], double sigma, double half_width,
              const char* file, cedar_vdb_ball* out, char* error, size_t error_size);
  void (*ball_free)(cedar_vdb_ball* ball);
} cedar_vdb_plugin_api;

typedef const cedar_vdb_plugin_api* (*cedar_vdb_plugin_entry)(void);

#ifdef __cplusplus
}

#include <string>

namespace cedar::io_detail {
/// libcedar's side (src/io/vdb.cpp): the plugin's table, loaded on first use; cedar::Error
/// "<subject>: <needs>: …" when the plugin is missing, broken or of another interface version.
const cedar_vdb_plugin_api& vdb_plugin(
    const std::string& subject,
    const std::string& needs = ".vdb files need cedar's OpenVDB plugin");
}  // namespace cedar::io_detail
#endif
