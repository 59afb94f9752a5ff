// cedar convert IN -o OUT [--to cdr|tir|bir] [--coarsen K | --refine K] [--sigma S]
//               [--delta D | --delta-cells C] [--bits B] [--threads T] [--seed S]
//               [--as integers|distance] [--gzip] [--grid NAME] [--tolerance E]
// SPEC §6: any kind to any kind where SPEC defines a path — TIR → BIR (dilation), BIR / TIR → CDR
// (coarsening k), CDR → TIR (refinement k), CDR → CDR (re-parameterised), CDR → BIR (through a
// TIR); a clear error for what is not defined.
// SPEC §9: IN and OUT by extension — .cedar (native), .nrrd, .mha / .mhd (MetaImage), .vdb
// (OpenVDB level set, when built with OpenVDB); without --to the image keeps its kind and only
// the file format changes (include/cedar/io/nrrd.hpp, vdb.hpp).

#include <cctype>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/nrrd.hpp"
#if CEDAR_HAVE_OPENVDB
#include "cedar/io/vdb.hpp"
#endif
#include "commands.hpp"

namespace cedar::cli {
namespace {

using detail::format_number;

struct ConvertArgs {
  std::string input, output, to, as = "integers", grid;
  int coarsen = 0, refine = 0, bits = 0, threads = 0;
  double sigma = 0, delta = 0, delta_cells = 0, tolerance = -1;
  std::uint64_t seed = 0;
  bool gzip = false;
};

enum class Format { native, nrrd, metaimage, vdb };

Format format_of(const std::string& path) {
  const auto ends = [&](const char* ext) {
    const std::string e(ext);
    if (path.size() < e.size()) return false;
    std::string tail = path.substr(path.size() - e.size());
    for (char& c : tail) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return tail == e;
  };
  if (ends(".nrrd")) return Format::nrrd;
  if (ends(".mha") || ends(".mhd")) return Format::metaimage;
  if (ends(".vdb")) return Format::vdb;
  return Format::native;
}

const char* format_name(Format f) {
  switch (f) {
    case Format::nrrd:
      return "nrrd";
    case Format::metaimage:
      return "metaimage";
    case Format::vdb:
      return "vdb";
    default:
      return "cedar";
  }
}

#if !CEDAR_HAVE_OPENVDB
[[noreturn]] void no_openvdb(const std::string& path) {
  throw Error(path +
              ": .vdb files need OpenVDB, and this cedar was built without it "
              "(install libopenvdb-dev and reconfigure)");
}
#endif

// IN by extension. --delta / --bits / --tolerance set how a foreign float volume is quantised
// when no --to asks for another CDR (docs/cli.md).
AnyImage read_input(const ConvertArgs& a) {
  VolumeReadOptions r;
  if (a.to.empty()) {
    r.delta = a.delta > 0 ? a.delta : 0.0;
    r.bits = a.bits;
  }
  r.tolerance = a.tolerance;
  r.grid = a.grid;
  switch (format_of(a.input)) {
    case Format::nrrd:
      return read_nrrd(a.input, r);
    case Format::metaimage:
      return read_metaimage(a.input, r);
    case Format::vdb:
#if CEDAR_HAVE_OPENVDB
      return read_vdb(a.input, r);
#else
      no_openvdb(a.input);
#endif
    default:
      return read_native(a.input);
  }
}

void write_output(const ConvertArgs& a, AnyImage image) {
  VolumeWriteOptions w;
  w.values = a.as == "distance" ? VolumeValues::distance : VolumeValues::integers;
  w.compress = a.gzip;
  const Format f = format_of(a.output);
  switch (f) {
    case Format::nrrd:
      write_nrrd(a.output, image, w);
      break;
    case Format::metaimage:
      write_metaimage(a.output, image, w);
      break;
    case Format::vdb:
#if CEDAR_HAVE_OPENVDB
      if (Cdr<3>* cdr = std::get_if<Cdr<3>>(&image)) {
        write_vdb(a.output, *cdr);
        const std::string warning = vdb_band_warning(*cdr, a.output);
        if (!warning.empty()) std::cerr << "cedar: warning: " << warning << "\n";
        break;
      }
      throw Error(a.output + ": a .vdb level set holds a 3-dimensional cdr; this is " +
                  std::visit(
                      [](const auto& im) {
                        return detail::describe_kind(im.kind, decltype(im.frame.origin)::size());
                      },
                      image) +
                  " (a 3-D BIR or TIR converts with --to cdr)");
#else
      no_openvdb(a.output);
#endif
    default:
      std::visit([&](const auto& im) { write_native(a.output, im); }, image);
  }
  std::visit(
      [&](const auto& im) {
        std::cout << "wrote " << a.output << " (" << format_name(f)
                  << (a.as == "distance" ? ", distances" : "") << "): " << image_kind_name(im.kind)
                  << ", sigma " << format_number(im.frame.sigma);
        if constexpr (std::decay_t<decltype(im)>::kind == ImageKind::cdr) {
          std::cout << ", delta " << format_number(im.quant.delta()) << " (m " << im.quant.m << ", "
                    << im.quant.bits << " bits)";
        }
        std::cout << "\n";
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
  cmd->add_option("--as", a->as,
                  "Samples of a .nrrd / .mha / .mhd output: integers or distance "
                  "(float32 gamma*u, CDR only)")
      ->check(CLI::IsMember({"integers", "distance"}));
  cmd->add_flag("--gzip", a->gzip, "Compress a .nrrd (gzip) or .mha / .mhd (zlib) output");
  cmd->add_option("--grid", a->grid, "Grid of a .vdb input (default: the first float grid)");
  cmd->add_option("--tolerance", a->tolerance,
                  "Error bound of a foreign distance volume's samples, world units (default "
                  "sigma/256)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] {
    const Format in = format_of(a->input), out = format_of(a->output);
    if (a->to.empty() && in == Format::native && out == Format::native)
      throw CLI::ValidationError("--to is required when IN and OUT are both .cedar files");
    if (!a->to.empty() && a->to != "cdr" && (a->delta > 0 || a->delta_cells > 0 || a->bits > 0))
      throw CLI::ValidationError("--delta, --delta-cells and --bits apply to --to cdr only");
    if (a->to.empty() && (a->delta_cells > 0 || a->coarsen || a->refine || a->sigma > 0))
      throw CLI::ValidationError("--delta-cells, --coarsen, --refine and --sigma need --to");
    if (a->to.empty() && in == Format::native && (a->delta > 0 || a->bits > 0))
      throw CLI::ValidationError(
          "--delta and --bits without --to set how a foreign .nrrd / .mha / .vdb distance volume "
          "is quantised; for a .cedar input give --to cdr");
    if (a->as == "distance" && out != Format::nrrd && out != Format::metaimage)
      throw CLI::ValidationError("--as distance applies to .nrrd, .mha and .mhd outputs");
    if (a->gzip && out != Format::nrrd && out != Format::metaimage)
      throw CLI::ValidationError("--gzip applies to .nrrd, .mha and .mhd outputs");
    if (!a->grid.empty() && in != Format::vdb)
      throw CLI::ValidationError("--grid applies to a .vdb input");
    AnyImage image = read_input(*a);
    if (a->to.empty()) return write_output(*a, std::move(image));
    ConvertOptions o;
    o.threads = a->threads;
    std::visit([&](const auto& im) { convert(im, *a, o); }, image);
  });
}

}  // namespace cedar::cli
