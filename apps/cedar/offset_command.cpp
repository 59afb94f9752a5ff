// cedar offset A --by R -o OUT [--json] [--threads T]
// Issue 15: the offset of a CDR by R (R > 0 grows, R < 0 shrinks), correct for A ⊕ B_R (A ⊖ B_|R|)
// for every shape A the input is correct for (include/cedar/operations.hpp, docs/operations.md
// "Offset"). Warns when |R| + 2σ > δ: the input knows too little beyond δ to certify the band of
// the offset shape, and advises remaking it with a larger --delta.

#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/operations.hpp"
#include "commands.hpp"
#include "operation_report.hpp"

namespace cedar::cli {
namespace {

struct OffsetArgs {
  std::string input, output;
  double by = 0;
  int threads = 0;
  bool json = false;
};

}  // namespace

void add_offset_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("offset", "Grow (R > 0) or shrink (R < 0) a CDR by R, certified");
  auto a = std::make_shared<OffsetArgs>();
  cmd->add_option("IN", a->input, "Input CDR (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("--by", a->by, "Offset distance R in world units (R < 0 shrinks)")->required();
  cmd->add_option("-o,--output", a->output, "Output image, format by extension")->required();
  add_format_version_option(cmd);
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")->check(non_negative_number());
  cmd->add_flag("--json", a->json, "Print the report as one JSON object (docs/cli.md)");
  cmd->callback([a] {
    if (!std::isfinite(a->by)) throw CLI::ValidationError("--by must be a finite number");
    refuse_output_over_input(a->output, {a->input});  // before any work (issue 11, bug 7)
    check_image_output(a->output);
    // "k.cedar: grown_frame: …" (issue 11: every message names a file first).
    naming_file({a->input, a->output}, [&] {
      visit_cdr(a->input, "offset", a->threads, [&](const auto& im) {
        constexpr int n = image_dimension<std::decay_t<decltype(im)>>;
        warn_about_delta<n>(a->input, im, a->by, false);
        const std::int64_t grown = offset_growth<n>(im, a->by);
        run_operation("offset", a->output, a->json, a->threads,
                      [&](const Exec& exec) {
                        OffsetOptions options;
                        options.exec = exec;
                        return offset_with_stats<n>(im, a->by, options);
                      },
                      {{"by", a->by}, {"grown_cells", grown}});
      });
    });
  });
}

}  // namespace cedar::cli
