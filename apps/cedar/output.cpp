// See output.hpp.

#include "output.hpp"

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/exec.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/nrrd.hpp"
#include "cedar/io/vdb.hpp"

namespace cedar::cli {

void warn_about_vdb(const std::string& path, const Cdr<3>& cdr) {
  if (image_format_of(path) != ImageFormat::vdb) return;
  const std::string warning = vdb_band_warning(cdr, path);
  if (!warning.empty()) std::cerr << "cedar: warning: " << warning << "\n";
}

double default_delta(const std::string& path, double sigma) {
  return image_format_of(path) == ImageFormat::vdb ? vdb_delta(sigma) : 2 * sigma;
}

double make_delta(const std::string& path, double sigma, double delta, double delta_cells,
                  bool cdr) {
  if (delta > 0) return delta;
  const double d = delta_cells > 0 ? delta_cells * sigma : default_delta(path, sigma);
  if (cdr && !std::isfinite(d)) {
    throw Error(std::string("delta: ") +
                (delta_cells > 0 ? "--delta-cells times sigma" : "the default delta, 2 sigma,") +
                " overflows at sigma " + detail::format_number(sigma) + "; give --delta");
  }
  return d;
}

namespace {

CLI::Validator finite_number(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(text.c_str(), &end);
        const bool number = end != text.c_str() && *end == '\0';
        if (number && std::isfinite(x) && (x > 0 || (zero_allowed && x == 0))) return {};
        return "must be a finite number " + std::string(zero_allowed ? ">= 0" : "> 0") + ", got " +
               text;
      },
      zero_allowed ? "NUMBER >= 0" : "NUMBER > 0");
}

}  // namespace

CLI::Validator positive_number() {
  return finite_number(false);
}
CLI::Validator non_negative_number() {
  return finite_number(true);
}

void naming_file(const std::vector<std::string>& files, const std::function<void()>& f) {
  try {
    f();
  } catch (const Cancelled&) {
    throw;
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const std::string& file : files) {
      if (!file.empty() && what.compare(0, file.size() + 1, file + ":") == 0) throw;
    }
    throw Error(files.front() + ": " + what);
  }
}

namespace {

// The files besides `path` that reading or writing it touches: a .mhd's data file, as the
// MetaImage writer names it (<stem>.raw or .zraw) or as an input header's ElementDataFile names
// it. Without them an output .mhd could overwrite an input's data, or an input named x.raw (read
// as .cedar), through x.raw.
std::vector<std::string> mhd_written_data(const std::string& path) {
  if (image_format_of(path) != ImageFormat::metaimage) return {};
  std::vector<std::string> files;
  for (const bool compress : {false, true})
    if (std::string f = metaimage_written_data_file(path, compress); !f.empty())
      files.push_back(std::move(f));
  return files;
}

std::vector<std::string> mhd_read_data(const std::string& path) {
  if (image_format_of(path) != ImageFormat::metaimage) return {};
  std::string f = metaimage_data_file(path);
  if (f.empty()) return {};
  return {std::move(f)};
}

}  // namespace

void refuse_output_over_input(const std::string& output, const std::vector<std::string>& inputs) {
  // A directory (or a link to one) was refused only by the final rename, after all the work.
  std::error_code dir_ec;
  if (std::filesystem::is_directory(output, dir_ec))
    throw Error(output + ": output: is a directory; give a file name (-o DIR/NAME.EXT)");
  std::vector<std::string> written = {output};
  for (const std::string& data : mhd_written_data(output)) written.push_back(data);
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    std::vector<std::string> read = {input};
    for (const std::string& data : mhd_read_data(input)) read.push_back(data);
    for (const std::string& w : written) {
      for (const std::string& r : read) {
        std::error_code ec;
        if (!std::filesystem::equivalent(w, r, ec) || ec) continue;
        if (w == output && r == input) {
          throw Error(output + ": output: is the same file as the input " + input +
                      "; refusing to overwrite it (give another -o)");
        }
        throw Error(output + ": output: would write " + w + ", which is the same file as " +
                    (r == input ? "the input " + input : input + "'s data file " + r) +
                    "; refusing to overwrite it (give another -o)");
      }
    }
  }
}

void check_image_output(const std::string& output) {
  struct stat st {};
  const bool special = ::stat(output.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  if (!image_format_of(output) && !special) {  // a FIFO or a device gets the native format
    throw Error(output +
                ": output: unknown image extension: cedar writes images as .cedar, .nrrd, .mha, "
                ".mhd or .vdb");
  }
}

std::ostream& summary_stream(const std::string& output) {
  struct stat st {};
  const bool special = ::stat(output.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  return special ? std::cerr : std::cout;
}

int threads_option(int requested) {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  if (requested <= 0 || cores <= 0 || requested <= cores) return requested;
  static bool noted = false;  // once per process: the read and the work both ask
  if (noted) return cores;
  noted = true;
  std::cerr << "cedar: note: --threads " << requested << ": this machine runs " << cores
            << " threads at once; using " << cores << "\n";
  return cores;
}

AnyImage read_image_threads(const std::string& path, int threads) {
  ImageReadOptions r;
  r.threads = threads_option(threads);  // clamped like the work's (issue 11, bug 3)
  return read_image(path, r);
}

namespace {
int format_version_given = 0;  // --format-version (0: not given)
}  // namespace

void add_format_version_option(CLI::App* cmd) {
  cmd->add_option("--format-version", format_version_given,
                  "Version of the .cedar files written: 2 (chunked, indexed; the default) or 1 "
                  "(one zstd frame, for readers not yet updated)")
      ->check(CLI::IsMember({1, 2}));
}

ImageWriteOptions image_write_options(int threads) {
  ImageWriteOptions w;
  w.native_version = format_version_given;
  w.threads = threads_option(threads);  // clamped: the writer's threads too (issue 11, bug 3)
  return w;
}

}  // namespace cedar::cli
