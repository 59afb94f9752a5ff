// cedar scene FILE [--json]: validates a scene and prints its tree, dimension, domain and a
// certified bounding box of the shape (SPEC §2).

#include <iostream>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/scene.hpp"
#include "commands.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

template <int n>
std::string box_text(const Box<n>& b) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    if (i) s += " x ";
    s += "[" + format_number(b.lo[i]) + ", " + format_number(b.hi[i]) + "]";
  }
  return s;
}

template <int n>
nlohmann::json box_json(const Box<n>& b) {
  nlohmann::json lo = nlohmann::json::array(), hi = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    lo.push_back(b.lo[i]);
    hi.push_back(b.hi[i]);
  }
  return {{"min", lo}, {"max", hi}};
}

const char* certification_text(const Node& root) {
  if (root.exact()) return "exact: the interval contains the signed distance";
  if (root.upper)
    return "weak, upper bound: certifies inside and outside; may under-report distances inside";
  if (root.lower)
    return "weak, lower bound: certifies inside and outside; may under-report distances outside";
  return "weak: certifies inside and outside; may under-report distances";
}

template <int n>
void print_scene(const Scene<n>& scene, const std::string& path, bool as_json) {
  const Bounds<n> bounds = scene.shape.bounds();
  const Tape<n>& tape = scene.shape.tape();
  using Kind = typename Bounds<n>::Kind;
  if (as_json) {
    nlohmann::json j;
    j["source"] = path;
    j["dimension"] = n;
    j["description"] = scene.description;
    if (scene.expect) {
      nlohmann::json e = {{"components", scene.expect->components},
                          {"cavities", scene.expect->cavities}};
      e["genus"] = scene.expect->genus ? nlohmann::json(*scene.expect->genus) : nlohmann::json();
      j["expect"] = e;
    } else {
      j["expect"] = nullptr;
    }
    j["domain"] = scene.domain ? box_json<n>(*scene.domain) : nlohmann::json(nullptr);
    nlohmann::json b;
    b["kind"] = bounds.kind == Kind::bounded ? "bounded"
                : bounds.kind == Kind::empty ? "empty"
                                             : "unbounded";
    if (bounds.kind == Kind::bounded) b.update(box_json<n>(bounds.box));
    j["bounds"] = b;
    j["exact"] = scene.shape.exact();
    j["upper_bound"] = scene.shape.root().upper;
    j["lower_bound"] = scene.shape.root().lower;
    j["tape_instructions"] = tape.size();
    j["tape_parameters"] = tape.interval_params().size();
    j["tree"] = scene.shape.describe();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << "scene      " << path << "\n";
  if (!scene.description.empty()) std::cout << "about      " << scene.description << "\n";
  if (scene.expect) {
    const auto counted = [](int k, const char* one, const char* many) {
      return std::to_string(k) + " " + (k == 1 ? one : many);
    };
    std::cout << "expect     " << counted(scene.expect->components, "component", "components")
              << ", "
              << (n == 2 ? counted(scene.expect->cavities, "hole", "holes")
                         : counted(scene.expect->cavities, "cavity", "cavities"));
    if (scene.expect->genus) std::cout << ", genus " << *scene.expect->genus;
    std::cout << "\n";
  }
  std::cout << "dimension  " << n << "\n";
  std::cout << "domain     "
            << (scene.domain ? box_text<n>(*scene.domain) : "(not set in the scene)") << "\n";
  std::cout << "bounds     ";
  switch (bounds.kind) {
    case Kind::bounded:
      std::cout << box_text<n>(bounds.box) << "  (certified enclosure of the shape)";
      break;
    case Kind::empty:
      std::cout << "empty (the shape has no points)";
      break;
    case Kind::unbounded:
      std::cout << "unbounded (no certified bounding box: the shape contains a half-space or a "
                   "complement)";
      break;
  }
  std::cout << "\n";
  std::cout << "distance   " << certification_text(scene.shape.root()) << "\n";
  std::cout << "tape       " << tape.size() << " instructions, " << tape.interval_params().size()
            << " parameters\n";
  std::cout << "tree\n";
  std::string tree = scene.shape.describe();
  std::size_t start = 0;
  while (start < tree.size()) {
    const std::size_t end = tree.find('\n', start);
    std::cout << "  " << tree.substr(start, end - start) << "\n";
    start = end == std::string::npos ? tree.size() : end + 1;
  }
}

}  // namespace

void add_scene_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "scene", "Validate a scene file and print its tree, domain and bounding box");
  auto path = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "Scene file (JSON, see docs/scene.md)")->required();
  cmd->add_flag("--json", *as_json, "Print the result as one JSON object");
  cmd->callback([path, as_json] {
    const AnyScene scene = load_scene(*path);
    std::visit([&](const auto& s) { print_scene(s, *path, *as_json); }, scene);
  });
}

}  // namespace cedar::cli
