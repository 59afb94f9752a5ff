// cedar shell A --thickness T [--outward] [--drain X,Y,Z,D[,AX,AY,AZ] …] -o OUT [--json]
// Issue 15: hollowing with a certified minimum wall thickness — A ∖ (A ⊖ B_T), or (A ⊕ B_T) ∖ A
// with --outward, then the drain holes subtracted (include/cedar/operations.hpp,
// docs/operations.md "Shell"). A drain is a cylinder of diameter D from the point (in the cavity)
// along the axis (default +z; in 2-D X,Y,D[,AX,AY] with default +y) out through the wall.

#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/operations.hpp"
#include "commands.hpp"
#include "operation_report.hpp"

namespace cedar::cli {
namespace {

struct ShellArgs {
  std::string input, output;
  double thickness = 0;
  bool outward = false, json = false;
  std::vector<std::string> drains;
  int threads = 0;
};

std::vector<double> numbers(const std::string& text) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(x)) {
      throw CLI::ValidationError("--drain " + text + ": '" + item + "' is not a finite number");
    }
    v.push_back(x);
  }
  return v;
}

template <int n>
Drain<n> parse_drain(const std::string& text) {
  const std::vector<double> v = numbers(text);
  if (v.size() != static_cast<std::size_t>(n + 1) &&
      v.size() != static_cast<std::size_t>(2 * n + 1)) {
    throw CLI::ValidationError("--drain " + text + ": expected " + std::to_string(n + 1) + " or " +
                               std::to_string(2 * n + 1) + " numbers for a " + std::to_string(n) +
                               "-D image (point, diameter[, axis])");
  }
  Drain<n> d;
  for (int i = 0; i < n; ++i) d.point[i] = v[static_cast<std::size_t>(i)];
  d.diameter = v[static_cast<std::size_t>(n)];
  if (!(d.diameter > 0))
    throw CLI::ValidationError("--drain " + text + ": the diameter must be > 0");
  double length = 0;
  for (int i = 0; i < n; ++i) {
    d.axis[i] = v.size() > static_cast<std::size_t>(n + 1) ? v[static_cast<std::size_t>(n + 1 + i)]
                                                           : (i == n - 1 ? 1.0 : 0.0);
    length += d.axis[i] * d.axis[i];
  }
  if (!(length > 0)) throw CLI::ValidationError("--drain " + text + ": the axis must not be 0");
  return d;
}

}  // namespace

void add_shell_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "shell", "Hollow a CDR: a wall at least T thick, certified, with optional drain holes");
  auto a = std::make_shared<ShellArgs>();
  cmd->add_option("IN", a->input, "Input CDR (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("--thickness", a->thickness, "Wall thickness T in world units")
      ->required()
      ->check(positive_number());
  cmd->add_flag("--outward", a->outward, "The shell around the outside (A + B_T minus A: a mould)");
  cmd->add_option("--drain", a->drains,
                  "Drain hole X,Y,Z,D[,AX,AY,AZ]: diameter D from the point along the axis "
                  "(default z) out through the wall; repeatable")
      ->take_all()
      ->allow_extra_args(false);
  cmd->add_option("-o,--output", a->output, "Output image, format by extension")->required();
  add_format_version_option(cmd);
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")->check(non_negative_number());
  cmd->add_flag("--json", a->json, "Print the report as one JSON object (docs/cli.md)");
  cmd->callback([a] {
    refuse_output_over_input(a->output, {a->input});  // before any work (issue 11, bug 7)
    check_image_output(a->output);
    // "k.cedar: grown_frame: …" (issue 11: every message names a file first).
    naming_file({a->input, a->output}, [&] {
      visit_cdr(a->input, "shell", a->threads, [&](const auto& im) {
        constexpr int n = image_dimension<std::decay_t<decltype(im)>>;
        ShellOptions<n> options;
        options.outward = a->outward;
        for (const std::string& d : a->drains) options.drains.push_back(parse_drain<n>(d));
        warn_about_delta<n>(a->input, im, a->thickness, true);
        run_operation(
            "shell", a->output, a->json, a->threads,
            [&](const Exec& exec) {
              ShellOptions<n> o = options;
              o.exec = exec;
              return shell_with_stats<n>(im, a->thickness, o);
            },
            {{"thickness", a->thickness}, {"outward", a->outward}, {"drains", a->drains.size()}});
      });
    });
  });
}

}  // namespace cedar::cli
