// See output.hpp.

#include "output.hpp"

#include <iostream>

#include "cedar/io/image_io.hpp"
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

}  // namespace cedar::cli
