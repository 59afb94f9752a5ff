#pragma once
// What `cedar csg`, `cedar offset` and `cedar shell` print (docs/cli.md "Operations"): one line of
// text, or with --json one object with the keys docs/cli.md names; and the progress bar and the
// timing they share.

#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <type_traits>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/image.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/operations.hpp"
#include "output.hpp"
#include "progress.hpp"

namespace cedar::cli {

/// Reads `input` (any image format, on `threads` decoding threads) and calls f(cdr) with the CDR
/// it holds; any other kind is refused with a message naming `command` and the conversion to make.
template <class F>
void visit_cdr(const std::string& input, const std::string& command, int threads, F&& f) {
  const AnyImage image = read_image_threads(input, threads);
  std::visit(
      [&](const auto& im) {
        using Image = std::decay_t<decltype(im)>;
        if constexpr (Image::kind != ImageKind::cdr) {
          throw Error(input + ": " + describe(image) + ": cedar " + command +
                      " takes a CDR (convert it with cedar convert --to cdr)");
        } else {
          f(im);
        }
      },
      image);
}

/// Prints larger_delta_advice (include/cedar/operations.hpp) as a warning when it applies.
template <int n>
void warn_about_delta(const std::string& input, const Cdr<n>& cdr, double r, bool shell) {
  const std::string advice = larger_delta_advice<n>(cdr, r, shell);
  if (!advice.empty()) std::cerr << "cedar: warning: " << input << ": " << advice << "\n";
}

/// Runs an operation with a progress bar and a clock, writes its image by extension and prints
/// its report. `extra` adds keys to the JSON object (and nothing to the text line).
template <class Run>
void run_operation(const std::string& command, const std::string& output, bool json, int threads,
                   Run&& run, nlohmann::json extra = nlohmann::json::object()) {
  ProgressBar bar("cedar " + command + " " + output);
  Exec exec;
  exec.threads = threads_option(threads);  // clamped (issue 11, bug 3)
  exec.progress = [&bar](double f) { bar.update(f); };
  const auto t0 = std::chrono::steady_clock::now();
  auto done = run(exec);
  bar.finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  using Image = std::decay_t<decltype(done.image)>;
  const AnyImage held =
      write_image_moved(output, std::move(done.image), image_write_options(threads));
  const Image& image = std::get<Image>(held);
  warn_about_output(output, image);
  const OperationStats& s = done.stats;
  const auto& frame = image.frame;
  std::string size;
  for (int i = 0; i < frame.size.size(); ++i)
    size += (i ? "x" : "") + std::to_string(frame.size[i]);
  if (json) {
    nlohmann::json j = {{"command", command},
                        {"output", output},
                        {"kind", image_kind_name(image.kind)},
                        {"dimension", frame.size.size()},
                        {"size", size},
                        {"sigma", frame.sigma},
                        {"cells", s.cells},
                        {"cells_changed", s.cells_changed},
                        {"cells_uncertified", s.cells_uncertified},
                        {"seconds", seconds}};
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::cout << "wrote " << output << ": " << image_kind_name(image.kind) << ", "
            << frame.size.size() << "-D, " << size << " cells, sigma "
            << detail::format_number(frame.sigma) << "; " << s.cells_changed << " cells changed, "
            << s.cells_uncertified << " uncertified (0) in "
            << detail::format_number(std::round(seconds * 1000) / 1000) << " s\n";
}

}  // namespace cedar::cli
