// SPEC §9: MetaImage (ITK's MetaIO): .mha (header and data in one file, ElementDataFile =
// LOCAL) and .mhd (header; the data in the file ElementDataFile names). Raw or zlib-compressed
// data (CompressedData = True). Conventions in include/cedar/io/nrrd.hpp; fields in
// docs/format.md "Interchange".

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "cedar/detail/format.hpp"
#include "cedar/io/nrrd.hpp"
#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "volume.hpp"

namespace cedar {
namespace {

using namespace io_detail;  // Volume, SampleType, fail, format_number: the volume machinery

/// MetaImage's element types; the first of a type is the one written.
constexpr io_detail::SampleTypeName kTypes[] = {
    {"MET_CHAR", SampleType::int8},       {"MET_UCHAR", SampleType::uint8},
    {"MET_SHORT", SampleType::int16},     {"MET_USHORT", SampleType::uint16},
    {"MET_INT", SampleType::int32},       {"MET_UINT", SampleType::uint32},
    {"MET_LONG", SampleType::int32},      {"MET_ULONG", SampleType::uint32},
    {"MET_LONG_LONG", SampleType::int64}, {"MET_ULONG_LONG", SampleType::uint64},
    {"MET_FLOAT", SampleType::float32},   {"MET_DOUBLE", SampleType::float64},
};

/// Width of CompressedDataSize in a single-file .mha: the header is written before the data, so
/// the size is written last, into a field of fixed width (the digits, then spaces: MetaIO and
/// cedar read the number and ignore the trailing blanks), wide enough for any 64-bit size.
constexpr std::size_t kPaddedSizeWidth = 20;

std::string header_text(const Volume& v, bool compress, std::uint64_t compressed_size,
                        const std::string& data_file, bool pad_size = false) {
  const auto n = static_cast<std::size_t>(v.dimension);
  std::string h;
  h += "ObjectType = Image\n";
  h += "NDims = " + std::to_string(n) + "\n";
  h += "BinaryData = True\n";
  h += "BinaryDataByteOrderMSB = False\n";
  h += std::string("CompressedData = ") + (compress ? "True" : "False") + "\n";
  if (compress) {
    std::string size = std::to_string(compressed_size);
    if (pad_size) size.resize(kPaddedSizeWidth, ' ');
    h += "CompressedDataSize = " + size + "\n";
  }
  h += "TransformMatrix =";
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) h += i == j ? " 1" : " 0";
  h += "\nOffset =";
  for (const double o : v.first_sample) h += " " + format_number(o);
  h += "\nElementSpacing =";
  for (std::size_t i = 0; i < n; ++i) h += " " + format_number(v.sigma);
  h += "\nDimSize =";
  for (const std::int64_t s : v.size) h += " " + std::to_string(s);
  h += std::string("\nElementType = ") + io_detail::sample_type_name(kTypes, v.type) + "\n";
  // After ElementType: MetaIO (VTK's vtkMetaImageReader) stops parsing at an unknown field placed
  // between DimSize and ElementType.
  for (const auto& [key, value] : v.keys) h += "cedar_" + key + " = " + value + "\n";
  h += "ElementDataFile = " + data_file + "\n";
  return h;
}

std::vector<std::byte> bytes_of(const std::string& s) {
  std::vector<std::byte> out(s.size());
  std::memcpy(out.data(), s.data(), s.size());
  return out;
}

// ---- reader ---------------------------------------------------------------------------------
struct Header {
  Volume volume;
  bool compressed = false;
  std::int64_t compressed_size = -1;  ///< CompressedDataSize, when given
  bool big = false;
  std::string data_file;    ///< LOCAL or a file name
  std::size_t data_at = 0;  ///< for LOCAL: where the data start
};

Header parse_header(std::span<const std::byte> bytes, const std::string& source) {
  const std::size_t limit = std::min(bytes.size(), io_detail::kMaxVolumeHeaderBytes);
  const std::string_view all(reinterpret_cast<const char*>(bytes.data()), limit);
  Header h;
  Volume& v = h.volume;
  std::map<std::string, std::string> fields;
  std::size_t pos = 0;
  bool ended = false;
  while (pos < all.size()) {
    const std::size_t end = all.find('\n', pos);
    if (end == std::string_view::npos) break;
    std::string_view line = all.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (io_detail::trim(line).empty()) continue;
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) {
      fail(source, "header",
           "line '" + std::string(line.substr(0, 60)) +
               "' is not 'Field = value' (not a "
               "MetaImage header?)");
    }
    const std::string field = io_detail::trim(line.substr(0, eq));
    const std::string value = io_detail::trim(line.substr(eq + 1));
    if (field.rfind("cedar_", 0) == 0) {
      if (!v.keys.emplace(field.substr(6), value).second) fail(source, field, "appears twice");
      continue;
    }
    if (!fields.emplace(field, value).second) fail(source, field, "appears twice");
    if (field == "ElementDataFile") {
      ended = true;
      break;
    }
  }
  if (!ended) {
    fail(source, "ElementDataFile",
         fields.empty() ? "not a MetaImage file (no 'Field = value' header)"
                        : "missing: it must end the header");
  }
  h.data_at = pos;
  const auto get = [&](const std::string& name) -> const std::string* {
    const auto it = fields.find(name);
    return it == fields.end() ? nullptr : &it->second;
  };
  const auto require = [&](const std::string& name) -> const std::string& {
    const std::string* s = get(name);
    if (!s) fail(source, name, "missing");
    return *s;
  };
  const auto boolean = [&](const std::string& name, bool fallback) {
    const std::string* s = get(name);
    if (!s) return fallback;
    if (*s == "True" || *s == "true" || *s == "1") return true;
    if (*s == "False" || *s == "false" || *s == "0") return false;
    fail(source, name, "must be True or False, got '" + *s + "'");
  };
  const auto numbers = [&](const std::string& name, std::size_t count) {
    std::vector<double> out;
    for (const std::string& w : io_detail::split_words(require(name))) {
      double x = 0;
      if (!io_detail::parse_double(w, x) || !std::isfinite(x))
        fail(source, name, "'" + w + "' is not a finite number");
      out.push_back(x);
    }
    if (out.size() != count)
      fail(source, name,
           "must hold " + std::to_string(count) + " numbers, got '" + require(name) + "'");
    return out;
  };

  if (const std::string* s = get("ObjectType"); s && *s != "Image")
    fail(source, "ObjectType", "must be Image, got '" + *s + "'");
  std::int64_t dim = 0;
  if (!io_detail::parse_int(require("NDims"), dim) || dim < 1 || dim > 4)
    fail(source, "NDims", "must be from 1 to 4, got '" + require("NDims") + "'");
  v.dimension = static_cast<int>(dim);
  const auto n = static_cast<std::size_t>(dim);
  for (const std::string& w : io_detail::split_words(require("DimSize"))) {
    std::int64_t x = 0;
    if (!io_detail::parse_int(w, x)) fail(source, "DimSize", "'" + w + "' is not an integer");
    v.size.push_back(x);
  }
  if (v.size.size() != n) fail(source, "DimSize", "must hold " + std::to_string(n) + " sizes");
  const std::string& type = require("ElementType");
  if (!io_detail::sample_type_of(kTypes, type, v.type)) {
    fail(source, "ElementType",
         "'" + type +
             "' is not a scalar type cedar reads (MET_CHAR .. MET_ULONG_LONG, "
             "MET_FLOAT, MET_DOUBLE)");
  }
  if (const std::string* s = get("ElementNumberOfChannels"); s && *s != "1")
    fail(source, "ElementNumberOfChannels", "must be 1 (scalar volumes only), got '" + *s + "'");
  if (!boolean("BinaryData", true)) fail(source, "BinaryData", "ASCII data are not supported");
  h.compressed = boolean("CompressedData", false);
  if (const std::string* s = get("CompressedDataSize")) {
    if (!io_detail::parse_int(*s, h.compressed_size) || h.compressed_size < 0)
      fail(source, "CompressedDataSize", "must be an integer >= 0, got '" + *s + "'");
  }
  const bool msb1 = boolean("BinaryDataByteOrderMSB", false);
  const bool msb2 = boolean("ElementByteOrderMSB", msb1);
  if (get("BinaryDataByteOrderMSB") && get("ElementByteOrderMSB") && msb1 != msb2)
    fail(source, "ElementByteOrderMSB", "disagrees with BinaryDataByteOrderMSB");
  h.big = msb2;
  const std::vector<double> spacing =
      numbers(get("ElementSpacing") ? "ElementSpacing" : "ElementSize", n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(spacing[i] > 0))
      fail(source, "ElementSpacing", "every spacing must be > 0, got " + format_number(spacing[i]));
    if (std::fabs(spacing[i] - spacing[0]) > 1e-9 * spacing[0]) {
      fail(source, "ElementSpacing",
           "cedar's cells are cubes: every axis needs the same spacing, got " +
               format_number(spacing[0]) + " and " + format_number(spacing[i]));
    }
  }
  v.sigma = spacing[0];
  const char* origin_field = get("Offset")     ? "Offset"
                             : get("Origin")   ? "Origin"
                             : get("Position") ? "Position"
                                               : nullptr;
  v.first_sample = origin_field ? numbers(origin_field, n) : std::vector<double>(n, 0.0);
  for (const char* rot : {"TransformMatrix", "Rotation", "Orientation"}) {
    if (!get(rot)) continue;
    const std::vector<double> m = numbers(rot, n * n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (m[i * n + j] != (i == j ? 1.0 : 0.0))
          fail(source, rot, "must be the identity (cedar has no rotated volumes)");
  }
  io_detail::check_geometry(v, source, "DimSize", "ElementSpacing",
                            origin_field ? origin_field : "Offset");
  h.data_file = require("ElementDataFile");
  if (h.data_file == "LIST" || h.data_file.find('%') != std::string::npos ||
      h.data_file.find(' ') != std::string::npos) {
    fail(source, "ElementDataFile",
         "'" + h.data_file + "': lists and patterns of data files are not supported");
  }
  return h;
}

/// The samples: raw or zlib, their size checked against the `data_size` bytes of `data_name`
/// (the file, or the data file) before anything is allocated; `raw` reads those bytes.
std::unique_ptr<io_detail::SampleSource> data_source(const Header& h, std::uint64_t data_size,
                                                     std::unique_ptr<io_detail::SampleSource> raw,
                                                     const std::string& source,
                                                     const std::string& data_name) {
  const Volume& v = h.volume;
  const std::uint64_t need = io_detail::data_bytes(v);
  if (!h.compressed) {
    if (data_size != need) {
      fail(source, "DimSize",
           "the header declares " + std::to_string(need) + " bytes of data, " + data_name +
               " holds " + std::to_string(data_size));
    }
    return raw;
  }
  if (h.compressed_size >= 0 && static_cast<std::uint64_t>(h.compressed_size) != data_size) {
    fail(source, "CompressedDataSize",
         std::to_string(h.compressed_size) + " disagrees with the " + std::to_string(data_size) +
             " bytes " + data_name + " holds");
  }
  if (need > data_size * io_detail::kDeflateMaxExpansion + 64) {
    fail(source, "DimSize",
         "the header declares " + std::to_string(need) + " bytes of data, more than " +
             std::to_string(data_size) + " compressed bytes can hold");
  }
  return io_detail::inflate_source(std::move(raw), data_size, need, source, "CompressedData");
}

}  // namespace

namespace {

/// The samples of `v`'s image into `out` as they are made, deflated on the way when compressed;
/// sets v's checksum. Returns the bytes of data written.
template <class Out>
std::uint64_t stream_data(const AnyImage& image, Volume& v, const VolumeWriteOptions& options,
                          Out& out) {
  const std::uint64_t start = out.size();
  v.keys["checksum"] = io_detail::stream_samples_into(
      image, v, io_detail::writer_stream_options(options), options.compress, false, out);
  return out.size() - start;
}

/// A single-file MetaImage into `out`: the header with a placeholder checksum (and, compressed, a
/// placeholder CompressedDataSize) of the same length, the samples streamed (deflated on the way
/// when compressed), then the header rewritten in place. Nothing but a slab of samples and the
/// deflater's buffer is held in memory.
template <class Out>
void encode_single(const AnyImage& image, Volume v, const VolumeWriteOptions& options,
                   const std::string& name, Out& out) {
  const bool compress = options.compress;
  const std::uint64_t at = out.size();
  const std::vector<std::byte> placeholder = bytes_of(header_text(v, compress, 0, "LOCAL", true));
  out.append(placeholder);
  const std::uint64_t size = stream_data(image, v, options, out);
  const std::vector<std::byte> header = bytes_of(header_text(v, compress, size, "LOCAL", true));
  if (header.size() != placeholder.size())
    fail(name, "cedar_checksum", "internal: the header changed length");
  out.write_at(at, header);
}

}  // namespace

std::vector<std::byte> encode_metaimage(const AnyImage& image, const VolumeWriteOptions& options,
                                        const std::string& name) {
  io_detail::ByteVectorOut out;
  encode_single(image, io_detail::volume_header_of(image, options.values, name), options, name,
                out);
  return std::move(out.bytes);
}

std::string metaimage_written_data_file(const std::string& path, bool compress) {
  std::filesystem::path p(path);
  if (p.extension() != ".mhd") return {};
  return p.replace_extension(compress ? ".zraw" : ".raw").string();
}

std::string metaimage_data_file(const std::string& path) {
  try {
    std::uint64_t file_size = 0;
    const std::vector<std::byte> head =
        io_detail::read_file_head(path, io_detail::kMaxVolumeHeaderBytes + 1, file_size);
    const Header h = parse_header(head, path);
    if (h.data_file == "LOCAL") return {};
    return (std::filesystem::path(path).parent_path() / h.data_file).string();
  } catch (const Error&) {
    return {};  // read_metaimage refuses it before touching a data file
  }
}

void write_metaimage(const std::string& path, const AnyImage& image,
                     const VolumeWriteOptions& options) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  Volume v = io_detail::volume_header_of(image, options.values, path);  // errors first
  if (target.extension() != ".mhd") {
    io_detail::AtomicFileWriter file(path);
    encode_single(image, std::move(v), options, path, file);
    file.commit();
    return;
  }
  const fs::path data_path = metaimage_written_data_file(path, options.compress);
  // Data first: a header is never left pointing at a missing or partial data file.
  io_detail::AtomicFileWriter data(data_path.string());
  const std::uint64_t size = stream_data(image, v, options, data);
  data.commit();
  io_detail::write_file_atomic(
      path, bytes_of(header_text(v, options.compress, size, data_path.filename().string())));
}

AnyImage decode_metaimage(std::span<const std::byte> bytes, const std::string& source_name,
                          const VolumeReadOptions& options) {
  Header h = parse_header(bytes, source_name);
  if (h.data_file != "LOCAL") {
    fail(source_name, "ElementDataFile",
         "'" + h.data_file + "': a MetaImage in memory must hold its data (LOCAL)");
  }
  const std::span<const std::byte> data = bytes.subspan(h.data_at);
  const auto samples =
      data_source(h, data.size(), io_detail::memory_source(data), source_name, "the file");
  return io_detail::image_of(h.volume, *samples, h.big, options, source_name);
}

AnyImage read_metaimage(const std::string& path, const VolumeReadOptions& options) {
  namespace fs = std::filesystem;
  // The header from the file's first bytes, then the samples slab by slab from the file or the
  // data file: never the whole data in memory (docs/format.md "Interchange: memory").
  std::uint64_t file_size = 0;
  const std::vector<std::byte> head =
      io_detail::read_file_head(path, io_detail::kMaxVolumeHeaderBytes + 1, file_size);
  Header h = parse_header(head, path);
  std::unique_ptr<io_detail::SampleSource> samples;
  if (h.data_file == "LOCAL") {
    const std::uint64_t data_size = file_size - h.data_at;
    samples = data_source(h, data_size, io_detail::file_source(path, h.data_at, data_size), path,
                          "the file");
  } else {
    const fs::path data_path = fs::path(path).parent_path() / h.data_file;
    // The data file's real size is checked against the header before it is read.
    std::error_code ec;
    const auto size = fs::file_size(data_path, ec);
    if (ec) fail(path, "ElementDataFile", data_path.string() + ": cannot open: " + ec.message());
    samples = data_source(h, size, io_detail::file_source(data_path.string(), 0, size), path,
                          data_path.string());
  }
  return io_detail::image_of(h.volume, *samples, h.big, options, path);
}

}  // namespace cedar
