// cedar csg union|intersection|difference A B [C …] -o OUT [--sigma S] [--bits B] [--json]
// cedar csg complement A -o OUT [--json]
// Issue 15: CSG of images (include/cedar/operations.hpp; proofs in docs/operations.md "CSG"). All
// inputs of one kind and dimension; CDRs on different frames or quantisations are resampled onto
// the lattice hull of their domains (SPEC §6.4); TIRs and BIRs must share their frame.

#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/operations.hpp"
#include "commands.hpp"
#include "operation_report.hpp"

namespace cedar::cli {
namespace {

struct CsgArgs {
  std::string operation, output;
  std::vector<std::string> inputs;
  double sigma = 0;
  int bits = 0, threads = 0;
  bool json = false;
};

CsgOperation operation_of(const std::string& word) {
  if (word == "union") return CsgOperation::unite;
  if (word == "intersection") return CsgOperation::intersect;
  return CsgOperation::subtract;
}

template <class Image>
void run_csg(const CsgArgs& a, const Image& first, const std::vector<AnyImage>& all) {
  if (a.operation == "complement") {
    run_operation("csg complement", a.output, a.json, a.threads,
                  [&](const Exec& exec) { return complement_with_stats<Image>(first, exec); });
    return;
  }
  std::vector<Image> images;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Image* im = std::get_if<Image>(&all[k]);
    if (!im) {
      throw Error(a.inputs[k] + ": " + describe(all[k]) + ", but " + a.inputs[0] + " is " +
                  describe(AnyImage(first)) + " (csg combines images of one kind and dimension)");
    }
    images.push_back(*im);
  }
  if constexpr (Image::kind != ImageKind::cdr) {
    if (a.sigma > 0 || a.bits > 0) {
      throw Error("--sigma and --bits apply to CDRs only (" + a.inputs[0] + " is " +
                  describe(AnyImage(first)) + ")");
    }
  }
  run_operation("csg " + a.operation, a.output, a.json, a.threads, [&](const Exec& exec) {
    CsgOptions options;
    options.exec = exec;
    options.sigma = a.sigma;
    options.bits = a.bits;
    return csg<Image>(operation_of(a.operation), images, options);
  });
}

}  // namespace

void add_csg_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "csg", "Union, intersection, difference or complement of images (certified CSG)");
  auto a = std::make_shared<CsgArgs>();
  cmd->add_option("OPERATION", a->operation, "union, intersection, difference or complement")
      ->required()
      ->check(CLI::IsMember({"union", "intersection", "difference", "complement"}));
  cmd->add_option("INPUTS", a->inputs, "Input images (.cedar, .nrrd, .mha, .mhd, .vdb)")
      ->required();
  cmd->add_option("-o,--output", a->output, "Output image, format by extension")->required();
  cmd->add_option("--sigma", a->sigma,
                  "Cell size of the common frame (CDRs; default: the first input's)")
      ->check(positive_number());
  cmd->add_option("--bits", a->bits,
                  "Bits per value of the result (CDRs; delta stays the first input's)")
      ->check(CLI::Range(2, 32));
  add_format_version_option(cmd);
  cmd->add_option("--threads", a->threads, "Worker threads (0: all)")->check(non_negative_number());
  cmd->add_flag("--json", a->json, "Print the report as one JSON object (docs/cli.md)");
  cmd->callback([a] {
    if (a->operation == "complement" && a->inputs.size() != 1)
      throw CLI::ValidationError("csg complement takes exactly one input image");
    if (a->operation != "complement" && a->inputs.size() < 2)
      throw CLI::ValidationError("csg " + a->operation + " takes two or more input images");
    refuse_output_over_input(a->output, a->inputs);  // before any work (issue 11, bug 7)
    check_image_output(a->output);
    std::vector<AnyImage> all;
    for (const std::string& path : a->inputs) all.push_back(read_image_threads(path, a->threads));
    // "k.cedar: csg: …" (issue 11: every message names a file first).
    // A message that already names any input (a kind or dimension mismatch) is left as it is.
    std::vector<std::string> files = a->inputs;
    files.push_back(a->output);
    naming_file(files, [&] {
      std::visit([&](const auto& first) { run_csg(*a, first, all); }, all.front());
    });
  });
}

}  // namespace cedar::cli
