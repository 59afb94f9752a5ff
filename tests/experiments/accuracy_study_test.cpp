// SPEC §8, issue "accuracy study" item 4: a --quick run of `cedar experiment accuracy` produces
// every file with the expected columns and finite values, and the errors scale as SPEC §8
// expects — measured from the run itself, not compared with stored numbers.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A CSV as a header and rows of fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
Csv read_csv(const fs::path& p) {
  Csv c;
  std::istringstream in(slurp(p));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
    if (c.header.empty())
      c.header = fields;
    else
      c.rows.push_back(fields);
  }
  return c;
}

/// Least-squares slope of log y against log σ: the order of convergence.
double order(const std::vector<double>& sigma, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double k = static_cast<double>(sigma.size());
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    const double x = std::log(sigma[i]), v = std::log(y[i]);
    sx += x, sy += v, sxx += x * x, sxy += x * v;
  }
  return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

class QuickStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("cedar-study-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    const std::string command = std::string(CEDAR_CLI_PATH) +
                                " experiment accuracy --quick --threads 2 -o " + dir_.string() +
                                " > " + (dir_.string() + ".out") + " 2>&1";
    status_ = std::system(command.c_str());
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    fs::remove(dir_.string() + ".out");
  }
  static fs::path dir_;
  static int status_;
};
fs::path QuickStudy::dir_;
int QuickStudy::status_ = -1;

TEST_F(QuickStudy, ProducesEveryFile) {
  ASSERT_EQ(status_, 0) << slurp(dir_.string() + ".out");
  for (const char* f : {"table_vertex.md", "table_vertex.csv", "table_normal.md",
                        "table_normal.csv", "counts.csv", "storage.csv", "results.json"})
    EXPECT_TRUE(fs::exists(dir_ / f)) << f;
  for (const char* f :
       {"fig10_4_counts.png", "fig10_7_vertex_error_max.png", "fig10_8_rmse.png",
        "fig10_9_rmse_vs_storage.png", "fig10_14_rmsn.png", "fig10_15_rmsn_vs_storage.png"}) {
    const fs::path p = dir_ / "figures" / f;
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_EQ(slurp(p).substr(1, 3), "PNG") << p;
  }
  int ply = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "meshes")) {
    EXPECT_EQ(slurp(e.path()).substr(0, 4), "ply\n") << e.path();
    ++ply;
  }
  EXPECT_GE(ply, 3 * 4);  // three colour rules for the BIR and three CDRs at least
}

TEST_F(QuickStudy, TablesHaveTheColumnsAndFiniteValues) {
  ASSERT_EQ(status_, 0);
  const std::map<std::string, std::vector<std::string>> expected{
      {"table_vertex.csv",
       {"method", "res", "sigma", "bits", "nv", "maxn", "maxp", "avge", "rmse"}},
      {"table_normal.csv", {"method", "res", "sigma", "bits", "nt", "rmsn", "mu", "alpha"}},
      {"counts.csv",
       {"method", "res", "sigma", "bits", "nv", "nt", "closed", "manifold", "oriented", "area",
        "volume"}},
      {"storage.csv",
       {"method", "res", "sigma", "bits", "nontrivial_cells", "storage_a_bits", "file_bytes",
        "storage_b_bits", "memory_bytes"}}};
  for (const auto& [file, columns] : expected) {
    const Csv c = read_csv(dir_ / file);
    EXPECT_EQ(c.header, columns) << file;
    EXPECT_GE(c.rows.size(), 4u * 4u) << file;  // 4 resolutions × (BIR + 3 CDRs) at least
    for (const auto& row : c.rows) {
      ASSERT_EQ(row.size(), columns.size()) << file;
      for (std::size_t i = 1; i < row.size(); ++i)
        EXPECT_TRUE(std::isfinite(std::stod(row[i]))) << file << " " << columns[i];
    }
  }
  // Every mesh of the study is closed, manifold and oriented.
  for (const auto& row : read_csv(dir_ / "counts.csv").rows)
    EXPECT_EQ(row[6] + row[7] + row[8], "111") << row[0] << " " << row[1] << " " << row[3];
  const std::string md = slurp(dir_ / "table_vertex.md");
  EXPECT_NE(md.find("| maxn | maxp | avge | rmse |"), std::string::npos);
}

TEST_F(QuickStudy, ErrorsScaleAsSpec8Expects) {
  ASSERT_EQ(status_, 0);
  const auto j = nlohmann::json::parse(slurp(dir_ / "results.json"));
  ASSERT_TRUE(j.contains("cedar_version"));
  ASSERT_TRUE(j.contains("machine"));
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> rmse;
  std::map<std::pair<int, int>, double> cdr;  // (res, bits) → rmse
  for (const auto& r : j["rows"]) {
    auto& [s, e] = rmse[r["label"].get<std::string>()];
    s.push_back(r["sigma"].get<double>());
    e.push_back(r["rmse"].get<double>());
    if (r["method"] == "CDR") cdr[{r["res"].get<int>(), r["bits"].get<int>()}] = r["rmse"];
  }
  // BIR: vertex error O(σ) — about linear (order 1 within ±0.25).
  const double bir = order(rmse["BIR"].first, rmse["BIR"].second);
  EXPECT_NEAR(bir, 1.0, 0.25);
  // CDR b = 8 falls faster than the BIR and is smaller at every σ.
  const double c8 = order(rmse["CDR b=8"].first, rmse["CDR b=8"].second);
  EXPECT_GT(c8, bir + 0.25) << "BIR order " << bir;
  // README: "20–100× more accurate than the BIR at equal σ" — measured on this quick run (1/σ =
  // 1, 2, 4, 8): 19.9×, 29×, 56×, 88×. Asserted with a margin of about a fifth: ≥ 16× at every σ
  // and ≥ 70× at the finest (the ratio grows as σ falls until quantisation takes over).
  ASSERT_EQ(rmse["BIR"].first, rmse["CDR b=8"].first);
  for (std::size_t i = 0; i < rmse["BIR"].first.size(); ++i) {
    const double ratio = rmse["BIR"].second[i] / rmse["CDR b=8"].second[i];
    std::printf("[ info ] sigma %g: BIR rmse / CDR b=8 rmse = %.1f\n", rmse["BIR"].first[i], ratio);
    EXPECT_GE(ratio, 16.0) << "sigma " << rmse["BIR"].first[i];
  }
  const auto finest = std::min_element(rmse["BIR"].first.begin(), rmse["BIR"].first.end()) -
                      rmse["BIR"].first.begin();
  EXPECT_GE(rmse["BIR"].second[static_cast<std::size_t>(finest)] /
                rmse["CDR b=8"].second[static_cast<std::size_t>(finest)],
            70.0);
  // More bits help at equal σ (b = 4 → 8), at every resolution of the run.
  for (const auto& [key, value] : cdr)
    if (key.second == 8) {
      EXPECT_LT(value, cdr.at({key.first, 4})) << "1/sigma " << key.first;
    }
}

}  // namespace
