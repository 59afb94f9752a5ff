#pragma once
// What every command that writes an image tells the user about the file it wrote, beyond "wrote":
// today, that a .vdb level set's band is narrower than OpenVDB's tools need (issue 12).

#include <string>
#include <type_traits>
#include <variant>

#include "cedar/image.hpp"

namespace cedar::cli {

/// Prints "cedar: warning: …" on stderr when the CDR written to `path` (a .vdb) has a band
/// narrower than OpenVDB's tools need.
void warn_about_vdb(const std::string& path, const Cdr<3>& cdr);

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

}  // namespace cedar::cli
