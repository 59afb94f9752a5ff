// cedar experiment accuracy [-o DIR] [--res LIST] [--bits LIST] [--quick] [--threads T]
//                           [--ply-res R] [--no-openvdb] [--no-plots]
// SPEC §8 [seed ch. 10]: the accuracy study on the test ball, its tables, CSVs, JSON, coloured
// meshes, and the figures drawn by experiments/plot.py (matplotlib, under /usr/bin/python3).

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "accuracy_study.hpp"
#include "cedar/error.hpp"
#include "commands.hpp"
#include "output.hpp"

namespace cedar::cli {
namespace {

struct ExperimentArgs {
  std::string dir = "results";
  std::vector<int> res, bits;
  bool quick = false, no_openvdb = false, no_plots = false;
  int threads = 0, ply_res = -1;
};

/// experiments/plot.py: $CEDAR_PLOT_SCRIPT, else the source tree's copy.
std::string plot_script() {
  if (const char* env = std::getenv("CEDAR_PLOT_SCRIPT"); env && *env) return env;
  return std::string(CEDAR_SOURCE_DIR) + "/experiments/plot.py";
}

/// Runs /usr/bin/python3 plot.py DIR (Debian's matplotlib loads only under /usr/bin/python3).
/// Returns the exit status, or -1 when it could not start.
int run_plot(const std::string& script, const std::string& dir) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const char* argv[] = {"/usr/bin/python3", script.c_str(), dir.c_str(), nullptr};
    ::execv(argv[0], const_cast<char* const*>(argv));
    std::_Exit(127);
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void run(const ExperimentArgs& a) {
  experiments::StudyOptions o;
  if (a.quick) {
    o.res = {1, 2, 4, 8};
    o.bits = {4, 6, 8};
    o.ply_res = 2;
  }
  if (!a.res.empty()) o.res = a.res;
  if (!a.bits.empty()) o.bits = a.bits;
  if (a.ply_res >= 0) o.ply_res = a.ply_res;
  o.threads = threads_option(a.threads);
  o.openvdb = !a.no_openvdb;
  std::error_code ec;
  std::filesystem::create_directories(a.dir, ec);
  if (ec) throw Error(a.dir + ": cannot create the output directory: " + ec.message());
  o.scratch = a.dir;
  o.progress = [](const std::string& what, double fraction) {
    std::fprintf(stderr, "[%3d%%] %s\n", static_cast<int>(fraction * 100 + 0.5), what.c_str());
  };
  const experiments::StudyResult result = experiments::run_accuracy_study(o);
  experiments::write_study(a.dir, result);
  std::cout << experiments::study_summary(result);
  std::cout << "wrote " << a.dir << "/{table_vertex,table_normal}.{md,csv}, counts.csv, "
            << "storage.csv, results.json" << (result.coloured.empty() ? "" : ", meshes/*.ply")
            << "\n";
  if (a.no_plots) return;
  const std::string script = plot_script();
  if (!std::filesystem::exists(script) || !std::filesystem::exists("/usr/bin/python3")) {
    std::cerr << "cedar: warning: no figures: " << script
              << " or /usr/bin/python3 is missing (scripts/install-deps.sh installs "
                 "python3-matplotlib)\n";
    return;
  }
  const int status = run_plot(script, a.dir);
  if (status != 0)
    throw Error(script + ": drawing the figures failed (exit status " + std::to_string(status) +
                "); the tables in " + a.dir + " are complete");
  std::cout << "wrote " << a.dir << "/figures/*.png\n";
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("experiment", "Run a study of the seed's chapter 10 (SPEC §8)");
  cmd->require_subcommand(1);
  auto* accuracy = cmd->add_subcommand(
      "accuracy", "Accuracy of boundary extraction on the test ball: BIR, CDR and OpenVDB");
  auto a = std::make_shared<ExperimentArgs>();
  accuracy->add_option("-o,--output", a->dir, "Output directory")->capture_default_str();
  accuracy->add_option("--res", a->res, "Resolutions 1/sigma in 1/mm, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(1, 256));
  accuracy->add_option("--bits", a->bits, "CDR bits per value, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(2, 32));
  accuracy->add_flag("--quick", a->quick,
                     "Small study: 1/sigma in {1, 2, 4, 8}, b in {4, 6, 8}, meshes at 1/sigma = 2");
  accuracy->add_option("--threads", a->threads, "Worker threads (0: all)")
      ->check(non_negative_number());
  accuracy
      ->add_option("--ply-res", a->ply_res,
                   "Resolution of the coloured PLY meshes (0: none; default 4, quick 2)")
      ->check(non_negative_number());
  accuracy->add_flag("--no-openvdb", a->no_openvdb, "Leave out the OpenVDB rows");
  accuracy->add_flag("--no-plots", a->no_plots, "Do not run experiments/plot.py");
  accuracy->callback([a] { run(*a); });
}

}  // namespace cedar::cli
