// cedar convert IN -o OUT --to cdr|tir|bir [--coarsen K | --refine K] [--sigma S]
//               [--delta D | --delta-cells C] [--bits B] [--threads T] [--seed S]
// SPEC §6: any kind to any kind where SPEC defines a path — TIR → BIR (dilation), BIR / TIR → CDR
// (coarsening k), CDR → TIR (refinement k), CDR → CDR (re-parameterised), CDR → BIR (through a
// TIR); a clear error for what is not defined.

#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <variant>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "commands.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct ConvertArgs {
  std::string input, output, to;
  int coarsen = 0, refine = 0, bits = 0, threads = 0;
  double sigma = 0, delta = 0, delta_cells = 0;
  std::uint64_t seed = 0;
};

// The clip distance and bits of an output CDR of cell size sigma: as asked, else those of the
// input CDR (when there is one), else δ = 2σ and 8 bits.
Quant output_quant(const ConvertArgs& a, double sigma, const Quant* input) {
  const double delta = a.delta > 0         ? a.delta
                       : a.delta_cells > 0 ? a.delta_cells * sigma
                       : input             ? input->delta()
                                           : 2 * sigma;
  const int bits = a.bits > 0 ? a.bits : input ? input->bits : 8;
  if (input && a.delta <= 0 && a.delta_cells <= 0 && a.bits <= 0)
    return *input;  // keep γ, m exactly
  return Quant::from_delta(delta, bits);
}

void refuse(const std::string& what, const ConvertArgs& a) {
  throw Error(a.input + ": " + what);
}

template <int n>
void write(const ConvertArgs& a, const Cdr<n>& out) {
  write_native(a.output, out);
  std::cout << "wrote " << a.output << ": cdr, sigma " << format_number(out.frame.sigma)
            << ", delta " << format_number(out.quant.delta()) << " (m " << out.quant.m << ", "
            << out.quant.bits << " bits)\n";
}
template <int n>
void write(const ConvertArgs& a, const Tir<n>& out) {
  write_native(a.output, out);
  std::cout << "wrote " << a.output << ": tir, sigma " << format_number(out.frame.sigma) << "\n";
}
template <int n>
void write(const ConvertArgs& a, const Bir<n>& out) {
  write_native(a.output, out);
  std::cout << "wrote " << a.output << ": bir, sigma " << format_number(out.frame.sigma) << "\n";
}

template <int n>
void convert(const Bir<n>& in, const ConvertArgs& a, const ConvertOptions& o) {
  if (a.to == "cdr") {
    if (a.refine)
      refuse("--refine: a BIR converts to a CDR by coarsening (--coarsen K, K >= 1)", a);
    const int k = a.coarsen ? a.coarsen : 1;
    return write(a, to_cdr<n>(in, k, output_quant(a, k * in.frame.sigma, nullptr), o));
  }
  if (a.to == "tir") {
    refuse(
        "no path from bir to tir: a BIR is not conservative (SPEC §4); convert it to a CDR (--to "
        "cdr), whose "
        "claims hold for the BIR's own shape, then to a TIR",
        a);
  }
  refuse("already a bir", a);
}

template <int n>
void convert(const Tir<n>& in, const ConvertArgs& a, const ConvertOptions& o) {
  if (a.to == "cdr") {
    if (a.refine)
      refuse("--refine: a TIR converts to a CDR by coarsening (--coarsen K, K >= 1)", a);
    const int k = a.coarsen ? a.coarsen : 1;
    return write(a, to_cdr<n>(in, k, output_quant(a, k * in.frame.sigma, nullptr), o));
  }
  if (a.to == "bir") {
    if (a.coarsen || a.refine) refuse("--coarsen / --refine: TIR -> BIR keeps the cell size", a);
    return write(a, to_bir<n>(in, o, a.seed));
  }
  refuse("already a tir", a);
}

template <int n>
void convert(const Cdr<n>& in, const ConvertArgs& a, const ConvertOptions& o) {
  if (a.to == "tir" || a.to == "bir") {
    if (a.coarsen)
      refuse("--coarsen: a CDR converts to a " + a.to + " by refinement (--refine K, K >= 1)", a);
    const Tir<n> tir = to_tir<n>(in, a.refine ? a.refine : 1, o);
    if (a.to == "tir") return write(a, tir);
    return write(a, to_bir<n>(tir, o, a.seed));
  }
  // CDR → CDR: a new cell size (--sigma, --coarsen or --refine) and / or quantisation.
  double sigma = in.frame.sigma;
  if (a.sigma > 0) sigma = a.sigma;
  if (a.coarsen) sigma = in.frame.sigma * a.coarsen;
  if (a.refine) sigma = in.frame.sigma / a.refine;
  Box<n> domain;
  for (int i = 0; i < n; ++i) {
    domain.lo[i] = in.frame.origin[i];
    domain.hi[i] = in.frame.origin[i] + in.frame.sigma * static_cast<double>(in.frame.size[i]);
  }
  const Frame<n> frame = sigma == in.frame.sigma ? in.frame : frame_covering<n>(domain, sigma);
  write(a, resample<n>(in, frame, output_quant(a, sigma, &in.quant), o));
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("convert", "Convert an image to another kind or parameters (SPEC §6)");
  auto a = std::make_shared<ConvertArgs>();
  cmd->add_option("IN", a->input, "Input image (.cedar)")->required();
  cmd->add_option("-o,--output", a->output, "Output image (.cedar)")->required();
  cmd->add_option("--to", a->to, "Output kind")
      ->required()
      ->check(CLI::IsMember({"cdr", "tir", "bir"}));
  auto* coarsen =
      cmd->add_option("--coarsen", a->coarsen, "Coarsening factor K (BIR/TIR -> CDR, CDR -> CDR)")
          ->check(CLI::Range(1, 1 << 20));
  auto* refine =
      cmd->add_option("--refine", a->refine, "Refinement factor K (CDR -> TIR/BIR, CDR -> CDR)")
          ->check(CLI::Range(1, 1 << 20));
  coarsen->excludes(refine);
  auto* sigma = cmd->add_option("--sigma", a->sigma, "New cell size (CDR -> CDR)")
                    ->check(CLI::PositiveNumber);
  sigma->excludes(coarsen)->excludes(refine);
  auto* delta = cmd->add_option("--delta", a->delta, "Output CDR clip distance, in world units")
                    ->check(CLI::PositiveNumber);
  auto* cells =
      cmd->add_option("--delta-cells", a->delta_cells, "Output CDR clip distance, in output cells")
          ->check(CLI::PositiveNumber);
  delta->excludes(cells);
  cmd->add_option("--bits", a->bits, "Output CDR bits per value")->check(CLI::Range(2, 32));
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", a->seed, "Seed of the tie rule of TIR -> BIR dilation");
  cmd->callback([a] {
    if (a->to != "cdr" && (a->delta > 0 || a->delta_cells > 0 || a->bits > 0)) {
      throw CLI::ValidationError("--delta, --delta-cells and --bits apply to --to cdr only");
    }
    const AnyImage image = read_native(a->input);
    ConvertOptions o;
    o.threads = a->threads;
    std::visit([&](const auto& im) { convert(im, *a, o); }, image);
  });
}

}  // namespace cedar::cli
