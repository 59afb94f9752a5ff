// SPEC §9: NRRD (teem's "Nearly Raw Raster Data", format NRRD0001–NRRD0005) with an attached
// header, raw or gzip data. Writes what VTK's vtkNrrdReader, ITK and 3D Slicer read; reads what
// they write for scalar volumes. Conventions in include/cedar/io/nrrd.hpp; fields in
// docs/format.md "Interchange".

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <string_view>

#include "cedar/detail/format.hpp"
#include "cedar/io/nrrd.hpp"
#include "cedar/version.hpp"
#include "core/atomic_file.hpp"
#include "core/errors.hpp"
#include "volume.hpp"

namespace cedar {
namespace {

using namespace io_detail;  // Volume, SampleType, fail, format_number: the volume machinery

/// NRRD's sample types (every spelling the format allows); the first of a type is the one written.
constexpr io_detail::SampleTypeName kTypes[] = {
    {"int8", SampleType::int8},
    {"signed char", SampleType::int8},
    {"int8_t", SampleType::int8},
    {"uchar", SampleType::uint8},
    {"unsigned char", SampleType::uint8},
    {"uint8", SampleType::uint8},
    {"uint8_t", SampleType::uint8},
    {"int16", SampleType::int16},
    {"short", SampleType::int16},
    {"short int", SampleType::int16},
    {"signed short", SampleType::int16},
    {"signed short int", SampleType::int16},
    {"int16_t", SampleType::int16},
    {"ushort", SampleType::uint16},
    {"unsigned short", SampleType::uint16},
    {"unsigned short int", SampleType::uint16},
    {"uint16", SampleType::uint16},
    {"uint16_t", SampleType::uint16},
    {"int32", SampleType::int32},
    {"int", SampleType::int32},
    {"signed int", SampleType::int32},
    {"int32_t", SampleType::int32},
    {"uint", SampleType::uint32},
    {"unsigned int", SampleType::uint32},
    {"uint32", SampleType::uint32},
    {"uint32_t", SampleType::uint32},
    {"int64", SampleType::int64},
    {"longlong", SampleType::int64},
    {"long long", SampleType::int64},
    {"long long int", SampleType::int64},
    {"signed long long", SampleType::int64},
    {"signed long long int", SampleType::int64},
    {"int64_t", SampleType::int64},
    {"ulonglong", SampleType::uint64},
    {"unsigned long long", SampleType::uint64},
    {"unsigned long long int", SampleType::uint64},
    {"uint64", SampleType::uint64},
    {"uint64_t", SampleType::uint64},
    {"float", SampleType::float32},
    {"double", SampleType::float64},
};

/// "(a,b,c) (d,e,f) none" → the vectors (an empty vector for "none"); false on a syntax error.
bool parse_vectors(std::string_view text, std::vector<std::vector<double>>& out) {
  out.clear();
  std::size_t k = 0;
  while (true) {
    while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
    if (k == text.size()) return true;
    if (text.substr(k, 4) == "none") {
      out.emplace_back();
      k += 4;
      continue;
    }
    if (text[k] != '(') return false;
    const std::size_t close = text.find(')', k);
    if (close == std::string_view::npos) return false;
    std::vector<double> v;
    std::string_view inner = text.substr(k + 1, close - k - 1);
    while (true) {
      const std::size_t comma = inner.find(',');
      double x = 0;
      if (!io_detail::parse_double(io_detail::trim(inner.substr(0, comma)), x)) return false;
      v.push_back(x);
      if (comma == std::string_view::npos) break;
      inner.remove_prefix(comma + 1);
    }
    out.push_back(std::move(v));
    k = close + 1;
  }
}

std::string vector_text(const std::vector<double>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + format_number(v[i]);
  return s + ")";
}

// ---- writer ---------------------------------------------------------------------------------
std::string header_text(const Volume& v, bool gzip) {
  const auto n = static_cast<std::size_t>(v.dimension);
  std::string h = "NRRD0004\n";
  h += "# cedar " + std::string(version_string) + ": a " + v.keys.at("kind") +
       " image, one sample per cell at the cell centre (docs/format.md \"Interchange\")\n";
  h += std::string("type: ") + io_detail::sample_type_name(kTypes, v.type) + "\n";
  h += "dimension: " + std::to_string(n) + "\n";
  h += "space dimension: " + std::to_string(n) + "\n";
  h += "sizes:";
  for (const std::int64_t s : v.size) h += " " + std::to_string(s);
  h += "\nspace directions:";
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> dir(n, 0.0);
    dir[i] = v.sigma;
    h += " " + vector_text(dir);
  }
  h += "\nkinds:";
  for (std::size_t i = 0; i < n; ++i) h += " domain";
  h += "\ncenters:";
  for (std::size_t i = 0; i < n; ++i) h += " cell";
  h += "\nendian: little\n";
  h += std::string("encoding: ") + (gzip ? "gzip" : "raw") + "\n";
  h += "space origin: " + vector_text(v.first_sample) + "\n";
  for (const auto& [key, value] : v.keys) h += "cedar_" + key + ":=" + value + "\n";
  h += "\n";
  return h;
}

std::span<const std::byte> bytes_of(const std::string& s) {
  return std::as_bytes(std::span<const char>(s.data(), s.size()));
}

/// The file into `out` (append, write_at: a std::vector or an AtomicFileWriter): the header with
/// a placeholder checksum, the samples as they are made (deflated on the way for gzip), then the
/// header again with the checksum, which has the placeholder's length.
template <class Out>
void encode_into(const AnyImage& image, Volume v, const VolumeWriteOptions& options,
                 const std::string& name, Out& out) {
  const std::uint64_t at = out.size();
  const std::string placeholder = header_text(v, options.compress);
  out.append(bytes_of(placeholder));
  v.keys["checksum"] = io_detail::stream_samples_into(
      image, v, io_detail::writer_stream_options(options), options.compress, true, out);
  const std::string header = header_text(v, options.compress);
  if (header.size() != placeholder.size())
    fail(name, "cedar_checksum", "internal: the header changed length");
  out.write_at(at, bytes_of(header));
}

// ---- reader ---------------------------------------------------------------------------------

/// The header's fields ("field: value") and cedar key/values ("cedar_key:=value", without the
/// prefix), and where the data starts.
struct Header {
  std::map<std::string, std::string> fields;
  std::map<std::string, std::string> keys;
  std::size_t data_at = 0;
  std::string source;

  const std::string* get(const std::string& name) const {
    const auto it = fields.find(name);
    return it == fields.end() ? nullptr : &it->second;
  }
  const std::string& require(const std::string& name) const {
    const std::string* s = get(name);
    if (!s) fail(source, name, "missing");
    return *s;
  }
};

/// The magic line and the header's lines up to the first empty line.
Header read_header(std::span<const std::byte> bytes, const std::string& source) {
  const std::size_t limit = std::min(bytes.size(), io_detail::kMaxVolumeHeaderBytes);
  const std::string_view all(reinterpret_cast<const char*>(bytes.data()), limit);
  if (all.substr(0, 7) != "NRRD000" || all.size() < 9 || all[7] < '1' || all[7] > '5' ||
      (all[8] != '\n' && all[8] != '\r')) {
    fail(source, "magic", "not a NRRD file (the first line must be NRRD0001 to NRRD0005)");
  }
  Header h;
  h.source = source;
  std::size_t pos = all.find('\n');
  while (true) {
    const std::size_t end = all.find('\n', pos + 1);
    if (end == std::string_view::npos) {
      fail(source, "header",
           bytes.size() > io_detail::kMaxVolumeHeaderBytes
               ? "no empty line ends the header within " +
                     std::to_string(io_detail::kMaxVolumeHeaderBytes) + " bytes"
               : "no empty line ends the header (truncated file?)");
    }
    std::string_view line = all.substr(pos + 1, end - pos - 1);
    pos = end;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) break;
    if (line.front() == '#') continue;
    const std::size_t kv = line.find(":=");
    const std::size_t colon = line.find(": ");
    if (kv != std::string_view::npos && (colon == std::string_view::npos || kv < colon)) {
      const std::string key(line.substr(0, kv));
      if (key.rfind("cedar_", 0) == 0) {
        const std::string name = key.substr(6);
        if (!h.keys.emplace(name, io_detail::trim(line.substr(kv + 2))).second)
          fail(source, key, "appears twice");
      }
      continue;  // other key/values are the writer's business
    }
    if (colon == std::string_view::npos) {
      fail(source, "header",
           "line '" + std::string(line.substr(0, 60)) +
               "' is neither 'field: value' nor "
               "'key:=value'");
    }
    const std::string field(line.substr(0, colon));
    if (!h.fields.emplace(field, io_detail::trim(line.substr(colon + 2))).second)
      fail(source, field, "appears twice");
  }
  h.data_at = pos + 1;
  return h;
}

/// Every field is one cedar knows; no detached data, no skipping.
void check_fields(const Header& h) {
  const std::string& source = h.source;
  static const std::set<std::string> kKnown = {"type",
                                               "dimension",
                                               "sizes",
                                               "encoding",
                                               "endian",
                                               "spacings",
                                               "space directions",
                                               "space origin",
                                               "space",
                                               "space dimension",
                                               "kinds",
                                               "centers",
                                               "centerings",
                                               "content",
                                               "units",
                                               "space units",
                                               "labels",
                                               "thicknesses",
                                               "axis mins",
                                               "axismins",
                                               "axis maxs",
                                               "axismaxs",
                                               "measurement frame",
                                               "sample units",
                                               "sampleunits",
                                               "min",
                                               "max",
                                               "old min",
                                               "oldmin",
                                               "old max",
                                               "oldmax",
                                               "line skip",
                                               "lineskip",
                                               "byte skip",
                                               "byteskip",
                                               "data file",
                                               "datafile",
                                               "block size",
                                               "blocksize",
                                               "number"};
  for (const auto& [name, value] : h.fields) {
    if (!kKnown.count(name)) fail(source, name, "unknown NRRD field");
  }
  if (h.get("data file") || h.get("datafile"))
    fail(source, "data file", "detached data files are not supported (use an attached header)");
  for (const char* skip : {"line skip", "lineskip", "byte skip", "byteskip"}) {
    if (const std::string* s = h.get(skip); s && *s != "0")
      fail(source, skip, "must be 0 (skipping is not supported), got '" + *s + "'");
  }
}

/// type, dimension, space dimension, space.
void read_type_and_dimension(const Header& h, Volume& v) {
  const std::string& source = h.source;
  const auto get = [&](const std::string& name) { return h.get(name); };
  const auto require = [&](const std::string& name) -> const std::string& {
    return h.require(name);
  };
  const std::string& type = require("type");
  if (!io_detail::sample_type_of(kTypes, type, v.type)) {
    fail(source, "type",
         "'" + type +
             "' is not a scalar type cedar reads (integers of 8 to 64 bits, float, "
             "double)");
  }
  std::int64_t dim = 0;
  if (!io_detail::parse_int(require("dimension"), dim) || dim < 1 || dim > 4)
    fail(source, "dimension", "must be from 1 to 4, got '" + require("dimension") + "'");
  v.dimension = static_cast<int>(dim);
  if (const std::string* s = get("space dimension")) {
    std::int64_t sd = 0;
    if (!io_detail::parse_int(*s, sd) || sd != dim) {
      fail(source, "space dimension",
           "must equal the dimension " + std::to_string(dim) +
               " (no oblique or embedded "
               "volumes), got '" +
               *s + "'");
    }
  }
  if (const std::string* s = get("space")) {
    if (dim != 3 || s->find("time") != std::string::npos)
      fail(source, "space", "'" + *s + "' needs a 3-dimensional volume without time");
    if (get("space dimension")) fail(source, "space", "given together with space dimension");
  }
}

void read_sizes(const Header& h, Volume& v) {
  const std::string& source = h.source;
  const auto n = static_cast<std::size_t>(v.dimension);
  const std::vector<std::string> sizes = io_detail::split_words(h.require("sizes"));
  if (sizes.size() != n)
    fail(source, "sizes",
         "must hold " + std::to_string(n) + " sizes, got '" + h.require("sizes") + "'");
  for (const std::string& s : sizes) {
    std::int64_t x = 0;
    if (!io_detail::parse_int(s, x)) fail(source, "sizes", "'" + s + "' is not an integer");
    v.size.push_back(x);
  }
}

/// The spacing: space directions (diagonal, the same on every axis) or spacings.
void read_spacing(const Header& h, Volume& v) {
  const std::string& source = h.source;
  const auto n = static_cast<std::size_t>(v.dimension);
  const auto get = [&](const std::string& name) { return h.get(name); };
  std::vector<double> spacing;
  if (const std::string* s = get("space directions")) {
    if (get("spacings")) fail(source, "spacings", "given together with space directions");
    std::vector<std::vector<double>> dirs;
    if (!parse_vectors(*s, dirs) || dirs.size() != n)
      fail(source, "space directions", "must hold " + std::to_string(n) + " vectors (a,b,..)");
    for (std::size_t i = 0; i < n; ++i) {
      if (dirs[i].size() != n)
        fail(source, "space directions",
             "vector " + std::to_string(i) + " must have " + std::to_string(n) + " components");
      for (std::size_t j = 0; j < n; ++j) {
        if (j != i && dirs[i][j] != 0) {
          fail(source, "space directions",
               "must be axis-aligned (cedar has no rotated volumes), got " + *s);
        }
      }
      spacing.push_back(dirs[i][i]);
    }
  } else if (const std::string* sp = get("spacings")) {
    for (const std::string& w : io_detail::split_words(*sp)) {
      double x = 0;
      if (!io_detail::parse_double(w, x)) fail(source, "spacings", "'" + w + "' is not a number");
      spacing.push_back(x);
    }
    if (spacing.size() != n)
      fail(source, "spacings", "must hold " + std::to_string(n) + " numbers");
  } else {
    spacing.assign(n, 1.0);  // NRRD: no spacing given means unit spacing
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(spacing[i]) || !(spacing[i] > 0)) {
      fail(source, get("space directions") ? "space directions" : "spacings",
           "every spacing must be a finite number > 0, got " + format_number(spacing[i]));
    }
    if (std::fabs(spacing[i] - spacing[0]) > 1e-9 * spacing[0]) {
      fail(source, get("space directions") ? "space directions" : "spacings",
           "cedar's cells are cubes: every axis needs the same spacing, got " +
               format_number(spacing[0]) + " and " + format_number(spacing[i]));
    }
  }
  v.sigma = spacing[0];
}

void read_origin(const Header& h, Volume& v) {
  const std::string& source = h.source;
  const auto n = static_cast<std::size_t>(v.dimension);
  if (const std::string* s = h.get("space origin")) {
    std::vector<std::vector<double>> o;
    if (!parse_vectors(*s, o) || o.size() != 1 || o[0].size() != n)
      fail(source, "space origin", "must be one vector of " + std::to_string(n) + " numbers");
    v.first_sample = o[0];
  } else {
    v.first_sample.assign(n, 0.0);
  }
}

/// The samples: raw or gzip, little- or big-endian, their size checked against the
/// `data_size` bytes that follow the header before anything is allocated; `raw` reads those
/// bytes. Returns the source of the samples and sets `big`.
std::unique_ptr<io_detail::SampleSource> data_source(const Header& h, const Volume& v,
                                                     std::uint64_t data_size,
                                                     std::unique_ptr<io_detail::SampleSource> raw,
                                                     bool& big) {
  const std::string& source = h.source;
  const auto get = [&](const std::string& name) { return h.get(name); };
  const auto require = [&](const std::string& name) -> const std::string& {
    return h.require(name);
  };
  const std::string& encoding = require("encoding");
  const bool gzip = encoding == "gzip" || encoding == "gz";
  if (!gzip && encoding != "raw") {
    fail(source, "encoding",
         "'" + encoding +
             "' is not supported (cedar reads raw and gzip; ascii, hex and bzip2 "
             "are not)");
  }
  const int b = io_detail::sample_bytes(v.type);
  big = false;
  if (const std::string* e = get("endian")) {
    if (*e != "little" && *e != "big")
      fail(source, "endian", "must be little or big, got '" + *e + "'");
    big = *e == "big";
  } else if (b > 1) {
    fail(source, "endian", "missing (needed for samples of more than one byte)");
  }

  // Sizes against the file before anything is allocated.
  const std::uint64_t need = io_detail::data_bytes(v);
  if (!gzip && data_size != need) {
    fail(source, "sizes",
         "the header declares " + std::to_string(need) + " bytes of data, the file holds " +
             std::to_string(data_size));
  }
  if (gzip && need > data_size * io_detail::kDeflateMaxExpansion + 64) {
    fail(source, "sizes",
         "the header declares " + std::to_string(need) + " bytes of data, more than " +
             std::to_string(data_size) + " bytes of gzip can hold");
  }
  if (!gzip) return raw;
  return io_detail::inflate_source(std::move(raw), data_size, need, source, "encoding");
}

/// The header and geometry (no samples) of the NRRD whose first bytes are `head` (all of the
/// file, or at least its first kMaxVolumeHeaderBytes + 1).
Volume parse_header(std::span<const std::byte> head, const std::string& source, Header& h) {
  h = read_header(head, source);
  check_fields(h);
  Volume v;
  v.keys = h.keys;
  read_type_and_dimension(h, v);
  read_sizes(h, v);
  read_spacing(h, v);
  read_origin(h, v);
  io_detail::check_geometry(v, source, "sizes", "space directions", "space origin");
  return v;
}

}  // namespace

std::vector<std::byte> encode_nrrd(const AnyImage& image, const VolumeWriteOptions& options,
                                   const std::string& name) {
  io_detail::ByteVectorOut out;
  encode_into(image, io_detail::volume_header_of(image, options.values, name), options, name, out);
  return std::move(out.bytes);
}

void write_nrrd(const std::string& path, const AnyImage& image, const VolumeWriteOptions& options) {
  Volume header = io_detail::volume_header_of(image, options.values, path);  // errors first
  io_detail::AtomicFileWriter file(path);
  encode_into(image, std::move(header), options, path, file);
  file.commit();
}

AnyImage decode_nrrd(std::span<const std::byte> bytes, const std::string& source_name,
                     const VolumeReadOptions& options) {
  Header h;
  const Volume v = parse_header(bytes, source_name, h);
  const std::span<const std::byte> data = bytes.subspan(h.data_at);
  bool big = false;
  const auto samples = data_source(h, v, data.size(), io_detail::memory_source(data), big);
  return io_detail::image_of(v, *samples, big, options, source_name);
}

AnyImage read_nrrd(const std::string& path, const VolumeReadOptions& options) {
  // The header from the file's first bytes, then the samples slab by slab: never the whole file
  // in memory (docs/format.md "Interchange: memory").
  std::uint64_t file_size = 0;
  const std::vector<std::byte> head =
      io_detail::read_file_head(path, io_detail::kMaxVolumeHeaderBytes + 1, file_size);
  Header h;
  const Volume v = parse_header(head, path, h);
  const std::uint64_t data_size = file_size - h.data_at;
  bool big = false;
  const auto samples =
      data_source(h, v, data_size, io_detail::file_source(path, h.data_at, data_size), big);
  return io_detail::image_of(v, *samples, big, options, path);
}

}  // namespace cedar
