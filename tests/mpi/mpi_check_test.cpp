// Issue 17 (docs/mpi.md "check"): `mpirun -n P cedar-mpi check …` is split across the ranks by
// chunks (each rank scans the chunks k with k mod P = its rank, rank 0 merges every rank's parts
// in chunk order) and prints, for P = 1, 2, 3, the bytes `cedar check …` prints — text and
// --json, the counts, the worst cells and the mean slack (a floating-point sum that depends on
// its order) — with the same exit status: on the examples, on seeded random scenes in 2-D and
// 3-D, against a mesh, and on broken images whose violations lie in many chunks (more than the
// ten worst cells listed, so that every rank's list is cut). A rank checking another file fails
// the check once, naming it; so does a rank that cannot read its file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "cedar/cdr.hpp"
#include "cedar/convert.hpp"
#include "cedar/io/native.hpp"
#include "cedar/scene.hpp"
#include "oracles/random_scene.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

const std::string kExamples = std::string(CEDAR_SOURCE_DIR) + "/examples/";

// -q: mpirun's own notice of a process that exited non-zero (a failed check) is left out.
CliResult cedar_mpi(int ranks, const std::string& args) {
  return run_shell(std::string(CEDAR_MPIRUN) + " -q --oversubscribe -n " + std::to_string(ranks) +
                   " " + CEDAR_MPI_PATH + " " + args);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t k = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++k;
  return k;
}

// `cedar check ARGS --json` and, for P = 1, 2, 3, `mpirun -n P cedar-mpi check ARGS --json` (and
// the text report for P = 3): the same stdout, stderr and exit status. Returns cedar's report.
nlohmann::json expect_same_report(const std::string& args, int status = 0) {
  nlohmann::json report;
  for (const std::string json : {" --json", ""}) {
    const CliResult plain = run_cli("check " + args + json);
    EXPECT_EQ(plain.status, status) << plain.out << plain.err;
    if (!json.empty()) report = nlohmann::json::parse(plain.out);
    for (const int ranks : {1, 2, 3}) {
      if (json.empty() && ranks != 3) continue;
      SCOPED_TRACE("P = " + std::to_string(ranks) + ", check " + args + json);
      const CliResult r = cedar_mpi(ranks, "check " + args + json);
      EXPECT_EQ(r.status, plain.status) << r.err;
      EXPECT_EQ(r.out, plain.out);
      EXPECT_EQ(r.err, plain.err);
    }
  }
  return report;
}

TEST(MpiCheck, ExamplesGiveCedarsReport) {
  TempDir dir("cedar_mpi_check");
  const struct {
    const char* scene;
    std::string options;
  } cases[] = {{"bracket.json", "--res 3"},
               {"csg.json", "--res 5 --bits 12 --delta-cells 3"},
               {"disk.json", "--res 32"}};  // 2-D
  for (const auto& c : cases) {
    const std::string image = dir.file("e.cedar");
    ASSERT_EQ(run_cli("make " + kExamples + c.scene + " " + c.options + " -o " + image).status, 0);
    const nlohmann::json j = expect_same_report(image + " --shape " + kExamples + c.scene);
    // Several chunks (so that the ranks share them), something to merge in each list.
    EXPECT_GT(j["consistent"]["checked"].get<std::int64_t>(), 64 * 64) << c.scene;
    EXPECT_GT(j["maximal"]["improvable"].get<std::int64_t>(), 0) << c.scene;
  }
  expect_same_report(dir.file("e.cedar"));  // the intrinsic checks alone
}

// A mesh shape: the mesh checks (src/verify/check_mesh_*.cpp) are split the same way — a
// 10 × 10 × 3 box of 12 triangles (2 × 2 × 1 chunks at 1/σ = 7), and under CEDAR_TEST_FULL=1 the
// bracket's 15 000 triangles (slow: exact distances to the triangles).
TEST(MpiCheck, AgainstAMeshGivesCedarsReport) {
  TempDir dir("cedar_mpi_check");
  const std::string cube = dir.file("box.obj"), image = dir.file("m.cedar");
  std::ofstream(cube) << "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\n"
                         "v 0 0 3\nv 10 0 3\nv 10 10 3\nv 0 10 3\n"
                         "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                         "f 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";
  ASSERT_EQ(run_cli("make " + cube + " --res 7 -o " + image).status, 0);
  const nlohmann::json j = expect_same_report(image + " --shape " + cube);
  EXPECT_GT(j["correct"]["checked"].get<std::int64_t>(), 64 * 64 * 16);
  if (!full_run()) return;
  ASSERT_EQ(run_cli("make " + kExamples + "bracket.stl --res 2 -o " + image).status, 0);
  expect_same_report(image + " --shape " + kExamples + "bracket.stl");
}

template <int n>
void random_scenes(std::uint64_t salt, std::size_t scenes, const std::string& res) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  TempDir dir("cedar_mpi_check");
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
    SCOPED_TRACE(scene.dump());
    const std::string path = dir.file("scene.json"), image = dir.file("r.cedar");
    std::ofstream(path) << scene.dump();
    if (run_cli("make " + path + " --res " + res + " -o " + image).status != 0) continue;
    expect_same_report(image + " --shape " + path);
  }
}

TEST(MpiCheck, RandomScenes3D) {
  random_scenes<3>(1711, cases(1, 6), "6");
}
TEST(MpiCheck, RandomScenes2D) {
  random_scenes<2>(1712, cases(2, 10), "16");
}

// A broken image: the disk's CDR (2-D, 3 × 3 chunks at 1/σ = 10) or the ball's (3-D, 2³ chunks
// at 1/σ = 5) with the signs of 30 seeded random band cells flipped — violations of consistency
// and correctness in many chunks, more than the ten worst cells listed — reported alike.
template <int n>
void broken_image(std::uint64_t salt, const std::string& example, double res) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  TempDir dir("cedar_mpi_check");
  const std::string path = kExamples + example;
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Scene<n> scene = parse_scene_as<n>(text, path);
  Cdr<n> k = to_cdr<n>(scene.shape, frame_covering<n>(*scene.domain, 1.0 / res),
                       Quant::from_delta(2.0 / res, 8));
  ASSERT_GT(k.grid.chunk_count(), 4);
  int flipped = 0;
  for (int tries = 0; flipped < 30 && tries < 1000000; ++tries) {
    Index<n> p;
    for (int i = 0; i < n; ++i) p[i] = static_cast<std::int64_t>(rng() % k.frame.size[i]);
    const std::int32_t v = k.value(p);
    if (v == 0 || v == k.quant.m || v == -k.quant.m) continue;  // band cells of either sign
    k.grid.set(p, -v);
    ++flipped;
  }
  ASSERT_EQ(flipped, 30);
  const std::string image = dir.file("broken.cedar");
  write_native(image, k);
  const nlohmann::json j = expect_same_report(image + " --shape " + path, 1);
  EXPECT_GT(j["consistent"]["violated"].get<std::int64_t>(), 10);
  EXPECT_GT(j["correct"]["violated"].get<std::int64_t>(), 10);
  EXPECT_EQ(j["correct"]["worst"].size(), 10u);
}

TEST(MpiCheck, BrokenImagesAreReportedAlike) {
  broken_image<2>(1713, "disk.json", 10);
  broken_image<3>(1714, "ball.json", 5);
}

TEST(MpiCheck, FailuresAreReportedOnce) {
  TempDir dir("cedar_mpi_check");
  const std::string a = dir.file("a.cedar"), b = dir.file("b.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 6 -o " + a).status, 0);
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 7 -o " + b).status, 0);
  // A file no rank can read: cedar's error, once.
  const CliResult missing = cedar_mpi(2, "check " + dir.file("none.cedar"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(count(missing.err, "cedar-mpi: error: "), 1u) << missing.err;
  EXPECT_NE(missing.err.find("none.cedar"), std::string::npos) << missing.err;
  // Rank 1 given other arguments (mpirun's "-n 1 A : -n 1 B"): another file, a missing one.
  const auto two = [&](const std::string& args0, const std::string& args1) {
    return run_shell(std::string(CEDAR_MPIRUN) + " --oversubscribe -n 1 " + CEDAR_MPI_PATH +
                     " check " + args0 + " : -n 1 " + CEDAR_MPI_PATH + " check " + args1);
  };
  const CliResult other = two(a, b);
  EXPECT_EQ(other.status, 1);
  EXPECT_EQ(count(other.err, "cedar-mpi: error: "), 1u) << other.err;
  EXPECT_NE(other.err.find("rank 1: check-parts message: the parts of check 'consistent of " + b +
                           "' where those of 'consistent of " + a + "' were due"),
            std::string::npos)
      << other.err;
  const CliResult gone = two(a, dir.file("gone.cedar"));
  EXPECT_EQ(gone.status, 1);
  EXPECT_EQ(count(gone.err, "cedar-mpi: error: "), 1u) << gone.err;
  EXPECT_NE(gone.err.find("rank 1: "), std::string::npos) << gone.err;
  EXPECT_NE(gone.err.find("gone.cedar"), std::string::npos) << gone.err;
}

}  // namespace
}  // namespace cedar::test
