// apps/cedar/make_mesh.cpp and check --shape MESH (issue 13, docs/cli.md): the acceptance run on
// the example part (make → check → mesh), and the bad inputs of the issue — an open mesh, NaN
// coordinates, an empty file, a header claiming 10⁹ triangles, a 3MF that is not a zip, a 3MF with
// a missing object reference — each a clear error naming the file, exit status 1 and no output.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cedar/io/mesh_io.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "support/cli_runner.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;

class MakeMeshCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cedar_make_mesh_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const fs::path& p) { return slurp_file(p); }
  static CliResult cedar(const std::string& args) { return run_cli(args); }
  void write_bytes(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
  }
  // The command must fail with status 1, name the file and say `what`, and write nothing.
  void expect_refused(const std::string& input, const std::string& what) const {
    const CliResult r = cedar("make " + input + " --res 2 -o " + path("out.cedar"));
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find(input), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("out.cedar")));
  }
  fs::path dir_;
};

TEST_F(MakeMeshCli, ExamplePartMakesChecksAndMeshesClosed) {
  const std::string part = std::string(CEDAR_SOURCE_DIR) + "/examples/bracket.stl";
  const CliResult made = cedar("make " + part + " --res 2 -o " + path("part.cedar"));
  ASSERT_EQ(made.status, 0) << made.err;
  EXPECT_NE(made.out.find("15268 triangles, closed yes"), std::string::npos) << made.out;
  const CliResult checked = cedar("check " + path("part.cedar") + " --shape " + part);
  EXPECT_EQ(checked.status, 0) << checked.out << checked.err;
  EXPECT_NE(checked.out.find("correct"), std::string::npos);
  EXPECT_NE(checked.out.find(" 0 violated, 0 undecided"), std::string::npos) << checked.out;
  const CliResult meshed = cedar("mesh " + path("part.cedar") + " -o " + path("back.stl"));
  EXPECT_EQ(meshed.status, 0) << meshed.err;
  EXPECT_NE(meshed.out.find("closed      yes"), std::string::npos) << meshed.out;
  EXPECT_NE(meshed.out.find("oriented    yes"), std::string::npos) << meshed.out;
  // The same bytes for any thread count.
  ASSERT_EQ(cedar("make " + part + " --res 2 --threads 1 -o " + path("a.cedar")).status, 0);
  ASSERT_EQ(cedar("make " + part + " --res 2 --threads 2 -o " + path("b.cedar")).status, 0);
  EXPECT_EQ(slurp(path("a.cedar")), slurp(path("b.cedar")));
}

TEST_F(MakeMeshCli, BadInputsAreRefusedAndNothingIsWritten) {
  Mesh<3> open = box_mesh({0, 0, 0}, {1, 1, 1});
  open.simplices.pop_back();
  write_stl(path("open.stl"), open);
  expect_refused(path("open.stl"), "not closed: 3 unmatched edges");
  // ... which --thicken accepts.
  const CliResult thick =
      cedar("make " + path("open.stl") + " --res 4 --thicken 0.25 -o " + path("t.cedar"));
  EXPECT_EQ(thick.status, 0) << thick.err;
  write_bytes("nan.stl",
              "solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex nan 0 0\n"
              "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n");
  expect_refused(path("nan.stl"), "nan");
  write_bytes("empty.stl", "");
  expect_refused(path("empty.stl"), "empty.stl");
  // A binary STL whose header claims 10⁹ triangles and holds one.
  std::string huge(80, ' ');
  const std::uint32_t count = 1000000000u;
  for (int i = 0; i < 4; ++i) huge += static_cast<char>((count >> (8 * i)) & 0xFF);
  huge += std::string(50, '\0');
  write_bytes("huge.stl", huge);
  expect_refused(path("huge.stl"), "1000000000");
#if CEDAR_HAVE_LIB3MF
  write_bytes("text.3mf", "solid not a zip\n");
  expect_refused(path("text.3mf"), "not a 3MF file");
  expect_refused(std::string(CEDAR_SOURCE_DIR) + "/tests/data/threemf/missing_object.3mf",
                 "Could not find Object");
#endif
  // --thicken belongs to meshes.
  const CliResult scene = cedar("make " + std::string(CEDAR_SOURCE_DIR) +
                                "/examples/ball.json --res 1 --thicken 1 -o " + path("s.cedar"));
  EXPECT_NE(scene.status, 0);
  EXPECT_NE(scene.err.find("mesh inputs only"), std::string::npos) << scene.err;
}

// make MESH --json prints a scene's make --json keys plus the mesh's (docs/cli.md), and check
// --shape MESH --json reports tightness too.
TEST_F(MakeMeshCli, JsonSummaryAndTightnessOfAMeshInput) {
  const Mesh<3> ball = icosphere(2, 1.0, {0, 0, 0});
  write_mesh(path("ball.stl"), ball);
  const CliResult made =
      cedar("make " + path("ball.stl") + " --res 8 --json -o " + path("b.cedar"));
  ASSERT_EQ(made.status, 0) << made.err;
  const nlohmann::json j = nlohmann::json::parse(made.out);
  for (const char* key : {"output",
                          "kind",
                          "dimension",
                          "size",
                          "sigma",
                          "origin",
                          "dense_tiles",
                          "bytes_in_memory",
                          "bytes_on_disk",
                          "cell_evaluations",
                          "block_evaluations",
                          "seconds",
                          "delta",
                          "gamma",
                          "m",
                          "bits",
                          "mesh",
                          "triangles",
                          "closed",
                          "thicken",
                          "distance_evaluations",
                          "rays",
                          "unproven_cells"})
    EXPECT_TRUE(j.contains(key)) << key << " in " << made.out;
  EXPECT_EQ(j["kind"], "cdr");
  EXPECT_EQ(j["dimension"], 3);
  EXPECT_EQ(j["triangles"], ball.simplices.size());
  EXPECT_EQ(j["closed"], true);
  EXPECT_EQ(j["thicken"], 0.0);
  EXPECT_EQ(j["sigma"], 0.125);
  EXPECT_EQ(j["bytes_on_disk"], fs::file_size(path("b.cedar")));
  EXPECT_EQ(j["unproven_cells"], 0);
  // A TIR has no quantisation keys; a thickened open cap is reported not closed.
  Mesh<3> cap = ball;
  cap.simplices.resize(cap.simplices.size() / 2);
  write_mesh(path("cap.stl"), cap);
  const CliResult tir = cedar("make " + path("cap.stl") +
                              " --res 8 --kind tir --thicken 0.25 --json -o " + path("t.cedar"));
  ASSERT_EQ(tir.status, 0) << tir.err;
  const nlohmann::json t = nlohmann::json::parse(tir.out);
  EXPECT_EQ(t["kind"], "tir");
  EXPECT_FALSE(t.contains("delta"));
  EXPECT_EQ(t["closed"], false);
  EXPECT_EQ(t["thicken"], 0.25);
  // check --shape MESH --json: correct and tight.
  const CliResult checked =
      cedar("check " + path("b.cedar") + " --shape " + path("ball.stl") + " --json");
  ASSERT_EQ(checked.status, 0) << checked.out << checked.err;
  const nlohmann::json c = nlohmann::json::parse(checked.out);
  EXPECT_EQ(c["correct"]["violated"], 0);
  ASSERT_TRUE(c.contains("tight")) << checked.out;
  EXPECT_TRUE(c["tight"].contains("lost_steps"));
  EXPECT_GT(c["tight"]["checked"].get<std::int64_t>(), 0);
}

}  // namespace
}  // namespace cedar::test
