// Issue 17, docs/cli.md "Streaming": `cedar make --stream` / `--memory-limit` writes the same
// bytes as the in-memory path (every example, every kind, random scenes, 1 and 2 threads, windows
// of a few chunks), leaves no temporary file when killed, refuses what it cannot stream, and —
// under the label `long` — streams the 4096³ test ball within its memory limit: the child's peak
// RSS (getrusage of the child) stays under the limit plus a stated constant.

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/io/mesh_io.hpp"
#include "support/cli_runner.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;
const std::string kExamples = std::string(CEDAR_SOURCE_DIR) + "/examples/";

struct Dir {
  fs::path path;
  Dir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("cedar_stream_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// Makes `scene` plainly and streamed (several windows: a 1-byte budget gives the smallest,
/// 2 chunks a thread — the case must have more chunks than that), and requires the same bytes.
void expect_same_bytes(const std::string& scene, const std::string& options, const Dir& dir) {
  SCOPED_TRACE(scene + " " + options);
  const std::string plain = dir.file("plain.cedar");
  ASSERT_EQ(run_cli("make " + scene + " " + options + " -o " + plain).status, 0);
  for (const int threads : {1, 2}) {
    const std::string streamed = dir.file("streamed.cedar");
    const CliResult r = run_cli("make " + scene + " " + options + " --stream --memory-limit 1 " +
                                "--threads " + std::to_string(threads) + " --json -o " + streamed);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"streamed\": true"), std::string::npos) << r.out;
    // One window would be the plain path in disguise: every case here must cut the image.
    EXPECT_GE(nlohmann::json::parse(r.out).value("windows", 0), 2) << r.out;
    EXPECT_EQ(bytes_of(streamed), bytes_of(plain)) << threads << " threads";
    if (threads == 2) continue;
    const CliResult automatic =
        run_cli("make " + scene + " " + options + " --memory-limit 1K --threads " +
                std::to_string(threads) + " --json -o " + streamed);
    ASSERT_EQ(automatic.status, 0) << automatic.err;
    EXPECT_NE(automatic.out.find("\"streamed\": true"), std::string::npos)
        << "a budget this small streams by itself";
    EXPECT_EQ(bytes_of(streamed), bytes_of(plain)) << threads << " threads, --memory-limit";
  }
  const std::vector<std::string> left = [&] {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir.path))
      if (e.path().filename().string().find(".tmp-") != std::string::npos)
        v.push_back(e.path().string());
    return v;
  }();
  EXPECT_TRUE(left.empty());
}

TEST(StreamMake, ExamplesGiveTheSameBytes) {
  const Dir dir;
  for (const char* scene : {"ball.json", "bracket.json", "csg.json", "tolerance.json"})
    expect_same_bytes(kExamples + scene, "--res 8", dir);
  expect_same_bytes(kExamples + "bracket.json", "--res 6 --kind tir", dir);
  expect_same_bytes(kExamples + "ball.json", "--res 10 --kind bir", dir);
  expect_same_bytes(kExamples + "ball.json", "--res 9 --bits 16", dir);
  expect_same_bytes(kExamples + "disk.json", "--res 40", dir);  // 2-D
}

TEST(StreamMake, RandomScenesGiveTheSameBytes) {
  auto rng = rng_for(1717);
  SCOPED_TRACE(seed_note());
  const Dir dir;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t k = 0; k < cases(3, 12); ++k) {
    const int balls = 1 + static_cast<int>(rng() % 4);
    std::string shapes;
    for (int b = 0; b < balls; ++b) {
      // Centres in [3, 8]³, radii ≤ 2: at least 2 from the domain's border, which certifies
      // the surround at every resolution below.
      shapes += std::string(b ? "," : "") + R"({"ball":{"center":[)" +
                std::to_string(3 + 5 * u(rng)) + "," + std::to_string(3 + 5 * u(rng)) + "," +
                std::to_string(3 + 5 * u(rng)) + R"(],"radius":)" +
                std::to_string(0.5 + 1.5 * u(rng)) + "}}";
    }
    const std::string scene = dir.file("scene.json");
    std::ofstream(scene) << R"({"dimension":3,"domain":{"min":[-1,-1,-1],"max":[13,12,11]},)"
                         << R"("shape":{"union":[)" << shapes << "]}}";
    const double res = 4 + 6 * u(rng);
    expect_same_bytes(scene, "--res " + std::to_string(res), dir);
  }
}

// Meshes (issue 13's inputs) stream through the scan conversion's chunk filter: the same bytes
// as the whole image, for every kind.
TEST(StreamMake, MeshesGiveTheSameBytes) {
  const Dir dir;
  const std::string bracket = kExamples + "bracket.stl";
  // Resolutions with several windows each (15, 8 and 8 at a 1-byte budget; at --res 3 the whole
  // bracket is 2 chunks, one window, and showed nothing).
  expect_same_bytes(bracket, "--res 8", dir);
  expect_same_bytes(bracket, "--res 6 --kind tir", dir);
  expect_same_bytes(bracket, "--res 6 --kind bir", dir);
}

// A thickened mesh is made by the hierarchical path, whose chunks are independent: window by
// window (2 to 5 windows here) it gives the same bytes, each window computing only its chunks;
// an open surface too.
TEST(StreamMake, ThickenedMeshesGiveTheSameBytes) {
  const Dir dir;
  const std::string bracket = kExamples + "bracket.stl";
  expect_same_bytes(bracket, "--res 5 --thicken 0.5", dir);
  expect_same_bytes(bracket, "--res 4 --thicken 0.25 --kind tir", dir);
  expect_same_bytes(bracket, "--res 4 --thicken 0.25 --kind bir", dir);
  // An open cap (three faces of a pyramid): allowed only with --thicken.
  const std::string cap = dir.file("cap.stl");
  {
    Mesh<3> m;
    m.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {5, 5, 3}};
    m.simplices = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}};
    write_mesh(cap, m);
  }
  expect_same_bytes(cap, "--res 16 --thicken 0.5", dir);
}

TEST(StreamMake, RefusesWhatItCannotStream) {
  const Dir dir;
  const std::string ball = kExamples + "ball.json";
  CliResult r = run_cli("make " + ball + " --res 4 --stream -o " + dir.file("b.nrrd"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--stream writes .cedar files only"), std::string::npos) << r.err;
  r = run_cli("make " + ball + " --res 4 --stream --format-version 1 -o " + dir.file("b.cedar"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--stream writes format version 2"), std::string::npos) << r.err;
  for (const char* bad : {"lots", "-5G", "0", "3X", "1e30"}) {
    r = run_cli("make " + ball + " --res 4 --memory-limit " + std::string(bad) + " -o " +
                dir.file("b.cedar"));
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_NE(r.err.find("--memory-limit: must be a size"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir.file("b.cedar")));
  EXPECT_FALSE(fs::exists(dir.file("b.nrrd")));
}

TEST(StreamMake, FormatVersionOneStillWritesVersionOne) {
  const Dir dir;
  const std::string out = dir.file("v1.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 4 --format-version 1 -o " + out).status,
            0);
  EXPECT_EQ(bytes_of(out)[10], '\x01');
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 4 -o " + out).status, 0);
  EXPECT_EQ(bytes_of(out)[10], '\x02');
  const CliResult r = run_cli("make " + kExamples + "ball.json --res 4 --format-version 1 -o " +
                              dir.file("k.nrrd"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("a format version is for .cedar files only"), std::string::npos) << r.err;
}

TEST(StreamMake, SignalDuringStreamingLeavesNoTemporary) {
  const Dir dir;
  const std::string out = dir.file("big.cedar");
  // Started in the background and terminated once its temporary file exists (or it finished).
  const std::string script = "( " + std::string(CEDAR_CLI_PATH) + " make " + kExamples +
                             "ball.json --res 48 --stream --memory-limit 1 -o " + out +
                             " >/dev/null 2>&1 & p=$!; while kill -0 $p 2>/dev/null && ! ls -a " +
                             dir.path.string() +
                             " | grep -q tmp- ; do :; done; kill -TERM $p 2>/dev/null; wait $p )";
  (void)run_cli("--version >/dev/null; " + script);
  for (const auto& e : fs::directory_iterator(dir.path))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

// The thin-band warning (SPEC §7: δ < σ√n will not mesh watertight) depends on δ and σ only, so a
// streamed make prints exactly what the in-memory make prints: the warning for δ = σ (2-D and
// 3-D, given as --delta-cells and as --delta), none for the default δ = 2σ.
TEST(StreamMake, WarnsOfAThinBandAsTheInMemoryMakeDoes) {
  const Dir dir;
  const std::string out = dir.file("w.cedar");
  const struct {
    std::string scene, options;
    bool thin;
  } cases[] = {{"ball.json", "--res 6 --delta-cells 1", true},
               {"ball.json", "--res 6 --delta 0.2", true},         // σ√3 = 0.289 > 0.2
               {"disk.json", "--res 20 --delta-cells 1.4", true},  // 1.4 < √2
               {"disk.json", "--res 20 --delta-cells 1.5", false},
               {"ball.json", "--res 6", false}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.scene + " " + c.options);
    const std::string make = "make " + kExamples + c.scene + " " + c.options + " -o " + out;
    const CliResult plain = run_cli(make);
    ASSERT_EQ(plain.status, 0) << plain.err;
    EXPECT_EQ(plain.err.find("cedar: warning: " + out + ": delta ") != std::string::npos, c.thin)
        << plain.err;
    for (const char* how : {" --stream", " --memory-limit 1K", " --stream --memory-limit 1"}) {
      const CliResult streamed = run_cli(make + how);
      ASSERT_EQ(streamed.status, 0) << streamed.err;
      EXPECT_EQ(streamed.err, plain.err) << how;
    }
  }
}

// Issue 17 "Bounded memory": the 4096³ ball (1/σ = 256) streamed with --memory-limit 512M. The
// child's peak RSS must stay under the limit plus 160 MiB: the process before any image (the
// binary, oneTBB, the scene; about 40 MB, `cedar make --res 4` peaks at 40 MB), each window's
// grid bookkeeping of 16 bytes a chunk (4 MiB here) and the index of 32 bytes a chunk (8 MiB),
// and allocator slack. Label `long` (CEDAR_TEST_FULL=1): it computes 1.6e8 band cells.
TEST(StreamMake, LargeBallStaysWithinTheMemoryLimit) {
  if (!full_run()) GTEST_SKIP() << "long: runs with CEDAR_TEST_FULL=1 (ctest -L long)";
  const Dir dir;
  const std::string out = dir.file("big.cedar");
  const pid_t child = ::fork();
  if (child == 0) {
    const std::string cli = CEDAR_CLI_PATH;
    const std::string scene = kExamples + "ball.json";
    ::execl(cli.c_str(), cli.c_str(), "make", scene.c_str(), "--res", "256", "--stream",
            "--memory-limit", "512M", "--threads", "2", "-o", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  struct rusage usage {};
  ASSERT_EQ(::wait4(child, &status, 0, &usage), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  const double peak_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is KiB
  std::printf("peak RSS %.1f MiB for a %.1f MiB file\n", peak_mib,
              static_cast<double>(fs::file_size(out)) / (1024.0 * 1024.0));
  EXPECT_LE(peak_mib, 512.0 + 160.0);
  const CliResult info = run_cli("info " + out + " --json");
  EXPECT_EQ(info.status, 0) << info.err;
}

}  // namespace
}  // namespace cedar::test
