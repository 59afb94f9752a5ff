#pragma once
// What every command that writes an image tells the user about the file it wrote, beyond "wrote":
// today, that a .vdb level set's band is narrower than OpenVDB's tools need (issue 12).

#include <functional>
#include <iosfwd>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "cedar/image.hpp"
#include "cedar/io/image_io.hpp"

namespace cedar::cli {

/// Prints "cedar: warning: …" on stderr when the CDR written to `path` (a .vdb) has a band
/// narrower than OpenVDB's tools need.
void warn_about_vdb(const std::string& path, const Cdr<3>& cdr);

/// Writes `image` with write_image (atomically, by extension) without copying it: the image moves
/// into the AnyImage write_image takes, which is returned holding it for whatever the caller
/// reports afterwards (std::get). Building the AnyImage from a const image copied the whole grid
/// and doubled the peak of make, make MESH and the operations (issue 19).
template <class Image>
AnyImage write_image_moved(const std::string& path, Image&& image,
                           const ImageWriteOptions& options) {
  static_assert(!std::is_lvalue_reference_v<Image>, "the image is moved: pass it with std::move");
  AnyImage held(std::move(image));
  write_image(path, held, options);
  return held;
}

/// Prints "cedar: warning: …" on stderr when the image written to `path` will not work as users
/// of that format expect.
template <class Image>
void warn_about_output(const std::string& path, const Image& image) {
  if constexpr (std::is_same_v<Image, Cdr<3>>) warn_about_vdb(path, image);
}
inline void warn_about_output(const std::string& path, const AnyImage& image) {
  std::visit([&](const auto& im) { warn_about_output(path, im); }, image);
}

/// The clip distance `cedar make` uses for a CDR of cell size sigma written to `path` when the
/// user gives none: 3σ (vdb_delta) for .vdb, whose tools need a band of 3 voxels, else 2σ (the
/// seed's study).
double default_delta(const std::string& path, double sigma);

/// make's clip distance: --delta D, else --delta-cells C times sigma, else default_delta. One that
/// overflows (--sigma 1e308: 2σ = inf) is refused saying where it came from, instead of Quant's
/// "delta: must be a finite number > 0, got inf" for a --delta the user never gave. Only a CDR
/// (`cdr`) needs a finite one: a BIR or TIR uses it only to pad a scene's box.
double make_delta(const std::string& path, double sigma, double delta, double delta_cells,
                  bool cdr);

// ---- issue 11: the rules every command that writes a file follows (docs/cli.md "Outputs") ----

/// A Vec as a std::vector (for JSON printouts).
template <int n, class T>
std::vector<T> as_list(const Vec<n, T>& v) {
  std::vector<T> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = v[i];
  return out;
}

/// CLI11 validators that print their limit readably (CLI::PositiveNumber printed DBL_MAX in
/// 309 digits) and refuse nan and inf as usage errors (exit 2).
CLI::Validator positive_number();
CLI::Validator non_negative_number();

/// Runs f; a cedar::Error whose message names none of `files` ("<file>: …") is rethrown as
/// "<files[0]>: <message>", so that every message is "file: field: problem" (docs/cli.md).
void naming_file(const std::vector<std::string>& files, const std::function<void()>& f);

/// Refuses (cedar::Error, before any work) an output path that names the same file as one of
/// the inputs (std::filesystem::equivalent: the same path, a hard link, a symbolic link), counting
/// a .mhd's data file on either side (the output's <stem>.raw / .zraw, an input's ElementDataFile),
/// and an output that is a directory (or a link to one).
void refuse_output_over_input(const std::string& output, const std::vector<std::string>& inputs);

/// Refuses an image output whose extension is none of cedar's image formats.
void check_image_output(const std::string& output);

/// Where a command prints its summary: stdout, or stderr when the output is not a regular file
/// (-o /dev/stdout, a pipe, a FIFO: written directly, so stdout may be the data itself).
std::ostream& summary_stream(const std::string& output);

/// --format-version V on a command that writes images: the version of the .cedar files this run
/// writes (docs/format.md; 2 by default, 1 for readers not yet updated). One command runs per
/// process, so the value is the process's.
void add_format_version_option(CLI::App* cmd);
/// The write options of this run: the --format-version given (0: the default) and `threads`.
ImageWriteOptions image_write_options(int threads = 0);

/// The worker threads to use for --threads T: T, or the machine's concurrency when T exceeds it
/// (more workers than cores only cost memory; 65 537 crashed oneTBB), with a note on stderr (once
/// per process).
int threads_option(int requested);

/// read_image of `path` (any image format) with --threads T's decoding threads (a version-2
/// .cedar's chunks; 0: all), so that --threads 1 reads on one thread too.
AnyImage read_image_threads(const std::string& path, int threads);

}  // namespace cedar::cli
