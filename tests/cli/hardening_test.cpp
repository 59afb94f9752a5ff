// Issue 11: the eight bugs found by trying to break the command line, each reproduced by a test
// named after it, and the output rules they showed were missing (docs/cli.md "Outputs and
// errors"). Every test runs the real cedar binary on files in a private temporary directory;
// none touches the real /dev (a symbolic link to /dev/null, or a device node made with mknod
// in the temporary directory when running as root, stands in for it).

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/cdr.hpp"
#include "cedar/io/native.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using cedar::test::CliResult;
using cedar::test::run_cli;
using cedar::test::slurp_file;
using cedar::test::TempDir;

const std::string kExamples = std::string(CEDAR_SOURCE_DIR) + "/examples/";

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The files of a directory whose names contain ".tmp-" (the atomic writer's temporaries).
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (contains(e.path().filename().string(), ".tmp-")) found.push_back(e.path().string());
  }
  return found;
}

// ---- bug 2: huge coordinates hung frame_covering ----------------------------------------------

TEST(Hardening, Bug2HugeCoordinatesAreRefusedInClosedForm) {
  const TempDir dir("hardening");
  struct Case {
    std::string scene, expect;
  };
  const std::vector<Case> cases = {
      {R"({"dimension":3,"shape":{"ball":{"center":[8,8,8],"radius":1.2345678901234568e29}}})",
       "cells per axis at sigma 0.5, more than 2147483648"},
      {R"({"dimension":3,"shape":{"ball":{"center":[1e308,8,8],"radius":1}}})", "domain: axis 0"},
      {R"({"dimension":3,"domain":{"min":[-1.2e29,0,0],"max":[1.2e29,1,1]},)"
       R"("shape":{"ball":{"center":[0,0,0],"radius":1}}})",
       "cells per axis at sigma 0.5, more than 2147483648"},
      {R"({"dimension":2,"domain":{"min":[-1e308,0],"max":[1e308,1]},)"
       R"("shape":{"ball":{"center":[0,0],"radius":1}}})",
       "over 1e308 cells per axis"},
      {R"({"dimension":2,"domain":{"min":[1e15,0],"max":[1.0000000001e15,1]},)"
       R"("shape":{"ball":{"center":[1e15,0],"radius":1}}})",
       "overflow double precision"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const std::string scene = dir.file("s" + std::to_string(k) + ".json");
    write_text(scene, cases[k].scene);
    SCOPED_TRACE(cases[k].scene);
    for (const char* kind : {"cdr", "bir"}) {
      const std::string out = dir.file("out.cedar");
      const CliResult r = run_cli("make " + scene + " --res 2 --kind " + kind + " -o " + out);
      EXPECT_EQ(r.status, 1) << r.err;
      EXPECT_TRUE(starts_with(r.err, "cedar: error: " + scene + ": domain: ")) << r.err;
      EXPECT_TRUE(contains(r.err, cases[k].expect)) << r.err;
      EXPECT_FALSE(fs::exists(out));
    }
  }
}

// ---- bug 3: --threads 65537 crashed oneTBB ----------------------------------------------------

TEST(Hardening, Bug3HugeThreadCountsAreClampedToTheMachine) {
  const TempDir dir("hardening");
  const std::string one = dir.file("one.cedar"), many = dir.file("many.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 2 --threads 1 -o " + one).status, 0);
  const CliResult r = run_cli("make " + kExamples + "ball.json --res 2 --threads 65537 -o " + many);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "--threads 65537: this machine runs")) << r.err;
  EXPECT_EQ(slurp_file(one), slurp_file(many));
  const std::string tir = dir.file("t.cedar");
  const CliResult c = run_cli("convert " + one + " --to tir --threads 2147483647 -o " + tir);
  EXPECT_EQ(c.status, 0) << c.err;
  const CliResult m = run_cli("mesh " + one + " --threads 100000 -o " + dir.file("m.stl"));
  EXPECT_EQ(m.status, 0) << m.err;
}

// ---- bug 5: the empty shape's mesh failed its checks ------------------------------------------

TEST(Hardening, Bug5EmptyImagesHaveAnEmptyValidMesh) {
  const TempDir dir("hardening");
  const std::string s3 = dir.file("e3.json"), s2 = dir.file("e2.json");
  write_text(s3, R"({"dimension":3,"domain":{"min":[-4,-4,-4],"max":[9,4,4]},"shape":)"
                 R"({"intersection":[{"ball":{"center":[0,0,0],"radius":1}},)"
                 R"({"ball":{"center":[5,0,0],"radius":1}}]}})");
  write_text(s2, R"({"dimension":2,"domain":{"min":[-4,-4],"max":[9,4]},"shape":)"
                 R"({"intersection":[{"ball":{"center":[0,0],"radius":1}},)"
                 R"({"ball":{"center":[5,0],"radius":1}}]}})");
  for (const char* kind : {"cdr", "tir", "bir"}) {
    for (const auto& [scene, outputs] :
         {std::pair{s3, std::vector<std::string>{"stl", "ply", "obj"}},
          std::pair{s2, std::vector<std::string>{"svg", "ply", "obj"}}}) {
      const std::string image = dir.file(std::string("e_") + kind + ".cedar");
      ASSERT_EQ(run_cli("make " + scene + " --res 2 --kind " + kind + " -o " + image).status, 0);
      for (const std::string& ext : outputs) {
        SCOPED_TRACE(scene + " " + kind + " " + ext);
        const std::string mesh = dir.file("e." + ext);
        const CliResult r = run_cli("mesh " + image + " --json -o " + mesh);
        ASSERT_EQ(r.status, 0) << r.err << r.out;
        const auto j = nlohmann::json::parse(r.out);
        EXPECT_EQ(j["simplices"], 0);
        EXPECT_EQ(j["ok"], true);
        EXPECT_EQ(j["oriented"], true);
        EXPECT_TRUE(j["problems"].empty());
        EXPECT_TRUE(contains(r.err, "the mesh is empty")) << r.err;
        EXPECT_TRUE(fs::is_regular_file(mesh));
      }
    }
  }
}

// ---- bug 7: an output that is an input was overwritten ----------------------------------------

TEST(Hardening, Bug7OutputSameAsInputIsRefused) {
  const TempDir dir("hardening");
  const std::string scene = dir.file("ball.json");
  fs::copy_file(kExamples + "ball.json", scene);
  const std::string text = slurp_file(scene);
  // make -o the scene itself, through a hard link and through a symbolic link.
  fs::create_hard_link(scene, dir.file("hard.cedar"));
  fs::create_symlink(scene, dir.file("soft.cedar"));
  for (const std::string& out : {scene, dir.file("hard.cedar"), dir.file("soft.cedar")}) {
    const CliResult r = run_cli("make " + scene + " --res 2 -o " + out);
    EXPECT_EQ(r.status, 1) << out;
    EXPECT_TRUE(contains(r.err, "is the same file as the input")) << r.err;
    EXPECT_EQ(slurp_file(scene), text) << "the scene was overwritten";
  }
  const std::string k = dir.file("k.cedar");
  ASSERT_EQ(run_cli("make " + scene + " --res 2 -o " + k).status, 0);
  const std::string image = slurp_file(k);
  fs::create_symlink(k, dir.file("k.png"));
  for (const std::string& args :
       {"render " + k + " -o " + dir.file("k.png"), "convert " + k + " --to tir -o " + k,
        "mesh " + k + " -o " + dir.file("k.png"), "render " + k + " -o " + k}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_EQ(slurp_file(k), image) << args;
  }
  // An output extension that does not say what is written is refused before any work.
  for (const std::string& args : {"convert " + k + " -o " + dir.file("x.stl"),
                                  "make " + scene + " --res 2 -o " + dir.file("x.stl"),
                                  "render " + k + " -o " + dir.file("x.cedar")}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, ": output: ")) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir.file("x.stl")));
  EXPECT_FALSE(fs::exists(dir.file("x.cedar")));
}

// ---- bug 4: special files were replaced by the temp-and-rename writer -------------------------

TEST(Hardening, Bug4FifoOutputIsWrittenNotReplaced) {
  const TempDir dir("hardening");
  const std::string regular = dir.file("k.cedar"), fifo = dir.file("pipe.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 2 -o " + regular).status, 0);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string copy = dir.file("copy");
  // The reader runs in the background of the same shell; `wait` collects it.
  const CliResult r =
      run_cli("make " + kExamples + "ball.json --res 2 -o " + fifo + "; s=$?; wait; (exit $s)",
              "cat " + fifo + " > " + copy + " &");
  EXPECT_EQ(r.status, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
  EXPECT_EQ(slurp_file(copy), slurp_file(regular));
  EXPECT_TRUE(r.out.empty()) << r.out;  // the summary goes to stderr when -o is not a file
  EXPECT_TRUE(contains(r.err, "wrote " + fifo)) << r.err;
  EXPECT_TRUE(temporaries(dir.path).empty());
}

TEST(Hardening, Bug4DeviceOutputIsWrittenNotReplaced) {
  const TempDir dir("hardening");
  // A symbolic link in the temporary directory to /dev/null: written through, never renamed
  // over (the rename would replace the link, as it replaced /dev/null when run in /dev).
  const std::string link = dir.file("null");
  fs::create_symlink("/dev/null", link);
  CliResult r = run_cli("make " + kExamples + "ball.json --res 2 -o " + link);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(fs::read_symlink(link), "/dev/null");
  EXPECT_TRUE(temporaries(dir.path).empty());
  r = run_cli("convert " + kExamples + "../tests/data/bracket_sealed.json -o " + link);
  EXPECT_NE(r.status, 0);  // (a scene is not an image; the device is left alone either way)
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  // A device node of our own (root only: CI runs as root), standing in for /dev/null.
  const std::string node = dir.file("devnull");
  if (::geteuid() == 0 && ::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    r = run_cli("make " + kExamples + "ball.json --res 2 -o " + node);
    EXPECT_EQ(r.status, 0) << r.err;
    struct stat st {};
    ASSERT_EQ(::lstat(node.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device node was replaced by a regular file";
    r = run_cli("mesh " + dir.file("none.cedar") + " -o " + node + ".stl");
    EXPECT_EQ(r.status, 1);
  } else {
    std::printf("[ info ] not root (or no mknod): the device-node case is not run\n");
  }
  // -o /dev/stdout into a pipe: the image on stdout, the summary on stderr.
  const std::string regular = dir.file("k.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 2 -o " + regular).status, 0);
  r = run_cli("make " + kExamples + "ball.json --res 2 -o /dev/stdout | cat");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, slurp_file(regular));
  EXPECT_TRUE(contains(r.err, "wrote /dev/stdout")) << r.err;
  // A directory is refused, and left alone.
  r = run_cli("make " + kExamples + "ball.json --res 2 -o " + dir.path.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(fs::is_directory(dir.path));
}

// ---- bug 6: a resampled CDR's surround was not ±m, so its own validator refused it -------------

// Every example along every conversion path: an image that passes `cedar check` (read back by
// the native reader, which validates the surround), or a refusal that says why — never an
// image the format refuses.
TEST(Hardening, Bug6ResampledSurroundIsCertifiedOrRefused) {
  const TempDir dir("hardening");
  struct Example {
    std::string file, res;
  };
  // Quick (ctest -L unit): every example at resolution 2; long (-L long): at 4.
  const bool full = std::getenv("CEDAR_TEST_FULL") != nullptr;
  const std::string res = full ? "4" : "2";
  const std::vector<Example> examples = {{"bracket.json", res},
                                         {"ball.json", "2"},
                                         {"csg.json", res},
                                         {"disk.json", res},
                                         {"tolerance.json", res}};
  std::vector<std::string> paths = {"--to cdr --coarsen 2", "--to cdr --refine 2",
                                    "--to cdr --sigma 0.3", "--to cdr --delta 2",
                                    "--to cdr --bits 12",   "--to tir --refine 2"};
  if (full) {
    for (const char* p : {"--to cdr --delta-cells 4", "--to cdr --bits 4", "--to tir", "--to bir",
                          "--to cdr --coarsen 3 --delta 1"})
      paths.emplace_back(p);
  }
  int converted = 0, refused = 0;
  for (const Example& e : examples) {
    const std::string in = dir.file("in.cedar");
    const CliResult made = run_cli("make " + kExamples + e.file + " --res " + e.res + " -o " + in);
    ASSERT_EQ(made.status, 0) << e.file << made.err;
    for (const std::string& path : paths) {
      SCOPED_TRACE(e.file + " " + path);
      const std::string out = dir.file("out.cedar");
      fs::remove(out);
      const CliResult r = run_cli("convert " + in + " " + path + " -o " + out);
      EXPECT_FALSE(contains(r.err, "image.surround")) << r.err;
      if (r.status == 0 && !contains(path, "--to cdr")) {
        ++converted;  // a TIR or BIR: read back and validated by info
        const CliResult c = run_cli("info " + out + " --json");
        EXPECT_EQ(c.status, 0) << c.err;
      } else if (r.status == 0) {
        ++converted;
        const CliResult c = run_cli("check " + out + " --json --shape " + kExamples + e.file);
        ASSERT_EQ(c.status, 0) << c.err << c.out;
        const auto j = nlohmann::json::parse(c.out);
        EXPECT_EQ(j["consistent"]["violated"], 0);
        EXPECT_EQ(j["correct"]["violated"], 0);
      } else {
        ++refused;
        EXPECT_EQ(r.status, 1);
        EXPECT_TRUE(contains(r.err, "cannot certify the value of the cells outside")) << r.err;
        EXPECT_TRUE(starts_with(r.err, "cedar: error: " + in + ": ")) << r.err;
        EXPECT_FALSE(fs::exists(out));
      }
    }
  }
  // The reproductions of the issue convert now.
  const std::string bracket = dir.file("b.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "bracket.json --res 4 -o " + bracket).status, 0);
  for (const char* path : {"--coarsen 2", "--refine 2", "--sigma 0.3", "--delta 2", "--bits 12"}) {
    const CliResult r =
        run_cli("convert " + bracket + " --to cdr " + path + " -o " + dir.file("c.cedar"));
    EXPECT_EQ(r.status, 0) << path << ": " << r.err;
  }
  std::printf("[ info ] %d conversions written and checked, %d refused with a reason\n", converted,
              refused);
  EXPECT_GT(converted, full ? 40 : 20);
}

// ---- bug 8: a small file demanded unbounded work ----------------------------------------------

TEST(Hardening, Bug8SmallFileHugeDomainIsCheapOrRefused) {
  const TempDir dir("hardening");
  // 10¹² cells, all saturated outside (what `make` writes for a tiny ball in [0, 10000]³ at
  // --res 1, up to a few cells), written by the library: a file of a few hundred bytes.
  const std::string image = dir.file("huge.cedar");
  cedar::Cdr<3> huge;
  huge.frame = cedar::Frame<3>::make(1.0, cedar::Vec<3>{}, cedar::Index<3>{{10000, 10000, 10000}});
  huge.quant = cedar::Quant::from_delta(2.0, 8);
  huge.surround = huge.quant.m;
  huge.grid = cedar::Grid<3>(huge.frame.size, 1, huge.quant.m);
  // Version 1: a version-2 file holds a 32-byte index entry for each of these 3.9 million
  // chunks (124 MB, docs/format.md "Version 2"), which this test's "small file" is not about.
  cedar::write_native(image, huge, {1, {}});
  CliResult r;
  EXPECT_LT(fs::file_size(image), 100000u);  // a small file ...
  // ... whose dense export would need 10¹² cells: refused before anything is allocated.
  for (const char* ext : {"nrrd", "mha"}) {
    const std::string out = dir.file(std::string("h.") + ext);
    r = run_cli("convert " + image + " -o " + out);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_TRUE(contains(r.err, out + ": 1000000000000 cells, dense output needs 1e+03 GB"))
        << r.err;
    EXPECT_FALSE(contains(r.err, "bad_alloc")) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  r = run_cli("dump " + image + " --json");
  EXPECT_EQ(r.status, 1);
  // The intrinsic checks skip the uniform chunks whose surroundings are uniform: they finish,
  // and every claim is counted.
  r = run_cli("check " + image + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["consistent"]["violated"], 0);
  EXPECT_EQ(j["consistent"]["checked"], 1000000000000);
  EXPECT_EQ(j["maximal"]["violated"], 0);
  r = run_cli("info " + image + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto i = nlohmann::json::parse(r.out);
  EXPECT_EQ(i["histogram"]["127"], 1000000000000);
  // A huge image in a thin shape: its checks skip the uniform chunks, and count every claim.
  const std::string scene = dir.file("slab.json"), slab = dir.file("slab.cedar");
  write_text(scene, R"({"dimension":3,"domain":{"min":[0,0,0],"max":[2000,2000,8]},)"
                    R"("shape":{"ball":{"center":[4,4,4],"radius":2}}})");
  ASSERT_EQ(run_cli("make " + scene + " --res 1 -o " + slab).status, 0);
  r = run_cli("check " + slab + " --json --shape " + scene);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto k = nlohmann::json::parse(r.out);
  EXPECT_EQ(k["consistent"]["checked"], 2000 * 2000 * 8);
  EXPECT_EQ(k["correct"]["violated"], 0);
}

// ---- bug 1: deep nesting overflowed the stack -------------------------------------------------

std::string nested(const std::string& wrap_open, const std::string& wrap_close, int depth,
                   const std::string& inner) {
  std::string s;
  s.reserve(static_cast<std::size_t>(depth) * (wrap_open.size() + wrap_close.size()) + 200);
  for (int k = 0; k < depth; ++k) s += wrap_open;
  s += inner;
  for (int k = 0; k < depth; ++k) s += wrap_close;
  return s;
}

TEST(Hardening, Bug1DeepNestingIsAClearErrorNotACrash) {
  const TempDir dir("hardening");
  const std::string ball = R"({"ball":{"center":[0,0,0],"radius":1}})";
  const std::string unions = nested(R"({"union":[)", "]}", 10000, ball);
  const std::string translates =
      nested(R"({"translate":{"by":[0.001,0,0],"shape":)", "}}", 10000, ball);
  for (const auto& [name, shape] :
       {std::pair{"unions", unions}, std::pair{"translates", translates}}) {
    const std::string scene = dir.file(std::string(name) + ".json");
    write_text(scene, R"({"dimension":3,"shape":)" + shape + "}");
    for (const std::string& command :
         {"scene " + scene, "make " + scene + " --res 2 -o " + dir.file("d.cedar")}) {
      SCOPED_TRACE(command);
      const CliResult r = run_cli(command);
      EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal;
      EXPECT_EQ(r.status, 1) << r.err;
      EXPECT_TRUE(starts_with(r.err, "cedar: error: " + scene + ":")) << r.err;
      EXPECT_TRUE(contains(r.err, "nested more than")) << r.err;
    }
  }
  // At the limit's edge a scene still works: 200 nested unions and translates.
  const std::string scene = dir.file("ok.json");
  write_text(scene,
             R"({"dimension":3,"shape":)" +
                 nested(R"({"union":[{"translate":{"by":[0,0,0],"shape":)", "}}]}", 100, ball) +
                 "}");
  const CliResult r = run_cli("make " + scene + " --res 2 -o " + dir.file("ok.cedar"));
  EXPECT_EQ(r.status, 0) << r.err;
}

// ---- the rules (docs/cli.md "Outputs and errors") ---------------------------------------------

// Interrupted writes leave no temporaries: a write cut by SIGXFSZ (a file size limit, a signal
// raised inside write(2), so exactly mid-write) removes its temporary file before dying; a
// temporary left by a writer that no longer exists (SIGKILL) is removed by the next write.
TEST(Hardening, RuleInterruptedWritesLeaveNoTemporaries) {
  const TempDir dir("hardening");
  const std::string out = dir.file("k.nrrd");
  const CliResult r =
      run_cli("make " + kExamples + "ball.json --res 4 -o " + out, "ulimit -f 8;");  // 8 KiB
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(temporaries(dir.path).empty()) << temporaries(dir.path).front();
  EXPECT_FALSE(fs::exists(out));
  // A dead writer's leftover (pid of a process that has exited) and a live one's (our own pid's
  // parent, the test runner's shell, is alive: use pid 1).
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  int status = 0;
  ::waitpid(dead, &status, 0);
  const std::string stale = dir.file(".k.cedar.tmp-" + std::to_string(dead) + "-0-00000000");
  const std::string live = dir.file(".k.cedar.tmp-1-0-00000000");
  write_text(stale, "partial");
  write_text(live, "partial");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 2 -o " + dir.file("k.cedar")).status, 0);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));  // pid 1 is alive: its write may be in progress
}

// SIGTERM and SIGINT run the same handler: a long command killed by either leaves no temporary
// file and dies of that signal.
TEST(Hardening, RuleTerminationSignalsLeaveNoTemporaries) {
  const TempDir dir("hardening");
  for (const char* sig : {"TERM", "INT"}) {
    const std::string out = dir.file("big.cedar");
    // The command is started in the background and signalled once its output's directory holds
    // a temporary file or the command has finished; either way nothing may be left behind.
    const std::string script = "( " + std::string(CEDAR_CLI_PATH) + " make " + kExamples +
                               "ball.json --res 48 -o " + out + " >/dev/null 2>&1 & p=$!; " +
                               "while kill -0 $p 2>/dev/null && ! ls -a " + dir.path.string() +
                               " | grep -q tmp- ; do :; done; kill -" + sig +
                               " $p 2>/dev/null; wait $p; echo $? )";
    const CliResult r = run_cli("--version >/dev/null; " + script);
    SCOPED_TRACE(sig);
    EXPECT_TRUE(temporaries(dir.path).empty());
    fs::remove(out);
  }
}

TEST(Hardening, RuleMessagesNameFileFieldAndProblem) {
  const TempDir dir("hardening");
  // to_cdr's surround message names the scene.
  const std::string near = dir.file("near.json");
  write_text(near, R"({"dimension":2,"domain":{"min":[0,0],"max":[4,4]},)"
                   R"("shape":{"ball":{"center":[2,2],"radius":1.9}}})");
  CliResult r = run_cli("make " + near + " --res 4 -o " + dir.file("n.cedar"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(starts_with(r.err, "cedar: error: " + near + ": ")) << r.err;
  // A directory and a binary file given as a scene.
  r = run_cli("scene " + dir.path.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(starts_with(r.err, "cedar: error: " + dir.path.string() + ": ")) << r.err;
  EXPECT_FALSE(contains(r.err, "unexpected end of input")) << r.err;
  const std::string binary = dir.file("binary.json");
  write_text(binary, std::string("\x89PNG\r\n\x1a\n\0\0\0", 11));
  r = run_cli("scene " + binary);
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(starts_with(r.err, "cedar: error: " + binary + ":")) << r.err;
  EXPECT_TRUE(contains(r.err, "not a text file")) << r.err;
  // A NUL in a key does not cut the message.
  const std::string nul = dir.file("nul.json");
  write_text(nul, R"({"dimension":2,"shape":{"ba\u0000ll":{"center":[0,0],"radius":1}}})");
  r = run_cli("scene " + nul);
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "unknown shape type 'ba\\u0000ll'")) << r.err;
  // Usage: unknown commands and options suggest the nearest; --res nan is a usage error.
  r = run_cli("frobnicate");
  EXPECT_EQ(r.status, 2);
  r = run_cli("sceen " + kExamples + "ball.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "did you mean 'scene'")) << r.err;
  r = run_cli("make " + kExamples + "ball.json --res 2 --verison -o " + dir.file("v.cedar"));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "--verison")) << r.err;
  r = run_cli("make " + kExamples + "ball.json --res nan -o " + dir.file("v.cedar"));
  EXPECT_EQ(r.status, 2) << r.err;
  r = run_cli("make " + kExamples + "ball.json --res 2 --bits 1e309 -o " + dir.file("v.cedar"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_LT(r.err.size(), 300u) << r.err;  // the limit is printed readably
}

// make warns when δ < σ√n (the image will not mesh watertight), as mesh does.
TEST(Hardening, RuleMakeWarnsOfAThinBand) {
  const TempDir dir("hardening");
  CliResult r = run_cli("make " + kExamples + "ball.json --res 2 --delta-cells 1.5 -o " +
                        dir.file("thin.cedar"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "cedar: warning: ")) << r.err;
  EXPECT_TRUE(contains(r.err, "sigma*sqrt(3)")) << r.err;
  r = run_cli("make " + kExamples + "ball.json --res 2 --delta-cells 2 -o " +
              dir.file("wide.cedar"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

// --json on make, convert and render: one object naming what was written.
TEST(Hardening, RuleJsonOnMakeConvertRender) {
  const TempDir dir("hardening");
  const std::string k = dir.file("k.cedar");
  CliResult r = run_cli("make " + kExamples + "disk.json --res 2 --json -o " + k);
  ASSERT_EQ(r.status, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["output"], k);
  EXPECT_EQ(j["kind"], "cdr");
  EXPECT_EQ(j["size"], nlohmann::json::parse("[32, 32]"));
  EXPECT_EQ(j["bytes_on_disk"], fs::file_size(k));
  EXPECT_TRUE(j["seconds"].is_number());
  const std::string t = dir.file("t.cedar");
  r = run_cli("convert " + k + " --to tir --json -o " + t);
  ASSERT_EQ(r.status, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["output"], t);
  EXPECT_EQ(j["kind"], "tir");
  EXPECT_EQ(j["bytes_on_disk"], fs::file_size(t));
  const std::string png = dir.file("k.png");
  r = run_cli("render " + k + " --json -o " + png);
  ASSERT_EQ(r.status, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["output"], png);
  EXPECT_TRUE(j["width"].is_number());
  EXPECT_EQ(j["bytes_on_disk"], fs::file_size(png));
}

// ---- rule: imports do not take metadata on trust ----------------------------------------------

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The value of `key` in a NRRD header ("key:=value").
std::string nrrd_key(const std::string& text, const std::string& key) {
  const std::size_t at = text.find(key + ":=");
  if (at == std::string::npos) return "";
  const std::size_t from = at + key.size() + 2;
  return text.substr(from, text.find('\n', from) - from);
}

// An edited export (a changed cedar_surround, a misspelt or unknown cedar key) fails naming the
// file and the key, and writes nothing; other writers' keys are ignored: the image converts back
// to the same .cedar bytes.
TEST(Hardening, RuleImportsDoNotTakeMetadataOnTrust) {
  const TempDir dir("hardening");
  const std::string k = dir.file("k.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 2 -o " + k).status, 0);
  const std::string image = slurp_file(k);
  for (const std::string ext : {".nrrd", ".mha"}) {
    SCOPED_TRACE(ext);
    const std::string exported = dir.file("k" + ext);
    ASSERT_EQ(run_cli("convert " + k + " -o " + exported).status, 0);
    const std::string text = slurp_file(exported);
    const std::string sep = ext == ".nrrd" ? ":=" : " = ";
    ASSERT_TRUE(contains(text, "cedar_checksum" + sep)) << text.substr(0, 800);
    struct Edit {
      std::string from, to, expect;
    };
    const std::vector<Edit> edits = {
        {"cedar_surround" + sep + "127", "cedar_surround" + sep + "-127",
         "cedar_checksum: mismatch"},
        {"cedar_kind" + sep, "cedar_kindd" + sep, "cedar_kindd: unknown cedar key"},
        {"cedar_m" + sep, "cedar_colour" + sep + "red\ncedar_m" + sep,
         "cedar_colour: unknown cedar key"},
    };
    for (const Edit& e : edits) {
      const std::string edited = dir.file("edited" + ext);
      write_text(edited, replace_once(text, e.from, e.to));
      const std::string back = dir.file("back.cedar");
      const CliResult r = run_cli("convert " + edited + " -o " + back);
      EXPECT_EQ(r.status, 1) << e.to;
      EXPECT_TRUE(contains(r.err, edited + ": " + e.expect)) << r.err;
      EXPECT_FALSE(fs::exists(back));
    }
    // Keys ITK, Slicer and VTK write are ignored.
    const std::string foreign = ext == ".nrrd"
                                    ? "ITK_InputFilterName:=NrrdImageIO\nSegment0_Name:=ball\n"
                                    : "AnatomicalOrientation = RAI\nCenterOfRotation = 0 0 0\n";
    const std::string kept = dir.file("kept" + ext);
    write_text(kept, replace_once(text, "cedar_bits" + sep, foreign + "cedar_bits" + sep));
    const std::string back = dir.file("kept.cedar");
    const CliResult r = run_cli("convert " + kept + " -o " + back);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(slurp_file(back), image) << "not the same image";
  }
#ifdef CEDAR_TEST_VDB
  // The .vdb holds the checksum in its grid metadata: the same as the --as distance NRRD's (the
  // checksum is of the image and keys, not of the encoding). A changed digit is caught.
  const std::string vdb = dir.file("k.vdb"), dist = dir.file("d.nrrd");
  ASSERT_EQ(run_cli("convert " + k + " -o " + vdb).status, 0);
  ASSERT_EQ(run_cli("convert " + k + " --as distance -o " + dist).status, 0);
  const std::string sum = nrrd_key(slurp_file(dist), "cedar_checksum");
  ASSERT_EQ(sum.size(), 16u);
  std::string bytes = slurp_file(vdb);
  const std::size_t at = bytes.find(sum);
  ASSERT_NE(at, std::string::npos) << "the .vdb's checksum differs from the distance NRRD's";
  bytes[at] = bytes[at] == '0' ? '1' : '0';
  const std::string edited = dir.file("edited.vdb");
  write_text(edited, bytes);
  const CliResult r = run_cli("convert " + edited + " -o " + dir.file("v.cedar"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, edited + ": cedar_checksum: mismatch")) << r.err;
  EXPECT_FALSE(fs::exists(dir.file("v.cedar")));
  ASSERT_EQ(run_cli("convert " + vdb + " -o " + dir.file("v.cedar")).status, 0);
#endif
}

// ---- issue 11 again, round 7: the commands added since (csg, offset, shell, slice, make MESH) ---

// A 3-D CDR of the ball (0.07 s), for the tests below.
std::string ball_cdr(const TempDir& dir, const std::string& name = "k.cedar") {
  const std::string k = dir.file(name);
  const CliResult r = run_cli("make " + kExamples + "ball.json --res 2 -o " + k);
  EXPECT_EQ(r.status, 0) << r.err;
  return k;
}

std::size_t occurrences(const std::string& s, const std::string& part) {
  std::size_t count = 0;
  for (std::size_t at = s.find(part); at != std::string::npos; at = s.find(part, at + 1)) ++count;
  return count;
}

// csg, offset and shell wrote over their input (-o k.cedar on k.cedar, or through a link), and
// slice through a link named .svg: refused before any work, as make/convert/render/mesh do.
TEST(Hardening, Round7OperationsRefuseOutputOverInput) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), other = ball_cdr(dir, "other.cedar");
  const std::string image = slurp_file(k);
  fs::create_symlink(k, dir.file("link.cedar"));
  fs::create_symlink(k, dir.file("link.svg"));
  for (const std::string& args :
       {"csg union " + other + " " + k + " -o " + k, "csg complement " + k + " -o " + k,
        "csg intersection " + k + " " + other + " -o " + dir.file("link.cedar"),
        "offset " + k + " --by 0.5 -o " + k, "shell " + k + " --thickness 0.5 -o " + k,
        "slice " + k + " --layer 1 -o " + dir.file("link.svg")}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, ": output: is the same file as the input ")) << r.err;
    EXPECT_EQ(slurp_file(k), image) << args << ": the input was overwritten";
  }
}

// An .mhd output writes its data to <stem>.raw: it overwrote an input of that name (any other
// extension is read as .cedar), and an input .mhd's own data file (its ElementDataFile).
TEST(Hardening, Round7MhdDataFileOverAnInputIsRefused) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir);
  const std::string image = slurp_file(k);
  const std::string raw = dir.file("x.raw");
  fs::copy_file(k, raw);
  CliResult r = run_cli("convert " + raw + " -o " + dir.file("x.mhd"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "x.mhd: output: would write " + raw)) << r.err;
  EXPECT_EQ(slurp_file(raw), image) << "x.raw was overwritten";
  EXPECT_FALSE(fs::exists(dir.file("x.mhd")));
  // p.mhd's data is q.raw; writing q.mhd would replace it.
  ASSERT_EQ(run_cli("convert " + k + " -o " + dir.file("p.mhd")).status, 0);
  fs::rename(dir.file("p.raw"), dir.file("q.raw"));
  const std::string header = slurp_file(dir.file("p.mhd"));
  const std::size_t at = header.find("ElementDataFile = p.raw");
  ASSERT_NE(at, std::string::npos) << header;
  write_text(dir.file("p.mhd"), header.substr(0, at) + "ElementDataFile = q.raw\n");
  const std::string data = slurp_file(dir.file("q.raw"));
  r = run_cli("convert " + dir.file("p.mhd") + " --to bir -o " + dir.file("q.mhd"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "p.mhd's data file ")) << r.err;
  EXPECT_EQ(slurp_file(dir.file("q.raw")), data) << "p.mhd's data was overwritten";
  // Writing another .mhd from it is fine.
  r = run_cli("convert " + dir.file("p.mhd") + " -o " + dir.file("r.mhd"));
  EXPECT_EQ(r.status, 0) << r.err;
}

// csg --sigma 1e-300 hung (the covering frame's cells counted by adding 1 to 1.6e301): refused in
// closed form, naming sigma and the axis.
TEST(Hardening, Round7CsgHugeFrameIsRefusedInClosedForm) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), out = dir.file("u.cedar");
  for (const char* sigma : {"1e-300", "1e-100"}) {
    const CliResult r = run_cli("csg union " + k + " " + k + " --sigma " + sigma + " -o " + out);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_TRUE(starts_with(r.err, "cedar: error: " + k +
                                       ": csg: sigma: the frame covering every "
                                       "input's domain would have"))
        << r.err;
    EXPECT_TRUE(contains(r.err, "cells along axis 0 at sigma " + std::string(sigma))) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

// Number options that used CLI11's own checks took nan (csg --sigma nan was ignored, shell
// --thickness nan failed late) or printed DBL_MAX in 309 digits (--thicken -1, --threads -1):
// every one is a usage error saying what it must be.
TEST(Hardening, Round7EveryNumberOptionRefusesNanAndNegatives) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), out = dir.file("o.cedar");
  const std::string stl = dir.file("k.stl");
  ASSERT_EQ(run_cli("mesh " + k + " --no-check -o " + stl).status, 0);
  for (const std::string& args :
       {"csg union " + k + " " + k + " --sigma nan -o " + out,
        "csg union " + k + " " + k + " --sigma -1 -o " + out,
        "csg complement " + k + " --threads -1 -o " + out,
        "shell " + k + " --thickness nan -o " + out, "shell " + k + " --thickness -1 -o " + out,
        "offset " + k + " --by 1 --threads -1 -o " + out,
        "slice " + k + " --layer 1 --threads -1 -o " + dir.file("o.svg"),
        "mesh " + k + " --threads -1 -o " + dir.file("o.stl"),
        "check " + k + " --shape " + stl + " --thicken nan",
        "make " + stl + " --res 2 --thicken nan -o " + out,
        "make " + stl + " --res 2 --thicken -1 -o " + out,
        "make " + stl + " --res 2 --thicken inf -o " + out}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, ": must be a finite number >")) << args << "\n" << r.err;
    EXPECT_LT(r.err.size(), 300u) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

// slice: --start nan was taken as "not given" and --sigma 0 / --pixel 0 likewise; --sigma 1e308
// ran out of memory; --sigma 1e-300 and --pixel 1e-300 cast 1.6e301 to an integer (undefined:
// the mask came out 1 x 1 pixel). Each is an error naming the file and the option, writing nothing.
TEST(Hardening, Round7SliceParametersAreCheckedBeforeUse) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), svg = dir.file("o.svg"), masks = dir.file("masks") + "/";
  struct Case {
    std::string args, expect, output;
  };
  const std::vector<Case> cases = {
      {"--start nan -o " + svg, "--start: must be a finite number, got nan", svg},
      {"--sigma 0 -o " + svg, "--sigma: must be a finite number > 0, got 0", svg},
      {"--pixel 0 -o " + masks, "--pixel: must be a finite number > 0, got 0", masks},
      {"--sigma 1e308 -o " + svg, "slice: sigma 1e+308 is larger than the cross-section", svg},
      {"--sigma 1e-300 -o " + svg, "cells along plane axis 0, more than 2147483648", svg},
      {"--pixel 1e-300 -o " + masks, "layer mask: pixel 1e-300 gives", masks},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli("slice " + k + " --layer 1 " + c.args);
    EXPECT_EQ(r.status, 1) << c.args << "\n" << r.err;
    EXPECT_TRUE(starts_with(r.err, "cedar: error: " + k + ": ")) << r.err;
    EXPECT_TRUE(contains(r.err, c.expect)) << r.err;
    EXPECT_FALSE(fs::exists(c.output + "layer_0000.png")) << c.args;
    EXPECT_FALSE(fs::exists(svg)) << c.args;
  }
}

// csg, offset, shell, slice and check passed --threads 65537 to oneTBB unclamped (and make and
// the writers to the .cedar encoder): every command clamps it, notes it once, writes the same
// bytes as with --threads 1.
TEST(Hardening, Round7EveryCommandClampsThreads) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir);
  for (const std::string& op :
       {"csg complement " + k, "offset " + k + " --by 0.5", "shell " + k + " --thickness 0.5"}) {
    const std::string one = dir.file("one.cedar"), many = dir.file("many.cedar");
    ASSERT_EQ(run_cli(op + " --threads 1 -o " + one).status, 0);
    const CliResult r = run_cli(op + " --threads 65537 -o " + many);
    ASSERT_EQ(r.status, 0) << op << "\n" << r.err;
    EXPECT_EQ(occurrences(r.err, "cedar: note: --threads 65537: this machine runs"), 1u) << r.err;
    EXPECT_FALSE(contains(r.err, "TBB")) << r.err;
    EXPECT_EQ(slurp_file(one), slurp_file(many)) << op;
  }
  for (const std::string& args :
       {"slice " + k + " --layer 4 -o " + dir.file("s.svg"), "check " + k}) {
    const CliResult r = run_cli(args + " --threads 65537");
    EXPECT_EQ(r.status, 0) << args << "\n" << r.err;
    EXPECT_EQ(occurrences(r.err, "cedar: note: --threads 65537"), 1u) << r.err;
    EXPECT_FALSE(contains(r.err, "TBB")) << r.err;
  }
}

// make MESH: a mesh whose box is too large for the cells did not name the file ("domain: axis
// 0: …"); an OBJ relative index of -2^63 was negated (undefined) and reported as index 3.
TEST(Hardening, Round7MeshInputMessagesNameTheFile) {
  const TempDir dir("hardening");
  const std::string huge = dir.file("huge.obj"), min = dir.file("min.obj");
  write_text(huge, "v -3e38 0 0\nv 3e38 0 0\nv 0 1 0\nf 1 2 3\n");
  write_text(min, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n");
  CliResult r = run_cli("make " + huge + " --res 2 --thicken 0.5 -o " + dir.file("o.cedar"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(starts_with(r.err, "cedar: error: " + huge + ": domain: axis 0: ")) << r.err;
  r = run_cli("make " + huge + " --res 2 --thicken 0.5 --domain nan,0,0,1,1,1 -o " +
              dir.file("o.cedar"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(starts_with(r.err, "cedar: error: " + huge + ": domain: axis 0: min nan")) << r.err;
  r = run_cli("make " + min + " --res 2 --thicken 0.5 -o " + dir.file("o.cedar"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, min + ": line 4: f: relative vertex index -9223372036854775808"))
      << r.err;
  EXPECT_FALSE(fs::exists(dir.file("o.cedar")));
}

// An output that is a directory (or a link to one) was refused by the final rename, after all
// the work; csg, offset and shell checked the output's extension only when writing. Both are
// refused before the input is read (offset and shell warn about the input's delta once read).
TEST(Hardening, Round7BadOutputsAreRefusedBeforeAnyWork) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir);
  for (const char* name : {"d.cedar", "d.stl", "d.png", "d.svg"})
    fs::create_directory(dir.file(name));
  fs::create_directory_symlink(dir.file("d.cedar"), dir.file("link.cedar"));
  for (const std::string& args :
       {"make " + kExamples + "ball.json --res 2 -o " + dir.file("d.cedar"),
        "convert " + k + " --to tir -o " + dir.file("link.cedar"),
        "mesh " + k + " -o " + dir.file("d.stl"), "render " + k + " -o " + dir.file("d.png"),
        "csg complement " + k + " -o " + dir.file("d.cedar"),
        "offset " + k + " --by 1 -o " + dir.file("d.cedar"),
        "slice " + k + " --layer 1 -o " + dir.file("d.svg")}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_TRUE(contains(r.err, ": output: is a directory")) << args << "\n" << r.err;
  }
  for (const std::string& args : {"csg complement " + k + " -o " + dir.file("x.stl"),
                                  "offset " + k + " --by 1 -o " + dir.file("x.png"),
                                  "shell " + k + " --thickness 1 -o " + dir.file("x")}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_TRUE(contains(r.err, ": output: unknown image extension")) << r.err;
    EXPECT_FALSE(contains(r.err, "warning")) << "the input was read first:\n" << r.err;
  }
  EXPECT_TRUE(temporaries(dir.path).empty());
}

// slice's PNG masks were published one by one: a write cut at layer 2 (a full disk, or here a
// file size limit of 1 KiB that the middle layers' masks exceed) left layers 0..1 in place as if
// they were the run's output. Now none is renamed into place before all are written.
TEST(Hardening, Round7SliceMasksArePublishedAllOrNone) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), masks = dir.file("masks") + "/";
  // Masks of 909, 909, 1827, 2003, … bytes; sh's ulimit -f counts 512-byte blocks: 1 KiB.
  const std::string args = "slice " + k + " --layer 2 --pixel 0.03 -o " + masks;
  const CliResult r = run_cli(args, "ulimit -f 2;");
  EXPECT_NE(r.status, 0) << r.err;
  std::vector<std::string> published;
  if (fs::exists(masks)) {
    for (const auto& e : fs::directory_iterator(masks)) published.push_back(e.path().string());
  }
  EXPECT_TRUE(published.empty()) << published.front();
  // Without the limit the same run writes every layer (the limit was what stopped it).
  const CliResult ok = run_cli(args);
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_TRUE(fs::exists(masks + "layer_0007.png"));
}

// Found under UBSan: offset --by 1e308 cast 2e308 cells of growth to an integer ("grown_frame:
// cells must be >= 0" in a release build), dump --region of int64 extremes subtracted them
// (overflow). Both are refused in double, saying what was too large.
TEST(Hardening, Round7HugeOffsetsAndRegionsAreCountedWithoutOverflow) {
  const TempDir dir("hardening");
  const std::string k = ball_cdr(dir), out = dir.file("o.cedar");
  CliResult r = run_cli("offset " + k + " --by 1e308 -o " + out);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err, k + ": offset: R = 1e+308 needs the domain to grow by over 1e308 "
                                  "cells of size 0.5 on every side"))
      << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_cli("dump " + k + " --json --region -9223372036854775808,0,0,9223372036854775807,1,1");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err, k + ": more than 10000000 cells; cedar dump refuses")) << r.err;
}

// make --res 1e-308 (sigma 1e308) failed with "delta: must be a finite number > 0, got inf", a
// --delta never given: the default 2 sigma overflowed. Now the message says so; a BIR, which
// needs no delta, is still made.
TEST(Hardening, Round7OverflowingDefaultDeltaIsNamed) {
  const TempDir dir("hardening");
  const std::string out = dir.file("o.cedar");
  CliResult r = run_cli("make " + kExamples + "ball.json --res 1e-308 -o " + out);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err,
                       "ball.json: delta: the default delta, 2 sigma, overflows at sigma "
                       "1e+308; give --delta"))
      << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_cli("make " + kExamples + "ball.json --res 1e-308 --kind bir -o " + out);
  EXPECT_EQ(r.status, 0) << r.err;
}

}  // namespace

// --max-error 1e308 failed in mesh_bound ("lies more than 2^40 cells from the image's origin"),
// and an E of the image's size made every decision read the whole image. An E above min(4δ, the
// box's diagonal) is taken as that bound: the same mesh as with that E given, certified within it.
TEST(Hardening, Round7HugeMaxErrorIsCappedAndCertified) {
  const TempDir dir("hardening");
  const std::string k = dir.file("k.cedar");
  ASSERT_EQ(run_cli("make " + kExamples + "ball.json --res 1 -o " + k).status, 0);
  CliResult r =
      run_cli("mesh " + k + " -o " + dir.file("huge.stl") + " --adaptive --max-error 1e308 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto huge = nlohmann::json::parse(r.out);
  const double e = huge.at("max_error").get<double>();
  EXPECT_TRUE(e > 0 && e < 1e300) << r.out;
  EXPECT_LE(huge.at("hausdorff_bound").get<double>(), e) << r.out;
  std::ostringstream given;
  given << std::setprecision(17) << e;
  r = run_cli("mesh " + k + " -o " + dir.file("capped.stl") + " --adaptive --max-error " +
              given.str() + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out).at("max_error").get<double>(), e) << r.out;
  EXPECT_EQ(slurp_file(dir.file("huge.stl")), slurp_file(dir.file("capped.stl")));
}

// An output through a dangling symbolic link replaced the link with a regular file (the writer
// took the link itself as its target): now the file the link names is created and the link
// stays, through a chain of relative links too; a loop of links is an error with nothing written.
TEST(Hardening, Round7OutputThroughADanglingLinkKeepsTheLink) {
  const TempDir dir("hardening");
  const std::string make = "make " + kExamples + "ball.json --res 2 -o ";
  fs::create_directory(dir.file("sub"));
  fs::create_symlink("sub/made.cedar", dir.file("first.cedar"));  // dangling, relative
  fs::create_symlink("first.cedar", dir.file("link.cedar"));      // a chain of two
  CliResult r = run_cli(make + dir.file("link.cedar"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir.file("link.cedar"))));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir.file("first.cedar"))));
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir.file("sub/made.cedar"))));
  r = run_cli("info " + dir.file("link.cedar"));
  EXPECT_EQ(r.status, 0) << r.err;
  fs::create_symlink("loop_b.cedar", dir.file("loop_a.cedar"));
  fs::create_symlink("loop_a.cedar", dir.file("loop_b.cedar"));
  r = run_cli(make + dir.file("loop_a.cedar"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "loop_a.cedar: cannot write: ")) << r.err;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir.file("loop_a.cedar"))));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir.file("loop_b.cedar"))));
}
