// cedar check FILE [--shape SCENE|MESH] [--json] [--require-tight] [--threads T]: SPEC §5 —
// consistency and maximality always, correctness and tightness against a scene or a mesh when one
// is given. Exit 0 only when no claim is violated: consistency and correctness fail the check, and
// so does a correctness check that decided no claim at all (every claim undecided). Tightness and
// maximality measure how much the image leaves unsaid — reported, and failing only on request
// (--require-tight): a CDR converted from a TIR or resampled is correct for the shape but never
// tight for it, and a CDR made from a shape is rarely maximal — see docs/decisions.md.

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh_import.hpp"
#include "cedar/properties.hpp"
#include "cedar/scene.hpp"
#include "check_hook.hpp"
#include "commands.hpp"
#include "output.hpp"
#include "progress.hpp"

namespace cedar::cli {
namespace {

nlohmann::json to_json(const PropertyReport& r, bool lost_steps, bool slack) {
  nlohmann::json j = {{"checked", r.checked}, {"violated", r.violated}, {"undecided", r.undecided}};
  nlohmann::json worst = nlohmann::json::array();
  for (const CellReport& c : r.worst) {
    worst.push_back({{"index", c.index},
                     {"centre", c.centre},
                     {"value", c.value},
                     {"slack", c.slack},
                     {"what", c.what}});
  }
  j["worst"] = worst;
  if (!r.note.empty()) j["note"] = r.note;
  if (lost_steps) {
    nlohmann::json h = nlohmann::json::object();
    for (const auto& [k, v] : r.lost_steps) h[std::to_string(k)] = v;
    j["lost_steps"] = h;
  }
  if (slack) {
    j["improvable"] = r.improvable;
    j["mean_slack"] = r.mean_slack;
  }
  return j;
}

std::string short_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

void print_text(const std::string& name, const PropertyReport& r) {
  std::cout << name << std::string(12 - name.size(), ' ') << r.checked << " checked, ";
  if (name == "maximal") {
    std::cout << r.improvable << " could grow (not maximal), " << r.undecided
              << " undecided; mean slack " << short_number(r.mean_slack) << " gamma\n";
  } else if (name == "tight") {
    std::cout << r.violated << " loose (lower than the shape allows), " << r.undecided
              << " undecided\n";
  } else {
    std::cout << r.violated << " violated, " << r.undecided << " undecided\n";
  }
  if (!r.note.empty()) std::cout << "            note: " << r.note << "\n";
  for (std::size_t k = 0; k < r.worst.size() && k < 3; ++k) {
    const CellReport& c = r.worst[k];
    std::string at;
    for (std::size_t i = 0; i < c.index.size(); ++i)
      at += (i ? ", " : "") + std::to_string(c.index[i]);
    std::cout << "            cell (" << at << ") value " << c.value << ", slack "
              << short_number(c.slack) << " gamma: " << c.what << "\n";
  }
}

bool is_mesh_shape(const std::string& path) {
  std::string e = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  for (char& c : e) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return e == ".stl" || e == ".obj" || e == ".ply" || e == ".3mf";
}

template <int n>
bool check(const std::string& path, const Cdr<n>& cdr, const std::string& scene_path, bool as_json,
           bool require_tight, double thicken, int threads) {
  nlohmann::json out;
  out["file"] = path;
  // A progress bar per check on a terminal (issue 11); none in pipes, logs or tests.
  // cedar-mpi: each rank scans its chunks, rank 0 merges the parts (check_hook.hpp); the check's
  // name says what is checked, so that rank 0 refuses a rank checking another file or shape.
  const auto options = [&](ProgressBar& bar, const std::string& check) {
    CheckOptions o;
    o.exec.threads = threads;
    o.exec.progress = [&bar](double f) { bar.update(f); };
    split_check(o, check + " of " + path + (scene_path.empty() ? "" : " against " + scene_path));
    return o;
  };
  ProgressBar consistency_bar("cedar check " + path + ": consistent");
  const PropertyReport consistent =
      check_consistent<n>(cdr, options(consistency_bar, "consistent"));
  consistency_bar.finish();
  ProgressBar maximality_bar("cedar check " + path + ": maximal");
  const PropertyReport maximal = check_maximal<n>(cdr, options(maximality_bar, "maximal"));
  maximality_bar.finish();
  bool ok = consistent.violated == 0;
  out["consistent"] = to_json(consistent, false, false);
  out["maximal"] = to_json(maximal, false, true);
  PropertyReport correct, tight;
  const bool mesh_shape = is_mesh_shape(scene_path);
  if (mesh_shape) {  // issue 13: against a mesh (src/verify/check_mesh_correct.cpp, _tight.cpp)
    if constexpr (n == 3) {
      const Mesh<3> mesh = read_mesh<3>(scene_path);
      const MeshSolid solid{thicken};
      ProgressBar correct_bar("cedar check " + path + ": correct");
      correct = check_correct(cdr, mesh, solid, options(correct_bar, "correct"));
      correct_bar.finish();
      ProgressBar tight_bar("cedar check " + path + ": tight");
      tight = check_tight(cdr, mesh, solid, options(tight_bar, "tight"));
      tight_bar.finish();
    } else {
      throw Error(scene_path + ": a mesh is 3-D, the image " + std::to_string(n) + "-D");
    }
  } else if (!scene_path.empty()) {
    const AnyScene any = load_scene(scene_path);
    if (dimension(any) != n) {
      throw Error(scene_path + ": dimension: the scene is " + std::to_string(dimension(any)) +
                  "-D, the image " + std::to_string(n) + "-D");
    }
    const Shape<n>& shape = std::get<Scene<n>>(any).shape;
    ProgressBar correct_bar("cedar check " + path + ": correct");
    correct = check_correct<n>(cdr, shape, options(correct_bar, "correct"));
    correct_bar.finish();
    ProgressBar tight_bar("cedar check " + path + ": tight");
    tight = check_tight<n>(cdr, shape, options(tight_bar, "tight"));
    tight_bar.finish();
  }
  if (!scene_path.empty()) {
    ok = ok && correct.violated == 0 && (!require_tight || tight.violated == 0);
    // Undecided is never a pass (SPEC §5): a check of correctness that decided no claim at all
    // has shown nothing, so it fails (issue 18). Tightness stays informational: it is always
    // undecided for a weak shape.
    if (correct.checked == correct.undecided) {
      ok = false;
      std::cerr << "cedar check: " << path << ": correctness against " << scene_path
                << " decided none of the image's " << correct.checked
                << " claims (all undecided)\n";
    }
    out["correct"] = to_json(correct, false, false);
    out["tight"] = to_json(tight, true, false);
  }
  if (as_json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "file        " << path << "\n";
    print_text("consistent", consistent);
    print_text("maximal", maximal);
    if (!scene_path.empty()) {
      print_text("correct", correct);
      print_text("tight", tight);
    }
    std::cout << (ok ? "ok" : "FAILED") << "\n";
  }
  return ok;
}

}  // namespace

void add_check_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "check", "Check a CDR: consistency, maximality, and with --shape correctness and tightness");
  auto path = std::make_shared<std::string>();
  auto scene = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  auto require_tight = std::make_shared<bool>(false);
  auto thicken = std::make_shared<double>(0.0);
  auto threads = std::make_shared<int>(0);
  cmd->add_option("FILE", *path, "CDR image file (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("--shape", *scene,
                  "Scene the image should represent (JSON), or a mesh (.stl .obj .ply .3mf)");
  cmd->add_option("--thicken", *thicken, "With a mesh: the image is of the mesh thickened by T")
      ->check(non_negative_number());
  cmd->add_flag("--json", *as_json,
                "Print {consistent, maximal, correct, tight} as one JSON object");
  cmd->add_flag("--require-tight", *require_tight,
                "Fail also when a value is lower than the shape allows (for images made "
                "directly from the shape; converted images are correct but not tight)");
  cmd->add_option("--threads", *threads, "Worker threads (0: all)")->check(non_negative_number());
  cmd->callback([path, scene, as_json, require_tight, thicken, threads] {
    const AnyImage image = read_image_threads(*path, *threads);
    const bool ok = std::visit(
        [&](const auto& im) -> bool {
          using I = std::decay_t<decltype(im)>;
          if constexpr (I::kind == ImageKind::cdr) {
            return check(*path, im, *scene, *as_json, *require_tight, *thicken,
                         threads_option(*threads));
          } else {
            throw Error(*path + ": holds a " + std::string(image_kind_name(I::kind)) +
                        "; cedar check checks CDRs (convert it first: cedar convert " + *path +
                        " --to cdr -o ...)");
          }
        },
        image);
    if (!ok) throw CheckFailed();
  });
}

}  // namespace cedar::cli
