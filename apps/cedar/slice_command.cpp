// cedar slice IN --layer H [--start Z0] [--axis x|y|z|0|1|2] [--sigma S] -o OUT
//             [--pixel P] [--uncertain] [--json] [--threads T]
// Issue 16, docs/slices.md: certified print slices of a 3-D CDR — layers cut at Z0 + (i + ½)H
// below the top of the domain, each a 2-D CDR of the section and its closed, nested contours
// with a certified bound — written by OUT: .svg (one <g> per layer), .cli (Common Layer
// Interface 2.0 ASCII) or a directory (OUT ending in /) of PNG masks.

#include <cctype>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/layer_files.hpp"
#include "cedar/slice.hpp"
#include "commands.hpp"
#include "output.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct SliceArgs {
  std::string input, output, axis = "z";
  double layer = 0.0;
  double start = std::numeric_limits<double>::quiet_NaN();
  double sigma = 0.0, pixel = 0.0;
  bool uncertain = false, json = false;
  bool sigma_given = false, pixel_given = false, start_given = false;
  int threads = 0;
};

enum class Target { svg, cli, masks };

Target target_of(const std::string& path) {
  if (!path.empty() && path.back() == '/') return Target::masks;
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".svg") return Target::svg;
  if (ext == ".cli") return Target::cli;
  throw Error(path +
              ": cedar slice writes .svg, .cli or a directory of PNG masks (an output "
              "ending in /), not this extension");
}

int axis_of(const std::string& text) {
  if (text == "x" || text == "0") return 0;
  if (text == "y" || text == "1") return 1;
  if (text == "z" || text == "2") return 2;
  throw Error("--axis: expected x, y, z, 0, 1 or 2, got \"" + text + "\"");
}

void run(const SliceArgs& a, const Cdr<3>& cdr) {
  const Target target = target_of(a.output);  // before any work: a bad output writes nothing
  const int axis = axis_of(a.axis);
  // 0 is "not given" inside; given, each must be a real value (--start nan was the default).
  if (a.sigma_given && !(a.sigma > 0.0 && std::isfinite(a.sigma))) {
    throw Error("--sigma: must be a finite number > 0, got " + format_number(a.sigma));
  }
  if (a.pixel_given && !(a.pixel > 0.0 && std::isfinite(a.pixel))) {
    throw Error("--pixel: must be a finite number > 0, got " + format_number(a.pixel));
  }
  if (a.start_given && !std::isfinite(a.start))
    throw Error("--start: must be a finite number, got " + format_number(a.start));
  SliceLayersOptions options;
  options.exec.threads = threads_option(a.threads);  // clamped (issue 11, bug 3)
  options.axis = axis;
  options.start = a.start;
  options.sigma = a.sigma;
  options.keep_sections = target == Target::masks;
  const std::vector<Layer> layers = slice_layers(cdr, a.layer, options);
  if (target == Target::svg) {
    const Frame<2> frame =
        a.sigma > 0.0 ? slice_frame(cdr.frame, axis, a.sigma) : slice_frame(cdr.frame, axis);
    write_layer_svg(a.output, layers, axis, frame);
  }
  if (target == Target::cli) write_cli_layers(a.output, layers);
  if (target == Target::masks) {
    MaskOptions mask;
    mask.pixel = a.pixel;
    mask.uncertain = a.uncertain;
    write_layer_masks(a.output, layers, mask);
  }
  double bound = 0.0;
  int outer = 0, holes = 0;
  for (const Layer& l : layers) {
    bound = std::max(bound, l.bound);
    outer += l.outer;
    holes += l.holes;
  }
  const char* names[] = {"x", "y", "z"};
  if (a.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const Layer& l : layers) {
      list.push_back({{"z", l.z},
                      {"outer", l.outer},
                      {"holes", l.holes},
                      {"area", l.area},
                      {"perimeter", l.perimeter},
                      {"bound", l.bound}});
    }
    const nlohmann::json j = {{"file", a.input},
                              {"output", a.output},
                              {"axis", names[axis]},
                              {"layer_height", a.layer},
                              {"start", layers.empty() ? 0.0 : layers.front().z - 0.5 * a.layer},
                              {"bound", bound},
                              {"layers", list}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "wrote " << a.output << ": " << layers.size() << " layers across " << names[axis]
              << " (" << format_number(layers.front().z) << " to " << format_number(layers.back().z)
              << ", every " << format_number(a.layer) << "), " << outer << " outer contours, "
              << holes << " holes\n"
              << "bound       " << format_number(bound)
              << " (every contour point lies within this distance of the section's boundary)\n";
  }
}

}  // namespace

void add_slice_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "slice", "Cut a 3-D CDR into certified print layers (.svg, .cli, or a directory of PNGs)");
  auto a = std::make_shared<SliceArgs>();
  cmd->add_option("IN", a->input, "3-D CDR file (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Layers file: .svg, .cli (Common Layer Interface 2.0 ASCII), or DIR/ for one PNG "
                  "mask per layer")
      ->required();
  cmd->add_option("--layer", a->layer, "Layer height H (world units, > 0)")->required();
  cmd->add_option("--start", a->start,
                  "Z0: layers are cut at Z0 + (i + 1/2) H (default: the bottom of the domain)");
  cmd->add_option("--axis", a->axis, "Build axis: x, y, z, 0, 1 or 2 (default z)");
  cmd->add_option("--sigma", a->sigma, "In-plane cell size of the layers (default: the CDR's)");
  cmd->add_option("--pixel", a->pixel, "PNG masks: pixel pitch (world units; default sigma)");
  cmd->add_flag("--uncertain", a->uncertain,
                "PNG masks: grey where the certificate decides nothing (default: the contours)");
  cmd->add_flag("--json", a->json, "Print the layers as one JSON object");
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all)")
      ->check(non_negative_number());
  cmd->callback([a, cmd] {
    a->sigma_given = cmd->count("--sigma") > 0;
    a->pixel_given = cmd->count("--pixel") > 0;
    a->start_given = cmd->count("--start") > 0;
    // Before any work: a bad output writes nothing (issue 11, bug 7); masks go to a directory.
    if (target_of(a->output) != Target::masks) refuse_output_over_input(a->output, {a->input});
    const AnyImage image = read_image_threads(a->input, a->threads);
    std::visit(
        [&](const auto& im) {
          using I = std::decay_t<decltype(im)>;
          if constexpr (std::is_same_v<I, Cdr<3>>) {
            naming_file({a->input, a->output}, [&] { run(*a, im); });
          } else {
            throw Error(a->input + ": holds " + describe_kind(I::kind, image_dimension<I>) +
                        "; cedar slice cuts 3-D CDRs (make one with cedar make or convert)");
          }
        },
        image);
  });
}

}  // namespace cedar::cli
