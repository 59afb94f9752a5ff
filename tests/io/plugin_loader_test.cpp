// libcedar's plugins (src/io/plugin_loader.hpp): where the OpenVDB plugin is looked for, and what
// a user sees when it is missing or broken — the file, the plugin path tried and the reason
// (dlerror), exit status 1, nothing written. The CLI is run with CEDAR_PLUGIN_DIR pointed at
// directories made here.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cedar/error.hpp"
#include "io/plugin_loader.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using cedar::test::CliResult;
using cedar::test::TempDir;

const std::string kBall = std::string(CEDAR_SOURCE_DIR) + "/examples/ball.json";

CliResult cedar_with_plugins(const std::string& dir, const std::string& args) {
  return cedar::test::run_cli(args, "CEDAR_PLUGIN_DIR='" + dir + "'");
}

/// The files of `dir` (the outputs and any temporary file a failed write left).
std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

TEST(PluginLoader, OverrideIsTheOnlyDirectoryAndDefaultsStartNextToTheBinary) {
  ASSERT_EQ(::setenv("CEDAR_PLUGIN_DIR", "/some/where", 1), 0);
  EXPECT_EQ(cedar::io_detail::plugin_directories(), std::vector<std::string>{"/some/where"});
  ASSERT_EQ(::unsetenv("CEDAR_PLUGIN_DIR"), 0);
  const std::vector<std::string> dirs = cedar::io_detail::plugin_directories();
  ASSERT_FALSE(dirs.empty());
  // This test program holds libcedar: the first directory is its own, bin → lib/cedar applied.
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  EXPECT_EQ(dirs[0],
            (exe.parent_path() / CEDAR_TEST_PLUGIN_RELATIVE_DIR).lexically_normal().string());
  EXPECT_NE(std::find(dirs.begin(), dirs.end(),
                      fs::path(CEDAR_TEST_PLUGIN_BUILD_DIR).lexically_normal().string()),
            dirs.end());
}

/// The directories `dirs`, one string for a message.
std::string joined(const std::vector<std::string>& dirs) {
  std::string s = "{";
  for (const std::string& d : dirs) s += " " + d;
  return s + " }";
}

// add_plugin_directory (find_package(cedar)'s generated source calls it for a consumer): the
// directories it names come after CEDAR_PLUGIN_DIR — which still stands alone — and before the
// binary's own, in the order added, each once. The directories added stay added for the rest of
// the process, so this runs in a child process of its own (a death test): the other tests of this
// program, in whatever order or repetition (--gtest_shuffle, --gtest_repeat), see a program that
// added none.
/// The checks of AddedDirectoriesComeFirstAfterTheOverride, run in its child process: writes what
/// was wrong to stderr and exits 0 only when nothing was.
[[noreturn]] void check_added_directories_and_exit() {
  std::string why;
  if (::unsetenv("CEDAR_PLUGIN_DIR") != 0) why += "unsetenv failed\n";
  const std::vector<std::string> before = cedar::io_detail::plugin_directories();
  cedar::io_detail::add_plugin_directory("/added/one/");
  cedar::io_detail::add_plugin_directory("/added/./two");
  cedar::io_detail::add_plugin_directory("/added/one");
  cedar::io_detail::add_plugin_directory("");
  std::vector<std::string> want = {"/added/one", "/added/two"};
  want.insert(want.end(), before.begin(), before.end());
  if (const auto got = cedar::io_detail::plugin_directories(); got != want)
    why += "added: got " + joined(got) + ", want " + joined(want) + "\n";
  if (::setenv("CEDAR_PLUGIN_DIR", "/some/where", 1) != 0) why += "setenv failed\n";
  const std::vector<std::string> alone = {"/some/where"};
  if (const auto got = cedar::io_detail::plugin_directories(); got != alone)
    why += "with CEDAR_PLUGIN_DIR: got " + joined(got) + ", want " + joined(alone) + "\n";
  std::fputs(why.c_str(), stderr);
  std::fflush(stderr);
  std::_Exit(why.empty() ? 0 : 1);
}

TEST(PluginLoader, AddedDirectoriesComeFirstAfterTheOverride) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(check_added_directories_and_exit(), ::testing::ExitedWithCode(0), "");
}

TEST(PluginLoader, MissingPluginNamesFileAndPathTriedAndWritesNothing) {
  const TempDir plugins("cedar_no_plugins"), out("cedar_plugin_out");
  const std::string vdb = out.file("ball.vdb");
  const CliResult r =
      cedar_with_plugins(plugins.path.string(), "make " + kBall + " --res 4 -o " + vdb);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err,
            "cedar: error: " + vdb +
                ": .vdb files need cedar's OpenVDB plugin: libcedar_vdb.so not found (tried " +
                plugins.file("libcedar_vdb.so") +
                "; set CEDAR_PLUGIN_DIR to the directory that holds it)\n");
  EXPECT_TRUE(files_in(out.path).empty());
  // Reading: the same message, naming the input.
  const std::string native = out.file("ball.cedar");
  ASSERT_EQ(cedar::test::run_cli("make " + kBall + " --res 4 -o " + vdb).status, 0);
  const CliResult info =
      cedar_with_plugins(plugins.path.string(), "convert " + vdb + " -o " + native);
  EXPECT_EQ(info.status, 1);
  EXPECT_NE(info.err.find("cedar: error: " + vdb +
                          ": .vdb files need cedar's OpenVDB plugin: "
                          "libcedar_vdb.so not found (tried " +
                          plugins.file("libcedar_vdb.so")),
            std::string::npos)
      << info.err;
  EXPECT_FALSE(fs::exists(native));
}

TEST(PluginLoader, BrokenPluginNamesItsPathAndDlerror) {
  const TempDir plugins("cedar_bad_plugins"), out("cedar_plugin_out");
  const std::string vdb = out.file("ball.vdb"), plugin = plugins.file("libcedar_vdb.so");
  {
    std::ofstream f(plugin);
    f << std::string(200, 'x') << "\n";  // not an ELF file
  }
  CliResult r = cedar_with_plugins(plugins.path.string(), "make " + kBall + " --res 4 -o " + vdb);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(
      r.err.rfind("cedar: error: " + vdb +
                      ": .vdb files need cedar's OpenVDB plugin: cannot load " + plugin + ": ",
                  0),
      0u)
      << r.err;
  EXPECT_NE(r.err.find("invalid ELF header"), std::string::npos) << r.err;  // dlerror's reason
  EXPECT_TRUE(files_in(out.path).empty());
  // A shared object without the plugin's entry point (libz): dlsym's reason.
  fs::copy_file(CEDAR_TEST_SOME_SHARED_OBJECT, plugin, fs::copy_options::overwrite_existing);
  r = cedar_with_plugins(plugins.path.string(), "make " + kBall + " --res 4 -o " + vdb);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(": .vdb files need cedar's OpenVDB plugin: cannot load " + plugin + ": "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("undefined symbol: cedar_vdb_plugin"), std::string::npos) << r.err;
  EXPECT_TRUE(files_in(out.path).empty());
}

// library_symbol (lib3mf's loader, io/threemf.cpp): dlopen's own search by soname.
TEST(PluginLoader, LibraryBySonameGivesItsSymbolsOrNamesTheReason) {
  using cedar::io_detail::library_symbol;
  EXPECT_NE(library_symbol("libz.so.1", "zlibVersion", "a.3mf", "needs"), nullptr);
  try {
    library_symbol("libcedar-no-such-library.so.9", "f", "a.3mf", ".3mf files need lib3mf");
    ADD_FAILURE() << "no error";
  } catch (const cedar::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("a.3mf: .3mf files need lib3mf: cannot load "
                                          "libcedar-no-such-library.so.9: ",
                                          0),
              0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  try {
    library_symbol("libz.so.1", "cedar_no_such_symbol", "a.3mf", ".3mf files need lib3mf");
    ADD_FAILURE() << "no error";
  } catch (const cedar::Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.3mf: .3mf files need lib3mf: cannot load libz.so.1: "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("undefined symbol: cedar_no_such_symbol"),
              std::string::npos)
        << e.what();
  }
}

TEST(PluginLoader, OverrideAtTheBuiltPluginGivesTheSameBytes) {
  const TempDir out("cedar_plugin_out");
  ASSERT_EQ(cedar::test::run_cli("make " + kBall + " --res 4 -o " + out.file("a.vdb")).status, 0);
  const CliResult r = cedar_with_plugins(CEDAR_TEST_PLUGIN_BUILD_DIR,
                                         "make " + kBall + " --res 4 -o " + out.file("b.vdb"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(cedar::test::slurp_file(out.file("a.vdb")), cedar::test::slurp_file(out.file("b.vdb")));
  EXPECT_FALSE(cedar::test::slurp_file(out.file("a.vdb")).empty());
}

}  // namespace
