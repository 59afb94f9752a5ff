// SPEC §9: images in and out by extension (include/cedar/io/image_io.hpp).

#include "cedar/io/image_io.hpp"

#include <sys/stat.h>

#include <cctype>
#include <string>
#include <variant>

#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/nrrd.hpp"
#if CEDAR_HAVE_OPENVDB
#include "cedar/io/vdb.hpp"
#endif

namespace cedar {
namespace {

bool ends_with(std::string_view path, std::string_view ext) noexcept {
  if (path.size() < ext.size()) return false;
  const std::string_view tail = path.substr(path.size() - ext.size());
  for (std::size_t i = 0; i < ext.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(tail[i])) != ext[i]) return false;
  }
  return true;
}

[[noreturn, maybe_unused]] void no_openvdb(const std::string& path) {
  throw Error(path +
              ": .vdb files need OpenVDB, and this cedar was built without it "
              "(install libopenvdb-dev and reconfigure)");
}

}  // namespace

std::optional<ImageFormat> image_format_of(std::string_view path) noexcept {
  if (ends_with(path, ".cedar")) return ImageFormat::native;
  if (ends_with(path, ".nrrd")) return ImageFormat::nrrd;
  if (ends_with(path, ".mha") || ends_with(path, ".mhd")) return ImageFormat::metaimage;
  if (ends_with(path, ".vdb")) return ImageFormat::vdb;
  return std::nullopt;
}

const char* image_format_name(ImageFormat format) noexcept {
  switch (format) {
    case ImageFormat::nrrd:
      return "nrrd";
    case ImageFormat::metaimage:
      return "metaimage";
    case ImageFormat::vdb:
      return "vdb";
    case ImageFormat::native:
      break;
  }
  return "cedar";
}

bool image_format_available(ImageFormat format) noexcept {
#if CEDAR_HAVE_OPENVDB
  (void)format;
  return true;
#else
  return format != ImageFormat::vdb;
#endif
}

AnyImage read_image(const std::string& path, const ImageReadOptions& options) {
  switch (image_format_of(path).value_or(ImageFormat::native)) {
    case ImageFormat::nrrd:
      return read_nrrd(path, options);
    case ImageFormat::metaimage:
      return read_metaimage(path, options);
    case ImageFormat::vdb:
#if CEDAR_HAVE_OPENVDB
      return read_vdb(path, options);
#else
      no_openvdb(path);
#endif
    case ImageFormat::native:
      break;
  }
  Exec exec;
  exec.threads = options.threads;
  return read_native(path, exec);
}

void write_image(const std::string& path, const AnyImage& image, const ImageWriteOptions& options) {
  std::optional<ImageFormat> format = image_format_of(path);
  struct stat st {};
  if (!format && ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode))
    format = ImageFormat::native;  // -o /dev/stdout, a FIFO: the native format (issue 11)
  if (!format) {
    throw Error(path +
                ": unknown image extension: cedar writes images as .cedar, .nrrd, .mha, .mhd "
                "or .vdb");
  }
  if (options.native_version != 0 && *format != ImageFormat::native) {
    throw Error(path + ": a format version is for .cedar files only (this is " +
                image_format_name(*format) + ")");
  }
  if (*format == ImageFormat::native || *format == ImageFormat::vdb) {
    if (options.values != VolumeValues::integers || options.compress) {
      throw Error(path + ": " + image_format_name(*format) +
                  " files take no sample type or compression option (those are for .nrrd, .mha "
                  "and .mhd)");
    }
  }
  switch (*format) {
    case ImageFormat::nrrd:
      return write_nrrd(path, image, options);
    case ImageFormat::metaimage:
      return write_metaimage(path, image, options);
    case ImageFormat::vdb:
#if CEDAR_HAVE_OPENVDB
      if (const Cdr<3>* cdr = std::get_if<Cdr<3>>(&image))
        return write_vdb(path, *cdr, options.threads);
      throw Error(path + ": a .vdb level set holds a 3-dimensional cdr; this is " +
                  describe(image) + " (a 3-D BIR or TIR converts with --to cdr)");
#else
      no_openvdb(path);
#endif
    case ImageFormat::native:
      break;
  }
  NativeWriteOptions native;
  if (options.native_version != 0) native.version = options.native_version;
  native.exec.threads = options.threads;
  std::visit([&](const auto& im) { write_native(path, im, native); }, image);
}

}  // namespace cedar
