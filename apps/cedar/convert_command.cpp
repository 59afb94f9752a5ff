// cedar convert IN -o OUT [--to cdr|tir|bir] [--coarsen K | --refine K] [--sigma S]
//               [--delta D | --delta-cells C] [--bits B] [--threads T] [--seed S]
//               [--as integers|distance] [--gzip] [--grid NAME] [--tolerance E]
// SPEC §6: any kind to any kind where SPEC defines a path — TIR → BIR (dilation), BIR / TIR → CDR
// (coarsening k), CDR → TIR (refinement k), CDR → CDR (re-parameterised), CDR → BIR (through a
// TIR); a clear error for what is not defined.
// SPEC §9: IN and OUT by extension — .cedar (native), .nrrd, .mha / .mhd (MetaImage), .vdb
// (OpenVDB level set, when built with OpenVDB); without --to the image keeps its kind and only
// the file format changes (include/cedar/io/nrrd.hpp, vdb.hpp).

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "commands.hpp"
#include "output.hpp"
#include "progress.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct ConvertArgs {
  std::string input, output, to, as = "integers", grid;
  int coarsen = 0, refine = 0, bits = 0, threads = 0;
  double sigma = 0, delta = 0, delta_cells = 0, tolerance = -1;
  std::uint64_t seed = 0;
  bool gzip = false, json = false;
  std::chrono::steady_clock::time_point start;
  ProgressBar* bar = nullptr;  // finished before the summary is printed
};

// IN by extension. --delta / --bits / --tolerance set how a foreign float volume is quantised
// when no --to asks for another CDR (docs/cli.md).
AnyImage read_input(const ConvertArgs& a) {
  ImageReadOptions r;
  if (a.to.empty()) {
    r.delta = a.delta > 0 ? a.delta : 0.0;
    r.bits = a.bits;
  }
  r.tolerance = a.tolerance;
  r.grid = a.grid;
  r.threads = a.threads;
  return read_image(a.input, r);
}

void write_output(const ConvertArgs& a, const AnyImage& image) {
  if (a.bar) a.bar->finish();
  ImageWriteOptions w = image_write_options(a.threads);
  w.values = a.as == "distance" ? VolumeValues::distance : VolumeValues::integers;
  w.compress = a.gzip;
  write_image(a.output, image, w);
  warn_about_output(a.output, image);
  const ImageFormat f = image_format_of(a.output).value_or(ImageFormat::native);
  std::visit(
      [&](const auto& im) {
        if (a.json) {
          std::error_code ec;
          const std::uint64_t bytes = std::filesystem::is_regular_file(a.output, ec)
                                          ? std::filesystem::file_size(a.output, ec)
                                          : 0;
          nlohmann::json j = {
              {"output", a.output},
              {"format", image_format_name(f)},
              {"values", a.as},
              {"kind", image_kind_name(im.kind)},
              {"dimension", image_dimension<std::decay_t<decltype(im)>>},
              {"size", as_list(im.frame.size)},
              {"sigma", im.frame.sigma},
              {"bytes_on_disk", bytes},
              {"seconds",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - a.start).count()}};
          if constexpr (std::decay_t<decltype(im)>::kind == ImageKind::cdr) {
            j["delta"] = im.quant.delta();
            j["m"] = im.quant.m;
            j["bits"] = im.quant.bits;
          }
          summary_stream(a.output) << j.dump(2) << "\n";
          return;
        }
        summary_stream(a.output) << "wrote " << a.output << " (" << image_format_name(f)
                                 << (a.as == "distance" ? ", distances" : "")
                                 << "): " << image_kind_name(im.kind) << ", sigma "
                                 << format_number(im.frame.sigma);
        if constexpr (std::decay_t<decltype(im)>::kind == ImageKind::cdr) {
          summary_stream(a.output) << ", delta " << format_number(im.quant.delta()) << " (m "
                                   << im.quant.m << ", " << im.quant.bits << " bits)";
        }
        summary_stream(a.output) << "\n";
      },
      image);
}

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

template <class Image>
void write(const ConvertArgs& a, Image out) {
  write_output(a, AnyImage(std::move(out)));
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
    ConvertOptions seeded = o;
    seeded.seed = a.seed;
    return write(a, to_bir<n>(in, seeded));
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
    ConvertOptions seeded = o;
    seeded.seed = a.seed;
    return write(a, to_bir<n>(tir, seeded));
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
  cmd->add_option("IN", a->input, "Input image (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("-o,--output", a->output,
                  "Output image, format by extension (.cedar, .nrrd, .mha, .mhd, .vdb)")
      ->required();
  cmd->add_option("--to", a->to, "Output kind (default: the input's; needed for .cedar -> .cedar)")
      ->check(CLI::IsMember({"cdr", "tir", "bir"}));
  auto* coarsen =
      cmd->add_option("--coarsen", a->coarsen, "Coarsening factor K (BIR/TIR -> CDR, CDR -> CDR)")
          ->check(CLI::Range(1, 1 << 20));
  auto* refine =
      cmd->add_option("--refine", a->refine, "Refinement factor K (CDR -> TIR/BIR, CDR -> CDR)")
          ->check(CLI::Range(1, 1 << 20));
  coarsen->excludes(refine);
  auto* sigma =
      cmd->add_option("--sigma", a->sigma, "New cell size (CDR -> CDR)")->check(positive_number());
  sigma->excludes(coarsen)->excludes(refine);
  auto* delta = cmd->add_option("--delta", a->delta, "Output CDR clip distance, in world units")
                    ->check(positive_number());
  auto* cells =
      cmd->add_option("--delta-cells", a->delta_cells, "Output CDR clip distance, in output cells")
          ->check(positive_number());
  delta->excludes(cells);
  cmd->add_option("--bits", a->bits, "Output CDR bits per value")->check(CLI::Range(2, 32));
  add_format_version_option(cmd);
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")->check(non_negative_number());
  cmd->add_option("--seed", a->seed, "Seed of the tie rule of TIR -> BIR dilation");
  cmd->add_option("--as", a->as,
                  "Samples of a .nrrd / .mha / .mhd output: integers or distance "
                  "(float32 gamma*u, CDR only)")
      ->check(CLI::IsMember({"integers", "distance"}));
  cmd->add_flag("--gzip", a->gzip, "Compress a .nrrd (gzip) or .mha / .mhd (zlib) output");
  cmd->add_option("--grid", a->grid, "Grid of a .vdb input (default: the first float grid)");
  cmd->add_option("--tolerance", a->tolerance,
                  "Error bound of a foreign distance volume's samples, world units (default "
                  "sigma/256)")
      ->check(non_negative_number());
  cmd->add_flag("--json", a->json, "Print what was written as one JSON object");
  cmd->callback([a] {
    a->start = std::chrono::steady_clock::now();
    refuse_output_over_input(a->output, {a->input});  // before any work (issue 11, bug 7)
    check_image_output(a->output);
    const ImageFormat in = image_format_of(a->input).value_or(ImageFormat::native);
    const ImageFormat out = image_format_of(a->output).value_or(ImageFormat::native);
    if (a->to.empty() && in == ImageFormat::native && out == ImageFormat::native)
      throw CLI::ValidationError("--to is required when IN and OUT are both .cedar files");
    if (!a->to.empty() && a->to != "cdr" && (a->delta > 0 || a->delta_cells > 0 || a->bits > 0))
      throw CLI::ValidationError("--delta, --delta-cells and --bits apply to --to cdr only");
    if (a->to.empty() && (a->delta_cells > 0 || a->coarsen || a->refine || a->sigma > 0))
      throw CLI::ValidationError("--delta-cells, --coarsen, --refine and --sigma need --to");
    if (a->to.empty() && in == ImageFormat::native && (a->delta > 0 || a->bits > 0))
      throw CLI::ValidationError(
          "--delta and --bits without --to set how a foreign .nrrd / .mha / .vdb distance volume "
          "is quantised; for a .cedar input give --to cdr");
    if (a->as == "distance" && out != ImageFormat::nrrd && out != ImageFormat::metaimage)
      throw CLI::ValidationError("--as distance applies to .nrrd, .mha and .mhd outputs");
    if (a->gzip && out != ImageFormat::nrrd && out != ImageFormat::metaimage)
      throw CLI::ValidationError("--gzip applies to .nrrd, .mha and .mhd outputs");
    if (!a->grid.empty() && in != ImageFormat::vdb)
      throw CLI::ValidationError("--grid applies to a .vdb input");
    a->threads = threads_option(a->threads);  // once: it notes a count above the cores
    naming_file({a->input, a->output}, [&] {
      AnyImage image = read_input(*a);
      if (a->to.empty()) return write_output(*a, image);
      ProgressBar bar("cedar convert " + a->output);  // on a terminal only (issue 11)
      ConvertOptions o;
      o.exec.threads = a->threads;
      o.exec.progress = [&bar](double f) { bar.update(f); };
      a->bar = &bar;
      std::visit([&](const auto& im) { convert(im, *a, o); }, image);
    });
  });
}

}  // namespace cedar::cli
