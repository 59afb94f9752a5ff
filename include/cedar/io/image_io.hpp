#pragma once
// SPEC §9: images in and out by file extension — the one entry point the CLI, C++ users and the
// Python module share:
//
//   .cedar (and any other extension on reading)  native (io/native.hpp, docs/format.md)
//   .nrrd                                        NRRD (io/nrrd.hpp)
//   .mha / .mhd                                  MetaImage (io/nrrd.hpp)
//   .vdb                                         OpenVDB level set, 3-D CDR only (io/vdb.hpp;
//                                                only when cedar is built with OpenVDB)
//
// Extensions are compared case-insensitively. Reading a file whose extension names no image
// format tries the native reader (whose magic check then says what the file is not); writing
// refuses an extension that names no image format, so a picture or a mesh name never receives
// an image.

#include <optional>
#include <string>
#include <string_view>

#include "cedar/image.hpp"

namespace cedar {

enum class ImageFormat { native, nrrd, metaimage, vdb };

/// The format an image file's extension names, or nothing (".stl", no extension).
std::optional<ImageFormat> image_format_of(std::string_view path) noexcept;
/// "cedar", "nrrd", "metaimage", "vdb".
const char* image_format_name(ImageFormat format) noexcept;
/// Whether this cedar can read and write the format (.vdb needs OpenVDB at build time).
bool image_format_available(ImageFormat format) noexcept;

/// How a foreign volume becomes an image (ignored for cedar's own files, which carry their
/// parameters). See io/nrrd.hpp "Import of a foreign volume".
struct ImageReadOptions {
  double delta = 0.0;       ///< clip distance δ of a CDR made from a float volume; 0: 2σ
  int bits = 0;             ///< bits per value b (m = 2^(b−1) − 1); 0: 8
  double tolerance = -1.0;  ///< bound on the samples' error in world units; < 0: σ/256
  std::string grid;         ///< .vdb only: the grid's name; empty: the first FloatGrid
  int threads = 0;          ///< .cedar: threads decoding the chunks of version 2 (0: all)
};

/// What the samples of an exported volume are (.nrrd, .mha, .mhd).
enum class VolumeValues {
  integers,  ///< the image's own values (exact)
  distance,  ///< CDR only: float32 γ·u in world units (±δ where saturated)
};

struct ImageWriteOptions {
  VolumeValues values = VolumeValues::integers;  ///< .nrrd / .mha / .mhd samples
  bool compress = false;  ///< NRRD "encoding: gzip" / MetaImage "CompressedData = True"
  /// .cedar only: the native format version (docs/format.md), 1 or 2; 0: the default (2).
  int native_version = 0;
  /// Threads (0: all; the bytes do not change): .cedar compressing the chunks of version 2;
  /// .nrrd / .mha / .mhd making the samples, slab by slab, while one thread checksums, deflates
  /// and writes them in order.
  int threads = 0;
};

/// Reads an image file by its extension. Throws cedar::Error naming the path.
AnyImage read_image(const std::string& path, const ImageReadOptions& options = {});

/// Writes an image file by its extension, atomically (temporary file, then rename). Throws
/// cedar::Error naming the path: an extension that names no image format, an option the format
/// does not take (values or compress for .cedar / .vdb), an image the format cannot hold (.vdb:
/// a 3-D CDR only).
void write_image(const std::string& path, const AnyImage& image,
                 const ImageWriteOptions& options = {});

}  // namespace cedar
