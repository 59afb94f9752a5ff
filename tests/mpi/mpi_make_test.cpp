// Issue 17 item 3 (docs/mpi.md): `mpirun -n P cedar-mpi make …` writes the bytes `cedar make …`
// writes, for P = 1, 2, 3 — on the examples (bracket at --res 16 is the acceptance), on
// seeded random scenes in 2-D and 3-D, on frames with fewer chunks than ranks, and on meshes
// (closed, thickened, open thickened); an error on the ranks reaches the user once, with a non-zero
// exit and no output file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "cedar/io/mesh_io.hpp"
#include "oracles/random_scene.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

const std::string kExamples = std::string(CEDAR_SOURCE_DIR) + "/examples/";

CliResult cedar_mpi(int ranks, const std::string& args) {
  return run_shell(std::string(CEDAR_MPIRUN) + " --oversubscribe -n " + std::to_string(ranks) +
                   " " + CEDAR_MPI_PATH + " " + args);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t k = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++k;
  return k;
}

// `cedar make SCENE ARGS -o a` and, for P = 1, 2, 3, `mpirun -n P cedar-mpi make SCENE ARGS -o b`:
// same exit status, and when it succeeds, the same bytes.
void expect_same_bytes(const TempDir& dir, const std::string& scene, const std::string& args,
                       const std::string& ext = ".cedar") {
  const std::string want = dir.file("plain" + ext);
  const CliResult plain = run_cli("make " + scene + " " + args + " -o " + want);
  ASSERT_EQ(plain.status, 0) << plain.err;
  const std::string expected = slurp_file(want);
  ASSERT_FALSE(expected.empty());
  for (const int ranks : {1, 2, 3}) {
    SCOPED_TRACE("P = " + std::to_string(ranks) + ", make " + scene + " " + args);
    const std::string got = dir.file("mpi" + std::to_string(ranks) + ext);
    const CliResult r = cedar_mpi(ranks, "make " + scene + " " + args + " -o " + got);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(slurp_file(got) == expected) << "the files differ";
    // One report (rank 0's), the one cedar prints but for the name of the file.
    EXPECT_EQ(count(r.out, "wrote "), 1u) << r.out;
    EXPECT_EQ(r.err, plain.err);
  }
}

TEST(MpiMake, BracketAtRes16IsCmpIdentical) {  // the acceptance test
  TempDir dir("cedar_mpi");
  expect_same_bytes(dir, kExamples + "bracket.json", "--res 16");
}

TEST(MpiMake, ExamplesOfEveryKindAreIdentical) {
  TempDir dir("cedar_mpi");
  expect_same_bytes(dir, kExamples + "ball.json", "--res 8");
  expect_same_bytes(dir, kExamples + "csg.json", "--res 8 --bits 12");
  expect_same_bytes(dir, kExamples + "disk.json", "--res 32");  // 2-D
  expect_same_bytes(dir, kExamples + "bracket.json", "--res 8 --kind tir");
  expect_same_bytes(dir, kExamples + "ball.json", "--res 8 --kind bir");
  expect_same_bytes(dir, kExamples + "ball.json", "--res 8 --threads 1", ".nrrd");
  // Version 1 (one zstd frame): rank 0 installs the chunks and writes the image (wire chunks).
  expect_same_bytes(dir, kExamples + "ball.json", "--res 8 --format-version 1");
}

// A streamed make is split too, window by window (windows of 2 chunks with --threads 1 and a
// budget below any window: with P = 3 some ranks own no chunk of a window).
TEST(MpiMake, StreamedMakesAreIdentical) {
  TempDir dir("cedar_mpi");
  expect_same_bytes(dir, kExamples + "bracket.json", "--res 16 --stream --memory-limit 1M");
  expect_same_bytes(dir, kExamples + "ball.json",
                    "--res 8 --kind tir --threads 1 --stream --memory-limit 1M");
  expect_same_bytes(dir, kExamples + "disk.json", "--res 64 --threads 1 --memory-limit 1K");
  // The report is cedar's: the same windows, dense tiles and largest window in memory.
  const std::string scene = kExamples +
                            "bracket.json --res 12 --threads 1 --stream "
                            "--memory-limit 1M --json -o " +
                            dir.file("s.cedar");
  const CliResult plain = run_cli("make " + scene);
  ASSERT_EQ(plain.status, 0) << plain.err;
  const CliResult r = cedar_mpi(3, "make " + scene);
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json want = nlohmann::json::parse(plain.out), got = nlohmann::json::parse(r.out);
  EXPECT_TRUE(want["streamed"].get<bool>());
  EXPECT_GT(want["windows"].get<std::int64_t>(), 3);
  want.erase("seconds");
  got.erase("seconds");
  EXPECT_EQ(got, want);
}

// The statistics of the ranks add up: --json reports what cedar reports (but the time).
// Thickened meshes (docs/mpi.md: a mesh is made on rank 0 alone, as cedar makes it; the closed
// bracket is in OtherCommandsRunOnRankZeroAlone): the bracket thickened as a TIR, and an open cap
// thickened and streamed in windows, give cedar make's bytes for P = 1, 2, 3.
TEST(MpiMake, ThickenedMeshesAreIdentical) {
  TempDir dir("cedar_mpi");
  expect_same_bytes(dir, kExamples + "bracket.stl", "--res 4 --thicken 0.25 --kind tir");
  const std::string cap = dir.file("cap.stl");
  Mesh<3> m;  // three faces of a pyramid: open, so allowed only with --thicken
  m.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {5, 5, 3}};
  m.simplices = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}};
  write_mesh(cap, m);
  expect_same_bytes(dir, cap, "--res 12 --thicken 0.5 --stream --memory-limit 1M");
}

TEST(MpiMake, JsonReportSumsTheRanksStatistics) {
  TempDir dir("cedar_mpi");
  const std::string scene = kExamples + "bracket.json";
  const CliResult plain = run_cli("make " + scene + " --res 12 --json -o " + dir.file("a.cedar"));
  ASSERT_EQ(plain.status, 0) << plain.err;
  const CliResult r = cedar_mpi(3, "make " + scene + " --res 12 --json -o " + dir.file("a.cedar"));
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json want = nlohmann::json::parse(plain.out), got = nlohmann::json::parse(r.out);
  EXPECT_GT(want["cell_evaluations"].get<std::int64_t>(), 0);
  want.erase("seconds");
  got.erase("seconds");
  EXPECT_EQ(got, want);
}

// Seeded random CSG scenes (domain [0, 16]^n): at --res 8 a 3-D frame has 2 x 2 x 2 chunks and a
// 2-D one 2 x 2; at --res 2 and 4 a single chunk, fewer than P = 2, 3.
template <int n>
void random_scenes(std::uint64_t salt, std::size_t scenes, const std::string& res,
                   const std::string& extra = "") {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  TempDir dir("cedar_mpi");
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
    SCOPED_TRACE(scene.dump());
    const std::string path = dir.file("scene.json");
    std::ofstream(path) << scene.dump();
    // Both programs must agree on failures too (a scene whose surround cannot be certified).
    const CliResult plain =
        run_cli("make " + path + " --res " + res + extra + " -o " + dir.file("a.cedar"));
    if (plain.status != 0) {
      const CliResult r =
          cedar_mpi(2, "make " + path + " --res " + res + extra + " -o " + dir.file("b.cedar"));
      EXPECT_EQ(r.status, plain.status) << r.err;
      EXPECT_FALSE(std::filesystem::exists(dir.file("b.cedar")));
      continue;
    }
    expect_same_bytes(dir, path, "--res " + res + extra);
  }
}

TEST(MpiMake, RandomScenes3D) {
  random_scenes<3>(1701, cases(3, 12), "8");
}
TEST(MpiMake, RandomScenes2D) {
  random_scenes<2>(1702, cases(3, 12), "16");
}
TEST(MpiMake, RandomScenesStreamed3D) {  // windows of 2 of the 8 chunks
  random_scenes<3>(1704, cases(2, 8), "8", " --threads 1 --stream --memory-limit 1M");
}
TEST(MpiMake, RandomScenesWithFewerChunksThanRanks) {
  random_scenes<3>(1703, cases(2, 6), "2");
}

TEST(MpiMake, BadSceneFailsOnceWithoutOutput) {
  TempDir dir("cedar_mpi");
  const std::string out = dir.file("bad.cedar");
  for (const std::string bad : {"negative_radius.json", "malformed_json.json"}) {
    const CliResult r = cedar_mpi(2, "make " + kExamples + "bad/" + bad + " --res 8 -o " + out);
    EXPECT_NE(r.status, 0);
    EXPECT_EQ(count(r.err, "cedar-mpi: error: "), 1u) << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;  // it names the file
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // A usage error: status 2, once.
  const CliResult u = cedar_mpi(3, "make " + kExamples + "ball.json -o " + out);
  EXPECT_EQ(u.status, 2) << u.err;
  EXPECT_EQ(count(u.err, "cedar-mpi: error: "), 1u) << u.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// Failures of another rank than 0, provoked by giving the ranks different arguments (mpirun's
// MPMD form "-n 1 A : -n 1 B"): reported once, as that rank's, with no output file.
TEST(MpiMake, AnotherRanksFailureIsReportedOnceWithoutOutput) {
  TempDir dir("cedar_mpi");
  const std::string out = dir.file("k.cedar");
  const auto two = [&](const std::string& args0, const std::string& args1) {
    return run_shell(std::string(CEDAR_MPIRUN) + " --oversubscribe -n 1 " + CEDAR_MPI_PATH +
                     " make " + args0 + " -o " + out + " : -n 1 " + CEDAR_MPI_PATH + " make " +
                     args1 + " -o " + out);
  };
  const std::string ball = kExamples + "ball.json --res 8";
  // Rank 1 fails before it rasterises: its end message comes in place of its chunks.
  const CliResult bad = two(ball, kExamples + "bad/negative_radius.json --res 8");
  EXPECT_EQ(bad.status, 1) << bad.err;
  EXPECT_EQ(count(bad.err, "cedar-mpi: error: "), 1u) << bad.err;
  EXPECT_NE(bad.err.find("cedar-mpi: error: rank 1: " + kExamples + "bad/negative_radius.json: "),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // Rank 1 rasterises another image: rank 0 refuses it by the header it would have (a .cedar of
  // version 2: the ranks send compressed chunks after the image's identity, docs/mpi.md) or by
  // its chunks (another format: here the first one's index).
  const CliResult other = two(ball, kExamples + "bracket.json --res 8");
  EXPECT_EQ(other.status, 1) << other.err;
  EXPECT_EQ(count(other.err, "cedar-mpi: error: "), 1u) << other.err;
  EXPECT_NE(other.err.find("cedar-mpi: error: rank 1: rasterises another image than rank 0"
                           ": header.origin differs (do all ranks read the same scene?)"),
            std::string::npos)
      << other.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  const std::string nrrd = dir.file("k.nrrd");
  const CliResult other_nrrd =
      run_shell(std::string(CEDAR_MPIRUN) + " --oversubscribe -n 1 " + CEDAR_MPI_PATH + " make " +
                ball + " -o " + nrrd + " : -n 1 " + CEDAR_MPI_PATH + " make " + kExamples +
                "bracket.json --res 8 -o " + nrrd);
  EXPECT_EQ(other_nrrd.status, 1) << other_nrrd.err;
  EXPECT_EQ(count(other_nrrd.err, "cedar-mpi: error: "), 1u) << other_nrrd.err;
  EXPECT_NE(other_nrrd.err.find("cedar-mpi: error: rank 1: chunk message: chunk: "),
            std::string::npos)
      << other_nrrd.err;
  EXPECT_FALSE(std::filesystem::exists(nrrd));
  // The same scene in another kind: the header's kind differs.
  const CliResult kind = two(ball, ball + " --kind tir");
  EXPECT_EQ(kind.status, 1) << kind.err;
  EXPECT_NE(kind.err.find("rank 1: rasterises another image than rank 0: header.kind differs "),
            std::string::npos)
      << kind.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  const CliResult coarse = two(ball, kExamples + "ball.json --res 4");
  EXPECT_EQ(coarse.status, 1) << coarse.err;
  EXPECT_EQ(count(coarse.err, "cedar-mpi: error: "), 1u) << coarse.err;
  EXPECT_NE(coarse.err.find("(do all ranks read the same scene?)"), std::string::npos)
      << coarse.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

// Other commands run on rank 0 alone: one report, the one cedar prints.
TEST(MpiMake, OtherCommandsRunOnRankZeroAlone) {
  TempDir dir("cedar_mpi");
  const std::string image = dir.file("ball.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 8 -o " + image).status, 0);
  const CliResult plain = run_cli("info " + image);
  const CliResult r = cedar_mpi(2, "info " + image);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, plain.out);
  // A mesh input is made by rank 0 alone: the same bytes.
  expect_same_bytes(dir, kExamples + "bracket.stl", "--res 4");
}

}  // namespace
}  // namespace cedar::test
