// The command line (DESIGN "Reliability"): exit codes, "cedar: error: …" messages, outputs.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "support/cli_runner.hpp"

namespace {

using Result = cedar::test::CliResult;

// Runs the cedar binary with arguments (a shell fragment), capturing stdout and stderr.
Result cedar(const std::string& args) {
  return cedar::test::run_cli(args);
}

const std::string kExamples = std::string(CEDAR_SOURCE_DIR) + "/examples/";

TEST(Cli, VersionAndHelp) {
  const Result v = cedar("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_EQ(v.out.rfind("cedar ", 0), 0u) << v.out;
  const Result h = cedar("--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("scene"), std::string::npos) << h.out;
}

TEST(Cli, SceneOfTheBallPrintsTreeAndBounds) {
  const Result r = cedar("scene " + kExamples + "ball.json");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("dimension  3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bounds     [3, 13] x [3, 13] x [3, 13]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ball center (8, 8, 8) radius 5  [exact]"), std::string::npos) << r.out;
}

TEST(Cli, SceneJsonIsOneObject) {
  const Result r = cedar("scene --json " + kExamples + "bracket.json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dimension"], 3);
  EXPECT_EQ(j["bounds"]["kind"], "bounded");
  EXPECT_EQ(j["bounds"]["min"][0], 3.0);
  EXPECT_EQ(j["exact"], false);
  EXPECT_NE(j["tree"].get<std::string>().find("difference"), std::string::npos);
  EXPECT_EQ(j["expect"], nlohmann::json::parse(R"({"components": 1, "cavities": 0, "genus": 3})"));
}

TEST(Cli, EveryBadSceneExitsNonZeroNamingFileAndPath) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kExamples + "bad")) {
    const Result r = cedar("scene " + e.path().string());
    SCOPED_TRACE(e.path().string());
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("cedar: error: " + e.path().string() + ":", 0), 0u) << r.err;
    ++n;
  }
  EXPECT_GE(n, 10u);
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(cedar("").status, 2);
  EXPECT_EQ(cedar("frobnicate").status, 2);
  const Result r = cedar("scene");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("cedar: error: ", 0), 0u) << r.err;
  // docs/cli.md "Messages": an unknown option names it and suggests the nearest, also before
  // any command (where CLI11 alone said only "A subcommand is required").
  for (const char* args : {"--verison", "--verison scene x.json", "--versoin=1"}) {
    const Result u = cedar(args);
    EXPECT_EQ(u.status, 2) << args;
    EXPECT_NE(u.err.find("unknown option --ver"), std::string::npos) << args << ": " << u.err;
    EXPECT_NE(u.err.find("did you mean --version?"), std::string::npos) << args << ": " << u.err;
  }
  const Result far = cedar("--frobnicate");
  EXPECT_EQ(far.status, 2);
  EXPECT_NE(far.err.find("unknown option --frobnicate\n"), std::string::npos) << far.err;
  // "--" is the end of the options, not an unknown option.
  for (const char* args : {"--", "-- scene x.json"}) {
    const Result end = cedar(args);
    EXPECT_EQ(end.status, 2) << args;
    EXPECT_EQ(end.err.find("unknown option"), std::string::npos) << args << ": " << end.err;
  }
}

}  // namespace

// ---- make / info / dump (SPEC §4, §9) ---------------------------------------------------------

#include "cedar/cdr.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/image_checks.hpp"
#include "support/test_support.hpp"

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("cedar_cli_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// The image a dump describes, as a frame and a value lookup (surround outside).
template <int n>
struct Dumped {
  cedar::Frame<n> frame;
  cedar::Quant quant;
  std::int32_t surround;
  std::vector<std::int32_t> values;
  std::int32_t value(const cedar::Index<n>& p) const {
    if (!frame.contains(p)) return surround;
    std::int64_t k = 0;
    for (int i = n - 1; i >= 0; --i) k = k * frame.size[i] + p[i];
    return values[static_cast<std::size_t>(k)];
  }
};

template <int n>
Dumped<n> parse_dump(const nlohmann::json& j) {
  Dumped<n> d;
  cedar::Vec<n> origin;
  cedar::Index<n> size;
  for (int i = 0; i < n; ++i) {
    origin[i] = j["origin"][static_cast<std::size_t>(i)];
    size[i] = j["size"][static_cast<std::size_t>(i)];
  }
  d.frame = cedar::Frame<n>::make(j["sigma"], origin, size);
  if (!j["m"].is_null())
    d.quant = cedar::Quant::make(j["gamma"], j["m"], cedar::Quant::bits_for(j["m"]));
  d.surround = j["surround"];
  d.values = j["values"].get<std::vector<std::int32_t>>();
  return d;
}

// Every image made by `cedar make` from the analytic examples passes the cell-by-cell validity
// checks when read back through `cedar dump`.
template <int n>
void check_dumped(const std::string& scene_file, const std::string& kind, const std::string& res) {
  SCOPED_TRACE(scene_file + " " + kind + " --res " + res);
  const std::string out = temp_path(kind + ".cedar");
  const Result made =
      cedar("make " + kExamples + scene_file + " --kind " + kind + " --res " + res + " -o " + out);
  ASSERT_EQ(made.status, 0) << made.err;
  EXPECT_NE(made.out.find("wrote " + out), std::string::npos) << made.out;
  const Result dumped = cedar("dump --json " + out);
  ASSERT_EQ(dumped.status, 0) << dumped.err;
  const auto j = nlohmann::json::parse(dumped.out);
  EXPECT_EQ(j["kind"], kind);
  const Dumped<n> d = parse_dump<n>(j);
  const std::function<std::int32_t(const cedar::Index<n>&)> value = [&d](const cedar::Index<n>& p) {
    return d.value(p);
  };
  std::ifstream in(kExamples + scene_file);
  const auto scene = nlohmann::json::parse(in);
  auto rng = cedar::test::rng_for(7);
  // A tolerance scene: every member must be satisfied; three are checked.
  for (int member = 0; member < 3; ++member) {
    const cedar::oracle::Oracle exact(cedar::oracle::instantiate(scene["shape"], n, rng), n);
    cedar::test::CheckReport r;
    if (kind == "cdr") r = cedar::test::check_cdr_exact<n>(d.frame, d.quant, value, exact);
    if (kind == "tir") r = cedar::test::check_tir<n>(d.frame, value, exact, nullptr, rng);
    const bool tolerances = scene_file == "tolerance.json";
    if (kind == "bir") r = cedar::test::check_bir_exact<n>(d.frame, value, exact, 1, !tolerances);
    EXPECT_EQ(r.violated, 0u) << r.first;
    EXPECT_GT(r.checked, 0u);
  }
  std::filesystem::remove(out);
}

TEST(Cli, MadeImagesOfTheAnalyticExamplesAreValid) {
  for (const char* kind : {"cdr", "tir", "bir"}) {
    check_dumped<3>("ball.json", kind, "4");
    check_dumped<2>("disk.json", kind, "4");
    check_dumped<3>("tolerance.json", kind, "2");
  }
}

TEST(Cli, InfoDescribesTheFile) {
  const std::string out = temp_path("info.cedar");
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 8 -o " + out).status, 0);
  const Result r = cedar("info --json " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "cdr");
  EXPECT_EQ(j["n"], 3);
  EXPECT_EQ(j["size"][0], 128);
  EXPECT_EQ(j["m"], 127);
  EXPECT_EQ(j["bits"], 8);
  EXPECT_EQ(j["surround"], 127);
  EXPECT_EQ(j["tiles"]["uniform"].get<std::int64_t>() + j["tiles"]["dense"].get<std::int64_t>(),
            16 * 16 * 16);
  EXPECT_GT(j["bytes_on_disk"].get<std::int64_t>(), 0);
  EXPECT_LT(j["bytes_on_disk"].get<std::int64_t>(), j["bytes_in_memory"].get<std::int64_t>());
  std::int64_t total = 0;
  for (const auto& [v, count] : j["histogram"].items()) total += count.get<std::int64_t>();
  EXPECT_EQ(total, 128 * 128 * 128);
  const Result text = cedar("info " + out);
  EXPECT_NE(text.out.find("quant      gamma"), std::string::npos) << text.out;
  std::filesystem::remove(out);
}

TEST(Cli, MakeAndDumpErrors) {
  const std::string out = temp_path("err.cedar");
  EXPECT_EQ(cedar("make " + kExamples + "ball.json -o " + out).status, 2);  // no --res / --sigma
  EXPECT_EQ(cedar("make " + kExamples + "ball.json --res 4 --sigma 1 -o " + out).status, 2);
  EXPECT_EQ(cedar("make " + kExamples + "ball.json --kind tir --bits 4 --res 4 -o " + out).status,
            2);
  EXPECT_EQ(cedar("make " + kExamples + "ball.json --bits 40 --res 4 -o " + out).status, 2);
  // A scene whose domain leaves no room for the surround's claim.
  const std::string scene = temp_path("tight.json");
  std::ofstream(scene)
      << R"({"dimension": 2, "domain": {"min": [0, 0], "max": [10, 10]}, "shape": {"ball": {"center": [5, 5], "radius": 4.9}}})";
  const Result r = cedar("make " + scene + " --res 4 -o " + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("cannot certify the value of the cells outside the domain"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << "a failed make must not leave an output file";
  // dump refuses big images and needs --json.
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 16 --kind bir -o " + out).status, 0);
  EXPECT_EQ(cedar("dump " + out).status, 2);
  std::ofstream(scene)
      << R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]}, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";
  ASSERT_EQ(cedar("make " + scene + " --res 16 -o " + out).status, 0);  // 256³ = 1.7e7 cells
  const Result big = cedar("dump --json " + out);
  EXPECT_EQ(big.status, 1);
  EXPECT_NE(big.err.find("refuses images over 10000000 cells"), std::string::npos) << big.err;
  std::filesystem::remove(out);
  std::filesystem::remove(scene);
}

}  // namespace

// ---- check (SPEC §5) ---------------------------------------------------------------------------

#include "cedar/convert.hpp"
#include "cedar/io/native.hpp"
#include "cedar/scene.hpp"

namespace {

TEST(Cli, CheckAcceptsWhatMakeProduced) {
  const std::string out = temp_path("check.cedar");
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 8 -o " + out).status, 0);
  const Result r = cedar("check " + out + " --shape " + kExamples + "ball.json --json");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* property : {"consistent", "maximal", "correct", "tight"}) {
    ASSERT_TRUE(j.contains(property)) << property;
    for (const char* field : {"checked", "violated", "undecided"})
      EXPECT_TRUE(j[property].contains(field));
  }
  EXPECT_EQ(j["correct"]["violated"], 0);
  EXPECT_EQ(j["correct"]["undecided"], 0);
  EXPECT_EQ(j["consistent"]["violated"], 0);
  EXPECT_EQ(j["tight"]["violated"], 0);
  EXPECT_GT(j["maximal"]["improvable"].get<std::int64_t>(), 0);  // reported, not a failure
  // Without --shape: only the intrinsic checks.
  const auto intrinsic = nlohmann::json::parse(cedar("check --json " + out).out);
  EXPECT_TRUE(intrinsic.contains("consistent"));
  EXPECT_FALSE(intrinsic.contains("correct"));
  std::filesystem::remove(out);
}

TEST(Cli, CheckFailsOnABrokenImage) {
  const auto scene = cedar::parse_scene_as<2>(
      R"({"dimension": 2, "domain": {"min": [0, 0], "max": [16, 16]}, "shape": {"ball": {"center": [8, 8], "radius": 5}}})",
      "disk");
  cedar::Cdr<2> k = cedar::to_cdr<2>(scene.shape, cedar::frame_covering<2>(*scene.domain, 1.0),
                                     cedar::Quant::from_delta(2.0, 8));
  const cedar::Index<2> p{{3, 8}};
  k.grid.set(p, -k.value(p));  // a flipped sign
  const std::string out = temp_path("broken.cedar"), disk = temp_path("disk.json");
  cedar::write_native(out, k);
  std::ofstream(disk) << R"({"dimension": 2, "shape": {"ball": {"center": [8, 8], "radius": 5}}})";
  const Result r = cedar("check " + out + " --shape " + disk);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("FAILED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cell (3, 8)"), std::string::npos) << r.out;
  const auto broken = nlohmann::json::parse(cedar("check --json " + out + " --shape " + disk).out);
  EXPECT_EQ(broken["correct"]["violated"], 1);
  EXPECT_EQ(broken["correct"]["undecided"], 0);
  // --threads T: the same report, worst cells and all, for any thread count (as make and mesh).
  for (const char* t : {"1", "3"}) {
    const Result r_t = cedar("check --json " + out + " --shape " + disk + " --threads " + t);
    EXPECT_EQ(r_t.status, 1) << t;
    EXPECT_EQ(nlohmann::json::parse(r_t.out), broken) << "--threads " << t;
  }
  EXPECT_EQ(cedar("check " + out + " --threads -1").status, 2);
  EXPECT_EQ(cedar("check " + out).status, 1);  // inconsistent on its own
  // A scene of another dimension, and a non-CDR image, are errors.
  EXPECT_EQ(cedar("check " + out + " --shape " + kExamples + "ball.json").status, 1);
  ASSERT_EQ(cedar("make " + disk + " --res 1 --kind tir -o " + out).status, 0);
  const Result tir = cedar("check " + out);
  EXPECT_EQ(tir.status, 1);
  EXPECT_NE(tir.err.find("holds a tir"), std::string::npos) << tir.err;
  std::filesystem::remove(out);
  std::filesystem::remove(disk);
}

// Issue 18, item 7: undecided is never a pass. An image whose only claim (the surround's) the
// shape's bounding box cannot certify — all cells 0, surround +m, a disk touching the domain's
// border — has its correctness decided for no claim at all: the check must fail and say so.
TEST(Cli, CheckFailsWhenCorrectnessDecidesNothing) {
  cedar::Cdr<2> k;
  k.frame = cedar::Frame<2>::make(1.0, cedar::Vec<2>{}, cedar::Index<2>{{16, 16}});
  k.quant = cedar::Quant::from_delta(2.0, 8);
  k.surround = k.quant.m;
  k.grid = cedar::Grid<2>(k.frame.size, cedar::Grid<2>::width_for(k.quant.m), 0);
  const std::string out = temp_path("undecided.cedar"), disk = temp_path("touching.json");
  cedar::write_native(out, k);
  std::ofstream(disk) << R"({"dimension": 2, "shape": {"ball": {"center": [8, 8], "radius": 8}}})";
  const Result r = cedar("check --json " + out + " --shape " + disk);
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("decided none of the image's 1 claims"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["correct"]["checked"], 1);
  EXPECT_EQ(j["correct"]["violated"], 0);
  EXPECT_EQ(j["correct"]["undecided"], 1);
  EXPECT_EQ(j["consistent"]["violated"], 0);
  EXPECT_EQ(j["consistent"]["undecided"], 0);
  // Without --shape nothing is claimed against a shape: consistency alone decides (and passes).
  EXPECT_EQ(cedar("check " + out).status, 0);
  std::filesystem::remove(out);
  std::filesystem::remove(disk);
}

}  // namespace

// ---- convert (SPEC §6) -------------------------------------------------------------------------

namespace {

nlohmann::json check_json(const std::string& file, const std::string& scene) {
  const Result r = cedar("check --json " + file + (scene.empty() ? "" : " --shape " + scene));
  return nlohmann::json::parse(r.out);
}

TEST(Cli, TirCoarsenedToCdrIsCorrectForTheScene) {
  // Issue acceptance: make --kind tir --res 32, convert --to cdr --coarsen 4, check --shape.
  const std::string tir = temp_path("conv-tir.cedar"), cdr = temp_path("conv-cdr.cedar");
  const std::string ball = kExamples + "ball.json";
  ASSERT_EQ(cedar("make " + ball + " --kind tir --res 32 -o " + tir).status, 0);
  const Result c = cedar("convert " + tir + " --to cdr --coarsen 4 -o " + cdr);
  ASSERT_EQ(c.status, 0) << c.err;
  const Result r = cedar("check " + cdr + " --shape " + ball + " --json");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["consistent"]["violated"], 0);
  EXPECT_EQ(j["correct"]["violated"], 0);
  EXPECT_EQ(j["correct"]["undecided"], 0);
  EXPECT_GT(j["tight"]["violated"].get<std::int64_t>(), 0);  // it knows the TIR, not the ball
  // ... and tightness fails the check only on request.
  EXPECT_EQ(cedar("check " + cdr + " --shape " + ball + " --require-tight").status, 1);
  const auto info = nlohmann::json::parse(cedar("info --json " + cdr).out);
  EXPECT_DOUBLE_EQ(info["sigma"].get<double>(), 4.0 / 32);
  std::filesystem::remove(tir);
  std::filesystem::remove(cdr);
}

TEST(Cli, ConvertsAlongEveryDefinedPath) {
  const std::string ball = kExamples + "ball.json";
  const std::string cdr = temp_path("path-cdr.cedar"), tir = temp_path("path-tir.cedar"),
                    bir = temp_path("path-bir.cedar"), out = temp_path("path-out.cedar");
  ASSERT_EQ(cedar("make " + ball + " --res 4 -o " + cdr).status, 0);
  // CDR -> TIR (refined), TIR -> BIR, CDR -> BIR, BIR -> CDR, CDR -> CDR (new sigma, bits).
  ASSERT_EQ(cedar("convert " + cdr + " --to tir --refine 2 -o " + tir).status, 0);
  EXPECT_EQ(nlohmann::json::parse(cedar("info --json " + tir).out)["kind"], "tir");
  ASSERT_EQ(cedar("convert " + tir + " --to bir -o " + bir).status, 0);
  EXPECT_EQ(nlohmann::json::parse(cedar("info --json " + bir).out)["kind"], "bir");
  ASSERT_EQ(cedar("convert " + cdr + " --to bir -o " + out).status, 0);
  ASSERT_EQ(cedar("convert " + bir + " --to cdr --coarsen 2 -o " + out).status, 0);
  EXPECT_EQ(check_json(out, "")["consistent"]["violated"], 0);
  ASSERT_EQ(cedar("convert " + cdr + " --to cdr --sigma 0.2 --bits 4 -o " + out).status, 0);
  const auto info = nlohmann::json::parse(cedar("info --json " + out).out);
  EXPECT_DOUBLE_EQ(info["sigma"].get<double>(), 0.2);
  EXPECT_EQ(info["bits"], 4);
  const auto j = check_json(out, ball);
  EXPECT_EQ(j["consistent"]["violated"], 0);
  EXPECT_EQ(j["correct"]["violated"], 0);
  // Undefined paths and contradictory options are clear errors that write nothing.
  std::filesystem::remove(out);
  const Result no_path = cedar("convert " + bir + " --to tir -o " + out);
  EXPECT_EQ(no_path.status, 1);
  EXPECT_NE(no_path.err.find("no path from bir to tir"), std::string::npos) << no_path.err;
  EXPECT_NE(cedar("convert " + tir + " --to cdr --refine 2 -o " + out).status, 0);
  EXPECT_EQ(cedar("convert " + cdr + " --to tir --bits 4 -o " + out).status, 2);
  EXPECT_EQ(cedar("convert " + cdr + " --to cdr --coarsen 2 --refine 2 -o " + out).status, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& f : {cdr, tir, bir}) std::filesystem::remove(f);
}

}  // namespace

// ---- .vdb and OpenVDB's 3-voxel band (issue 12) -------------------------------------------------

#if CEDAR_HAVE_OPENVDB
namespace {

// Writing a .vdb from a CDR whose band is under 3 voxels warns and says how to remake it; the
// remade CDR converts without a warning. (tests/validators/vdb_check_level_set_test.cpp shows
// that checkLevelSet agrees.)
TEST(Cli, ConvertToVdbWarnsBelowThreeVoxelsAndSaysHowToRemake) {
  const std::string k = temp_path("band.cedar"), vdb = temp_path("band.vdb");
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 8 -o " + k).status, 0);
  Result r = cedar("convert " + k + " -o " + vdb);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.rfind("cedar: warning: " + vdb +
                            ": the level set's band is 2 voxels (delta "
                            "0.25, sigma 0.125)",
                        0),
            0u)
      << r.err;
  EXPECT_NE(r.err.find("remake the CDR with --delta-cells 3"), std::string::npos) << r.err;
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 8 --delta-cells 3 -o " + k).status, 0);
  r = cedar("convert " + k + " -o " + vdb);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  // σ = 0.3: 3σ rounds below 3 voxels in float32, so the advice is the exact delta.
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --sigma 0.3 --delta-cells 3 -o " + k).status, 0);
  r = cedar("convert " + k + " -o " + vdb);
  EXPECT_NE(r.err.find("remake the CDR with --delta 0.9000000357627869 (3 sigma rounds below 3 "
                       "voxels in float32)"),
            std::string::npos)
      << r.err;
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --sigma 0.3 --delta 0.9000000357627869 -o " + k)
                .status,
            0);
  EXPECT_EQ(cedar("convert " + k + " -o " + vdb).err, "");
  std::filesystem::remove(k);
  std::filesystem::remove(vdb);
}

}  // namespace
#endif

// ---- mesh (SPEC §7, §9) -------------------------------------------------------------------------

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>
#include <vector>

#include "cedar/io/mesh_io.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"

namespace {

std::string slurp_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The ball as every image kind, meshed to every 3-D format, read back with the library's readers
// and checked independently of what the command printed.
TEST(Cli, MeshOfTheBallInEveryKindAndFormat) {
  const std::string ball = kExamples + "ball.json";
  const double exact = 4.0 / 3.0 * M_PI * 125.0;  // the ball's volume
  for (const char* kind : {"bir", "tir", "cdr"}) {
    const std::string image = temp_path(std::string("mesh-") + kind + ".cedar");
    ASSERT_EQ(cedar("make " + ball + " --kind " + kind + " --res 2 -o " + image).status, 0);
    cedar::Mesh<3> from_ply;
    for (const char* ext : {"ply", "obj", "stl"}) {
      SCOPED_TRACE(std::string(kind) + " -> " + ext);
      const std::string out = temp_path(std::string("mesh-") + kind + "." + ext);
      const Result r = cedar("mesh " + image + " -o " + out + " --json");
      ASSERT_EQ(r.status, 0) << r.out << r.err;
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_TRUE(j["closed"].get<bool>());
      EXPECT_TRUE(j["manifold"].get<bool>());
      EXPECT_TRUE(j["oriented"].get<bool>());
      EXPECT_EQ(j["degenerate"], 0);
      EXPECT_EQ(j["euler"], 2);  // a sphere
      const cedar::Mesh<3> m = cedar::read_mesh<3>(out);
      const cedar::MeshReport rep = cedar::check_mesh(m);
      EXPECT_EQ(static_cast<std::int64_t>(m.simplices.size()), j["simplices"].get<std::int64_t>());
      if (std::string(ext) == "ply") from_ply = m;
      if (std::string(ext) != "stl" || std::string(kind) == "cdr") {
        EXPECT_TRUE(rep.ok()) << (rep.problems.empty() ? "" : rep.problems.front());
        EXPECT_EQ(rep.euler, 2);
        EXPECT_EQ(static_cast<std::int64_t>(m.vertices.size()), j["vertices"].get<std::int64_t>());
      } else {
        // STL welds by coordinates, so the BIR extraction's duplicated vertices (where cells
        // touch along an edge, bir_to_mesh.cpp) merge again: the topology is not STL's to keep
        // (docs/decisions.md). The triangles are still those of the PLY file, corner by corner.
        ASSERT_EQ(m.simplices.size(), from_ply.simplices.size());
        for (std::size_t t = 0; t < m.simplices.size(); ++t)
          for (int k = 0; k < 3; ++k)
            ASSERT_EQ(m.vertices[m.simplices[t][k]], from_ply.vertices[from_ply.simplices[t][k]])
                << "triangle " << t;
      }
      EXPECT_NEAR(rep.volume, j["volume"].get<double>(), 1e-4 * exact);
      EXPECT_NEAR(rep.volume, exact, 0.15 * exact);  // σ = 0.5 against r = 5
      std::filesystem::remove(out);
    }
    std::filesystem::remove(image);
  }
}

TEST(Cli, MeshTextReportSelfIntersectionsAndWarnings) {
  const std::string ball = kExamples + "ball.json";
  const std::string cdr = temp_path("mesh-si.cedar"), out = temp_path("mesh-si.stl");
  ASSERT_EQ(cedar("make " + ball + " --res 2 -o " + cdr).status, 0);
  const Result r = cedar("mesh " + cdr + " -o " + out + " --self-intersections --threads 1");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("self-intersections 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nok\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  // Same bytes for any thread count.
  const std::string out2 = temp_path("mesh-si2.stl");
  ASSERT_EQ(cedar("mesh " + cdr + " -o " + out2 + " --threads 2").status, 0);
  EXPECT_EQ(slurp_file(out), slurp_file(out2));
  // δ < σ√3 warns (SPEC §7 saturation note) but still meshes.
  ASSERT_EQ(cedar("make " + ball + " --res 2 --delta 0.6 -o " + cdr).status, 0);
  const Result w = cedar("mesh " + cdr + " -o " + out);
  EXPECT_NE(w.err.find("cedar: warning: " + cdr + ": delta 0.6 < sigma*sqrt(3)"), std::string::npos)
      << w.err;
  for (const auto& f : {cdr, out, out2}) std::filesystem::remove(f);
}

// Issue 19: on more than one thread the file is written while the checks run. The same report and
// the same bytes for 1, 2 and all threads; --verbose names the phases on stderr, in order (and
// nothing else changes); a write that fails while the checks run still fails the command, names
// the file and prints no report.
TEST(Cli, MeshWritesWhileCheckingSameBytesAndPhases) {
  const std::string ball = kExamples + "ball.json";
  const std::string cdr = temp_path("mesh-phases.cedar");
  ASSERT_EQ(cedar("make " + ball + " --res 4 -o " + cdr).status, 0);
  std::string first_report, first_bytes;
  for (const int threads : {1, 2, 0}) {  // 0: all the machine has
    SCOPED_TRACE("threads " + std::to_string(threads));
    const std::string out = temp_path("mesh-phases-" + std::to_string(threads) + ".ply");
    const std::string t = " --threads " + std::to_string(threads);
    const Result r = cedar("mesh " + cdr + " -o " + out + " --json" + t);
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_EQ(r.err, "");
    const std::string bytes = slurp_file(out);
    const Result v = cedar("mesh " + cdr + " -o " + out + " --json --verbose" + t);
    ASSERT_EQ(v.status, 0) << v.out << v.err;
    EXPECT_EQ(v.out, r.out);
    EXPECT_EQ(slurp_file(out), bytes);
    std::vector<std::string> phases;
    std::istringstream lines(v.err);
    for (std::string line; std::getline(lines, line);) {
      ASSERT_EQ(line.rfind("cedar: mesh: ", 0), 0u) << line;
      ASSERT_NE(line.find(" s wall "), std::string::npos) << line;
      ASSERT_NE(line.find(" s cpu "), std::string::npos) << line;
      ASSERT_NE(line.find(" MB peak "), std::string::npos) << line;
      ASSERT_NE(line.find(" s system "), std::string::npos) << line;
      ASSERT_EQ(line.substr(line.size() - 7), " faults") << line;
      std::istringstream words(line.substr(13));
      std::string phase;
      words >> phase;
      phases.push_back(phase);
    }
    const std::vector<std::string> expected =
        threads == 1
            ? std::vector<std::string>{"read", "to_mesh", "write", "checks", "min_angle", "free"}
            : std::vector<std::string>{"read",      "to_mesh",    "checks",
                                       "min_angle", "write_wait", "free"};
    EXPECT_EQ(phases, expected) << v.err;
    if (threads == 1) {
      first_report = nlohmann::json::parse(r.out).dump();
      first_bytes = bytes;
    } else {
      auto j = nlohmann::json::parse(r.out);
      j["output"] = nlohmann::json::parse(first_report)["output"];
      EXPECT_EQ(j.dump(), first_report);
      EXPECT_EQ(bytes, first_bytes);
    }
    std::filesystem::remove(out);
  }
  const std::string nowhere = temp_path("mesh-phases-no-such-dir") + "/m.ply";
  const Result bad = cedar("mesh " + cdr + " -o " + nowhere + " --json --threads 2");
  EXPECT_EQ(bad.status, 1) << bad.out << bad.err;
  EXPECT_EQ(bad.out, "");
  EXPECT_NE(bad.err.find("cedar: error: " + nowhere + ": cannot write"), std::string::npos)
      << bad.err;
  std::filesystem::remove(cdr);
}

TEST(Cli, MeshOfTheDiskAsSvgAndPly) {
  const std::string disk = kExamples + "disk.json";
  for (const char* kind : {"bir", "cdr"}) {
    SCOPED_TRACE(kind);
    const std::string image = temp_path(std::string("disk-") + kind + ".cedar");
    const std::string svg = temp_path(std::string("disk-") + kind + ".svg");
    const std::string ply = temp_path(std::string("disk-") + kind + ".ply");
    ASSERT_EQ(cedar("make " + disk + " --kind " + kind + " --res 2 -o " + image).status, 0);
    const Result r = cedar("mesh " + image + " -o " + svg + " --grid --json");
    ASSERT_EQ(r.status, 0) << r.out << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_TRUE(j["closed"].get<bool>() && j["oriented"].get<bool>());
    EXPECT_NEAR(j["volume"].get<double>(), M_PI * 25, 0.1 * M_PI * 25);  // the disk's area
    const std::string text = slurp_file(svg);
    EXPECT_EQ(text.rfind("<?xml", 0), 0u);
    EXPECT_NE(text.find("<path class=\"contour\""), std::string::npos);
    EXPECT_NE(text.find("id=\"cells\""), std::string::npos);
    EXPECT_NE(text.find("</svg>\n"), std::string::npos);
    // One closed contour with as many points as the mesh has vertices.
    const std::size_t at = text.find("<path class=\"contour\" d=\"");
    const std::string d = text.substr(at, text.find("\"/>", at) - at);
    EXPECT_EQ(static_cast<std::int64_t>(std::count(d.begin(), d.end(), 'M') +
                                        std::count(d.begin(), d.end(), 'L')),
              j["vertices"].get<std::int64_t>());
    EXPECT_EQ(d.back(), 'Z');
    ASSERT_EQ(cedar("mesh " + image + " -o " + ply).status, 0);
    const cedar::MeshReport rep = cedar::check_mesh(cedar::read_mesh<2>(ply));
    EXPECT_TRUE(rep.ok()) << (rep.problems.empty() ? "" : rep.problems.front());
    for (const auto& f : {image, svg, ply}) std::filesystem::remove(f);
  }
}

// The complement of a ball: its interior reaches the surround, so the boundary is the sphere
// oriented inward and the enclosed volume is negative — written, reported, exit status 1.
TEST(Cli, MeshThatFailsItsChecksIsWrittenAndExitsOne) {
  const std::string scene = temp_path("mesh-hole.json"), image = temp_path("mesh-hole.cedar");
  const std::string out = temp_path("mesh-hole.obj");
  std::ofstream(scene) << R"({ "dimension": 3, "domain": { "min": [0, 0, 0], "max": [8, 8, 8] },
    "shape": { "complement": { "ball": { "center": [4, 4, 4], "radius": 2 } } } })";
  ASSERT_EQ(cedar("make " + scene + " --res 1 -o " + image).status, 0);
  const Result r = cedar("mesh " + image + " -o " + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("oriented    NO"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nFAILED\n"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find(out + ": the mesh fails its checks (it was written)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("oriented inward"), std::string::npos) << r.err;
  EXPECT_LT(cedar::check_mesh(cedar::read_mesh<3>(out)).volume, 0);
  for (const auto& f : {scene, image, out}) std::filesystem::remove(f);
}

TEST(Cli, MeshBadOutputsWriteNothing) {
  const std::string image = temp_path("mesh-bad.cedar");
  ASSERT_EQ(cedar("make " + kExamples + "ball.json --res 1 -o " + image).status, 0);
  for (const auto& [out, expected] : std::vector<std::pair<std::string, std::string>>{
           {temp_path("mesh-bad.xyz"), "unknown mesh file extension \".xyz\""},
           {temp_path("mesh-bad"), "unknown mesh file extension (none)"},
           {temp_path("mesh-bad.svg"), "SVG draws 2-D meshes"}}) {
    const Result r = cedar("mesh " + image + " -o " + out);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("cedar: error: " + out + ": " + expected), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  const Result missing = cedar("mesh " + temp_path("nope.cedar") + " -o " + temp_path("x.stl"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("nope.cedar: cannot open"), std::string::npos) << missing.err;
  EXPECT_EQ(cedar("mesh " + image).status, 2);  // -o is required
  std::filesystem::remove(image);
}

// --no-check (issue 19): the same file as with the checks, nothing of the checks printed, exit 0
// even for a mesh whose checks fail; not together with --self-intersections.
TEST(Cli, MeshNoCheckWritesTheSameFileAndSkipsTheChecks) {
  const std::string scene = temp_path("mesh-nc.json"), image = temp_path("mesh-nc.cedar");
  std::ofstream(scene) << R"({ "dimension": 3, "domain": { "min": [0, 0, 0], "max": [8, 8, 8] },
    "shape": { "complement": { "ball": { "center": [4, 4, 4], "radius": 2 } } } })";
  ASSERT_EQ(cedar("make " + scene + " --res 2 -o " + image).status, 0);
  const std::string checked = temp_path("mesh-nc-a.ply"), unchecked = temp_path("mesh-nc-b.ply");
  EXPECT_EQ(cedar("mesh " + image + " -o " + checked).status, 1);  // inward: fails its checks
  const Result r = cedar("mesh " + image + " -o " + unchecked + " --no-check");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("checks skipped (--no-check)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("closed"), std::string::npos) << r.out;
  const auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(bytes(checked), bytes(unchecked));
  const Result j = cedar("mesh " + image + " -o " + unchecked + " --no-check --json");
  EXPECT_EQ(j.status, 0);
  const auto json = nlohmann::json::parse(j.out);
  EXPECT_EQ(json.at("checked"), false);
  EXPECT_FALSE(json.contains("closed"));
  EXPECT_EQ(json.at("simplices"), cedar::read_mesh<3>(unchecked).simplices.size());
  EXPECT_EQ(cedar("mesh " + image + " -o " + unchecked + " --no-check --self-intersections").status,
            2);
  for (const auto& f : {scene, image, checked, unchecked}) std::filesystem::remove(f);
}

}  // namespace

#include <variant>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/image.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/mesh_bound.hpp"

namespace {

// Issue 14 (docs/mesh_bound.md): --certify adds the certified bound; 3-D meshes always report
// their triangle count and min_angle_p1.
TEST(Cli, MeshCertifyReportsTheBound) {
  const std::string ball = kExamples + "ball.json";
  const std::string image = temp_path("mesh-cert.cedar"), out = temp_path("mesh-cert.ply");
  ASSERT_EQ(cedar("make " + ball + " --res 2 -o " + image).status, 0);
  const Result plain = cedar("mesh " + image + " -o " + out + " --json");
  ASSERT_EQ(plain.status, 0) << plain.err;
  const auto p = nlohmann::json::parse(plain.out);
  EXPECT_EQ(p.at("triangles"), p.at("simplices"));
  EXPECT_GT(p.at("min_angle_p1").get<double>(), 0.0);
  EXPECT_LE(p.at("min_angle_p1").get<double>(), 60.0);
  EXPECT_FALSE(p.contains("hausdorff_bound")) << "not computed without --certify";
  EXPECT_FALSE(p.contains("separates"));
  const Result r = cedar("mesh " + image + " -o " + out + " --json --certify --threads 2");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double bound = j.at("hausdorff_bound").get<double>();
  // ε′ (docs/mesh_bound.md "The reverse side ε′"): the library's value for the same mesh.
  const double reverse = j.at("hausdorff_bound_reverse").get<double>();
  EXPECT_FALSE(j.at("separates").get<bool>()) << "plain meshes sag into the balls";
  EXPECT_EQ(j.at("min_angle_p1"), p.at("min_angle_p1"));
  // The library's certificate of the same mesh, and the exact distance of every vertex.
  const cedar::AnyImage any = cedar::read_image(image);
  const auto& cdr = std::get<cedar::Cdr<3>>(any);
  const cedar::Mesh<3> mesh = cedar::to_mesh<3>(cdr);
  const cedar::MeshBound library = cedar::mesh_bound(cdr, mesh);
  EXPECT_EQ(bound, library.hausdorff_bound);
  ASSERT_TRUE(library.hausdorff_bound_reverse.has_value());
  EXPECT_EQ(reverse, *library.hausdorff_bound_reverse);
  EXPECT_GT(reverse, 0.0);
  EXPECT_LT(reverse, 1.0) << "about 0.6 sigma at b = 8";
  for (const auto& v : cedar::read_mesh<3>(out).vertices) {
    const double d = std::fabs(std::hypot(v[0] - 8.0, v[1] - 8.0, v[2] - 8.0) - 5.0);
    ASSERT_LE(d, bound);
  }
  EXPECT_GT(bound, 0.0);
  EXPECT_LT(bound, 0.5) << "about 0.2 sigma at b = 8";
  const Result text = cedar("mesh " + image + " -o " + out + " --certify");
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("hausdorff bound "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("reverse bound "), std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("reverse bound none"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("separates    no"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("min angle p1 "), std::string::npos) << text.out;
  // Only a 3-D CDR has balls to certify with: anything else is refused before any work.
  const std::string tir = temp_path("mesh-cert-tir.cedar"), none = temp_path("mesh-cert-no.stl");
  ASSERT_EQ(cedar("make " + ball + " --res 2 --kind tir -o " + tir).status, 0);
  const Result refused = cedar("mesh " + tir + " -o " + none + " --certify");
  EXPECT_EQ(refused.status, 1);
  EXPECT_NE(refused.err.find("cedar: error: " + tir + ": --certify needs a 3-D CDR"),
            std::string::npos)
      << refused.err;
  EXPECT_FALSE(std::filesystem::exists(none));
  const std::string disk = temp_path("mesh-cert-disk.cedar"), svg = temp_path("mesh-cert.svg");
  ASSERT_EQ(cedar("make " + kExamples + "disk.json --res 2 -o " + disk).status, 0);
  EXPECT_EQ(cedar("mesh " + disk + " -o " + svg + " --certify").status, 1);
  EXPECT_FALSE(std::filesystem::exists(svg));
  for (const auto& f : {image, out, tir, disk}) std::filesystem::remove(f);
}

// Issue 14 (docs/adaptive_mesh.md "The coarse start"): --adaptive --json reports the coarse
// start's factor k as `coarse_start` — the library's AdaptiveStats::coarse_factor for the same
// image (the test ball at 1/σ = 4 starts from a coarser lattice, k > 1), and 1 where no coarse
// mesh can be certified (a --max-error far below the plain mesh's bound) — and in the text's
// `adaptive` line.
TEST(Cli, MeshAdaptiveReportsTheCoarseStart) {
  const std::string ball = kExamples + "ball.json";
  const std::string image = temp_path("mesh-coarse.cedar"), out = temp_path("mesh-coarse.stl");
  ASSERT_EQ(cedar("make " + ball + " --res 4 -o " + image).status, 0);
  const Result r = cedar("mesh " + image + " -o " + out + " --adaptive --json --threads 2");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const cedar::AnyImage any = cedar::read_image(image);
  const auto& cdr = std::get<cedar::Cdr<3>>(any);
  cedar::AdaptiveStats stats;
  const cedar::Mesh<3> mesh = cedar::adaptive_mesh(cdr, {.adaptive = true}, &stats);
  EXPECT_EQ(j.at("coarse_start").get<int>(), stats.coarse_factor);
  EXPECT_GT(stats.coarse_factor, 1) << "the test ball at 1/sigma = 4 starts coarse";
  EXPECT_EQ(j.at("simplices").get<std::int64_t>(),
            static_cast<std::int64_t>(mesh.simplices.size()));
  const std::string small = temp_path("mesh-coarse-small.cedar");
  ASSERT_EQ(cedar("make " + ball + " --res 2 -o " + small).status, 0);
  const Result tight =
      cedar("mesh " + small + " -o " + out + " --adaptive --max-error 1e-6 --json");
  ASSERT_EQ(tight.status, 0) << tight.err;
  EXPECT_EQ(nlohmann::json::parse(tight.out).at("coarse_start").get<int>(), 1);
  const Result text = cedar("mesh " + image + " -o " + out + " --adaptive");
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("(coarse start " + std::to_string(stats.coarse_factor) + ")"),
            std::string::npos)
      << text.out;
  for (const auto& f : {image, small, out}) std::filesystem::remove(f);
}

}  // namespace
