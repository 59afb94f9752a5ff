// The command line (DESIGN "Reliability"): exit codes, "cedar: error: …" messages, outputs.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status;
  std::string out;
  std::string err;
};

// Runs the cedar binary with arguments (a shell fragment), capturing stdout and stderr.
Result cedar(const std::string& args) {
  const auto dir = std::filesystem::temp_directory_path() / ("cedar_cli_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto out = dir / "out", err = dir / "err";
  const std::string cmd = std::string(CEDAR_CLI_PATH) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int rc = std::system(cmd.c_str());
  const auto slurp = [](const std::filesystem::path& p) {
    std::string s;
    if (FILE* f = std::fopen(p.c_str(), "rb")) {
      std::array<char, 4096> buf;
      std::size_t k;
      while ((k = std::fread(buf.data(), 1, buf.size(), f)) > 0) s.append(buf.data(), k);
      std::fclose(f);
    }
    return s;
  };
  Result r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(out), slurp(err)};
  std::filesystem::remove_all(dir);
  return r;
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
}

}  // namespace
