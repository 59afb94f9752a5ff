// SPEC §8: the files of the accuracy study — seed Table 10.1 (table_vertex), Table 10.2
// (table_normal), the counts of Fig 10.4, the storage of §10.1.4, every number as JSON, and the
// coloured meshes of Fig 10.5, 10.6, 10.10–10.13 as PLY.

#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "accuracy_study.hpp"
#include "cedar/error.hpp"
#include "cedar/io/files.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/version.hpp"

namespace cedar::experiments {
namespace {

std::string fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}
/// Full precision for the CSV and JSON (shortest round-trip form).
std::string exact(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

/// The rows the markdown tables show: the BIR, the CDR at the table bits, OpenVDB.
bool in_tables(const StudyResult& r, const StudyRow& row) {
  if (row.method != "CDR") return true;
  for (const int b : r.options.table_bits)
    if (b == row.bits) return true;
  return false;
}

std::string machine_text() {
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  return cpu;
}

std::string vertex_table_md(const StudyResult& r) {
  std::ostringstream s;
  s << "Vertex error e(v) = |v − c| − r of the test ball (r = 5 mm), in mm (seed Table 10.1).\n\n"
    << "| 1/σ (mm⁻¹) | method | NV | maxn | maxp | avge | rmse |\n"
    << "| ---: | :--- | ---: | ---: | ---: | ---: | ---: |\n";
  for (const StudyRow& row : r.rows) {
    if (!in_tables(r, row)) continue;
    const VertexErrors& e = row.metrics.vertex;
    s << "| " << row.res << " | " << row.label() << " | " << row.metrics.vertices << " | "
      << fixed(e.maxn, 5) << " | " << fixed(e.maxp, 5) << " | " << fixed(e.avge, 5) << " | "
      << fixed(e.rmse, 5) << " |\n";
  }
  return s.str();
}

std::string normal_table_md(const StudyResult& r) {
  std::ostringstream s;
  s << "Normal error per triangle, in degrees (seed Table 10.2): area-weighted RMS rmsn, smallest "
       "µ, largest α.\n\n"
    << "| 1/σ (mm⁻¹) | method | NT | rmsn | µ | α |\n"
    << "| ---: | :--- | ---: | ---: | ---: | ---: |\n";
  for (const StudyRow& row : r.rows) {
    if (!in_tables(r, row)) continue;
    const NormalErrors& e = row.metrics.normal;
    s << "| " << row.res << " | " << row.label() << " | " << row.metrics.triangles << " | "
      << fixed(e.rmsn, 4) << " | " << fixed(e.mu, 4) << " | " << fixed(e.alpha, 3) << " |\n";
  }
  return s.str();
}

std::string head(const StudyRow& row) {
  return row.method + "," + std::to_string(row.res) + "," + exact(row.sigma) + "," +
         std::to_string(row.bits);
}

nlohmann::json row_json(const StudyRow& row) {
  const MeshMetrics& m = row.metrics;
  return {{"method", row.method},
          {"label", row.label()},
          {"res", row.res},
          {"sigma", row.sigma},
          {"bits", row.bits},
          {"nv", m.vertices},
          {"nt", m.triangles},
          {"area", m.area},
          {"volume", row.volume},
          {"closed", row.closed},
          {"manifold", row.manifold},
          {"oriented", row.oriented},
          {"maxn", m.vertex.maxn},
          {"maxp", m.vertex.maxp},
          {"avge", m.vertex.avge},
          {"rmse", m.vertex.rmse},
          {"rmsn", m.normal.rmsn},
          {"mu", m.normal.mu},
          {"alpha", m.normal.alpha},
          {"nontrivial_cells", row.nontrivial_cells},
          {"storage_a_bits", row.storage_a_bits},
          {"file_bytes", row.file_bytes},
          {"storage_b_bits", 8 * row.file_bytes},
          {"memory_bytes", row.memory_bytes},
          {"image_seconds", row.image_seconds},
          {"mesh_seconds", row.mesh_seconds}};
}

}  // namespace

void write_study(const std::string& dir, const StudyResult& r) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the output directory: " + ec.message());
  const auto path = [&](const std::string& name) { return (fs::path(dir) / name).string(); };

  std::string vertex_csv = "method,res,sigma,bits,nv,maxn,maxp,avge,rmse\n";
  std::string normal_csv = "method,res,sigma,bits,nt,rmsn,mu,alpha\n";
  std::string counts_csv = "method,res,sigma,bits,nv,nt,closed,manifold,oriented,area,volume\n";
  std::string storage_csv =
      "method,res,sigma,bits,nontrivial_cells,storage_a_bits,file_bytes,storage_b_bits,"
      "memory_bytes\n";
  for (const StudyRow& row : r.rows) {
    const MeshMetrics& m = row.metrics;
    vertex_csv += head(row) + "," + std::to_string(m.vertices) + "," + exact(m.vertex.maxn) + "," +
                  exact(m.vertex.maxp) + "," + exact(m.vertex.avge) + "," + exact(m.vertex.rmse) +
                  "\n";
    normal_csv += head(row) + "," + std::to_string(m.triangles) + "," + exact(m.normal.rmsn) + "," +
                  exact(m.normal.mu) + "," + exact(m.normal.alpha) + "\n";
    counts_csv += head(row) + "," + std::to_string(m.vertices) + "," + std::to_string(m.triangles) +
                  "," + (row.closed ? "1" : "0") + "," + (row.manifold ? "1" : "0") + "," +
                  (row.oriented ? "1" : "0") + "," + exact(m.area) + "," + exact(row.volume) + "\n";
    storage_csv += head(row) + "," + std::to_string(row.nontrivial_cells) + "," +
                   std::to_string(row.storage_a_bits) + "," + std::to_string(row.file_bytes) + "," +
                   std::to_string(8 * row.file_bytes) + "," + std::to_string(row.memory_bytes) +
                   "\n";
  }
  write_text_file(path("table_vertex.md"), vertex_table_md(r));
  write_text_file(path("table_vertex.csv"), vertex_csv);
  write_text_file(path("table_normal.md"), normal_table_md(r));
  write_text_file(path("table_normal.csv"), normal_csv);
  write_text_file(path("counts.csv"), counts_csv);
  write_text_file(path("storage.csv"), storage_csv);

  nlohmann::json j;
  struct utsname u {};
  ::uname(&u);
  j["cedar_version"] = version_string;
  j["openvdb_version"] =
      r.openvdb_version.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.openvdb_version);
  j["machine"] = {{"cpu", machine_text()},
                  {"hardware_threads", std::thread::hardware_concurrency()},
                  {"system", std::string(u.sysname) + " " + u.release + " " + u.machine}};
  j["parameters"] = {{"ball", {{"centre", r.ball.centre.c}, {"radius", r.ball.radius}}},
                     {"domain", {{"min", {0, 0, 0}}, {"max", {16, 16, 16}}}},
                     {"unit", "mm"},
                     {"res", r.options.res},
                     {"bits", r.options.bits},
                     {"table_bits", r.options.table_bits},
                     {"delta_cells", r.options.delta_cells},
                     {"openvdb_half_width", r.options.openvdb_half_width},
                     {"ply_res", r.options.ply_res},
                     {"threads", r.options.threads}};
  j["seconds"] = r.seconds;
  nlohmann::json rows = nlohmann::json::array();
  for (const StudyRow& row : r.rows) rows.push_back(row_json(row));
  j["rows"] = rows;
  nlohmann::json meshes = nlohmann::json::array();
  for (const ColouredMesh& c : r.coloured) meshes.push_back("meshes/" + c.name + ".ply");
  j["coloured_meshes"] = meshes;
  write_text_file(path("results.json"), j.dump(2) + "\n");

  if (!r.coloured.empty()) {
    fs::create_directories(path("meshes"), ec);
    if (ec) throw Error(path("meshes") + ": cannot create the directory: " + ec.message());
    for (const ColouredMesh& c : r.coloured)
      write_ply<3>(path("meshes/" + c.name + ".ply"), c.mesh);
  }
}

std::string study_summary(const StudyResult& r) {
  std::ostringstream s;
  s << "accuracy study of the test ball (r = 5 mm), " << r.rows.size() << " meshes in "
    << fixed(r.seconds, 1) << " s\n\n"
    << "1/σ    rmse (mm):  BIR        CDR b=8    " << (r.openvdb_version.empty() ? "" : "OpenVDB")
    << "\n";
  for (const int res : r.options.res) {
    std::string bir = "-", cdr = "-", vdb = "-";
    for (const StudyRow& row : r.rows) {
      if (row.res != res) continue;
      if (row.method == "BIR") bir = fixed(row.metrics.vertex.rmse, 5);
      if (row.method == "CDR" && row.bits == 8) cdr = fixed(row.metrics.vertex.rmse, 5);
      if (row.method == "OpenVDB") vdb = fixed(row.metrics.vertex.rmse, 5);
    }
    char line[160];
    std::snprintf(line, sizeof line, "%-6d %-11s %-10s %-10s %s\n", res, "", bir.c_str(),
                  cdr.c_str(), r.openvdb_version.empty() ? "" : vdb.c_str());
    s << line;
  }
  bool all_closed = true;
  for (const StudyRow& row : r.rows)
    all_closed = all_closed && row.closed && row.manifold && row.oriented;
  s << "\nevery mesh closed, manifold and oriented: " << (all_closed ? "yes" : "NO") << "\n";
  return s.str();
}

}  // namespace cedar::experiments
