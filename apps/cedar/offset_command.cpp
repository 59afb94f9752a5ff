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

/// The warning of `cedar offset` (and of `cedar shell`) when |r| + 2σ > δ.
template <int n>
void warn_about_delta(const std::string& input, const Cdr<n>& cdr, double r) {
  if (!offset_needs_larger_delta<n>(cdr, r)) return;
  std::cerr << "cedar: warning: " << input
            << ": |R| + 2 sigma = " << detail::format_number(std::abs(r) + 2 * cdr.frame.sigma)
            << " > delta = " << detail::format_number(cdr.quant.delta())
            << ": the input knows nothing beyond delta, so cells near the offset boundary stay "
               "uncertified (0); remake the input with --delta "
            << detail::format_number(std::abs(r) + 3 * cdr.frame.sigma) << " or more\n";
}

}  // namespace

void add_offset_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("offset", "Grow (R > 0) or shrink (R < 0) a CDR by R, certified");
  auto a = std::make_shared<OffsetArgs>();
  cmd->add_option("IN", a->input, "Input CDR (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("--by", a->by, "Offset distance R in world units (R < 0 shrinks)")->required();
  cmd->add_option("-o,--output", a->output, "Output image, format by extension")->required();
  add_format_version_option(cmd);
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", a->json, "Print the report as one JSON object (docs/cli.md)");
  cmd->callback([a] {
    if (!std::isfinite(a->by)) throw CLI::ValidationError("--by must be a finite number");
    const AnyImage image = read_image(a->input);
    std::visit(
        [&](const auto& im) {
          using Image = std::decay_t<decltype(im)>;
          if constexpr (Image::kind != ImageKind::cdr) {
            throw Error(a->input + ": " + describe(image) +
                        ": cedar offset takes a CDR (convert it with cedar convert --to cdr)");
          } else {
            constexpr int n = image_dimension<Image>;
            warn_about_delta<n>(a->input, im, a->by);
            const std::int64_t grown = offset_growth<n>(im, a->by);
            run_operation("offset", a->output, a->json, a->threads,
                          [&](const Exec& exec) {
                            OffsetOptions options;
                            options.exec = exec;
                            return offset_with_stats<n>(im, a->by, options);
                          },
                          {{"by", a->by}, {"grown_cells", grown}});
          }
        },
        image);
  });
}

}  // namespace cedar::cli
