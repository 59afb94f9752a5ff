#pragma once
// SPEC §8 [seed ch. 10]: the accuracy study of boundary extraction on the test ball. One
// iteration per resolution 1/σ [Fig 10.1]: IDR(B) → BIR (Alg 8) → BMR (Alg 10), and for every b,
// IDR(B) → CDR (§4) → BMR (§7); with OpenVDB, also createLevelSetSphere → volumeToMesh. Each
// mesh is measured (accuracy_metrics.hpp) and checked (check_mesh), each image's storage counted
// both ways of SPEC §8.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "accuracy_metrics.hpp"

namespace cedar::experiments {

struct StudyOptions {
  std::vector<int> res{1, 2, 4, 8, 16, 32};               ///< 1/σ in mm⁻¹
  std::vector<int> bits{2, 4, 6, 8, 10, 12, 14, 16, 32};  ///< b of the CDRs
  std::vector<int> table_bits{4, 6, 8};  ///< the b the markdown tables show (the CSVs show all)
  double delta_cells = 2.0;              ///< δ = 2σ
  double openvdb_half_width = 2.0;       ///< voxels
  bool openvdb = true;                   ///< add the OpenVDB rows when OpenVDB is available
  int ply_res = 4;                       ///< the resolution of the coloured meshes (0: none)
  int threads = 0;                       ///< 0: all
  std::string scratch = ".";             ///< for temporary files
  /// Called before each step with a short description and the fraction of the study done.
  std::function<void(const std::string&, double)> progress;
};

struct StudyRow {
  std::string method;  ///< "BIR", "CDR" or "OpenVDB"
  int res = 0;         ///< 1/σ
  double sigma = 0.0;
  int bits = 0;  ///< b: 1 for the BIR, 16 for OpenVDB (half floats on disk, 32 in memory)
  MeshMetrics metrics;
  bool closed = false, manifold = false, oriented = false;
  double volume = 0.0;                ///< enclosed by the mesh, mm³
  std::int64_t nontrivial_cells = 0;  ///< SPEC §8 (a): CDR |K| < m; BIR cells with a
                                      ///< face-neighbour of the other value; OpenVDB active voxels
  std::int64_t storage_a_bits = 0;    ///< b · nontrivial cells (OpenVDB: 16 · active voxels)
  std::int64_t file_bytes = 0;        ///< (b): the native .cedar file (OpenVDB: half-float .vdb)
  std::int64_t memory_bytes = 0;      ///< the image in memory
  double image_seconds = 0.0, mesh_seconds = 0.0;
  std::string label() const;  ///< "BIR", "CDR b=8", "OpenVDB"
};

struct ColouredMesh {
  std::string name;  ///< file stem, e.g. "cdr_b8_res4_vertex_error"
  Mesh<3> mesh;
};

struct StudyResult {
  StudyOptions options;
  Sphere ball;
  std::vector<StudyRow> rows;
  std::vector<ColouredMesh> coloured;  ///< at options.ply_res, for BIR, CDR (table_bits), OpenVDB
  std::string openvdb_version;         ///< empty without OpenVDB rows
  double seconds = 0.0;
};

/// The test ball of SPEC §8: centre (8, 8, 8) mm, radius 5 mm, domain [0, 16]³, origin 0.
Sphere test_ball();
const char* test_ball_scene();

StudyResult run_accuracy_study(const StudyOptions& options);

/// Writes table_vertex.{md,csv}, table_normal.{md,csv}, counts.csv, storage.csv, results.json
/// and the coloured meshes (meshes/*.ply) into `dir` (created when missing), each atomically.
void write_study(const std::string& dir, const StudyResult& result);

/// The summary printed on stdout: the vertex table at b = 8 and the scaling of rmse with σ.
std::string study_summary(const StudyResult& result);

}  // namespace cedar::experiments
