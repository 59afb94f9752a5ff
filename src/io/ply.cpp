// SPEC §9 (interchange: PLY, binary, with vertex colours), §7 (meshes). The reader follows the
// PLY header literally: each element's properties in order, any scalar type, lists for faces; it
// checks the counts of every element against the bytes the body has before it allocates, and
// range-checks every index. 3-D meshes are faces; 2-D meshes are edges (element `edge`, the name
// the PLY documentation gives, with vertex1 vertex2) over vertices with z = 0.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "cedar/io/mesh_io.hpp"
#include "core/atomic_file.hpp"
#include "mesh_common.hpp"

namespace cedar {
namespace {

enum class Type : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

struct TypeName {
  const char* name;
  Type type;
};
constexpr std::array<TypeName, 16> kTypeNames = {{{"char", Type::i8},
                                                  {"int8", Type::i8},
                                                  {"uchar", Type::u8},
                                                  {"uint8", Type::u8},
                                                  {"short", Type::i16},
                                                  {"int16", Type::i16},
                                                  {"ushort", Type::u16},
                                                  {"uint16", Type::u16},
                                                  {"int", Type::i32},
                                                  {"int32", Type::i32},
                                                  {"uint", Type::u32},
                                                  {"uint32", Type::u32},
                                                  {"float", Type::f32},
                                                  {"float32", Type::f32},
                                                  {"double", Type::f64},
                                                  {"float64", Type::f64}}};

/// Stores x little-endian at `at`; returns the byte after it.
std::byte* store_le(std::byte* at, std::uint32_t x) {
  for (int i = 0; i < 4; ++i) *at++ = static_cast<std::byte>(x >> (8 * i));
  return at;
}

std::size_t type_bytes(Type t) {
  switch (t) {
    case Type::i8:
    case Type::u8:
      return 1;
    case Type::i16:
    case Type::u16:
      return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32:
      return 4;
    case Type::f64:
      return 8;
  }
  return 8;
}

bool is_integer(Type t) {
  return t != Type::f32 && t != Type::f64;
}

struct Property {
  std::string name;
  bool list = false;
  Type count_type = Type::u8;  // lists only
  Type type = Type::f32;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  int line = 0;  // of its "element" line, for messages
};

enum class Format { ascii, little, big };

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  std::size_t body = 0;  // offset of the first byte after end_header's line
  int body_line = 0;     // ASCII: the line the body starts on
};

Header parse_header(std::span<const std::byte> bytes, const std::string& source) {
  io_detail::TextScanner in(bytes);
  const auto fail = [&](const std::string& what) -> void {
    throw Error(source + ": line " + std::to_string(in.line()) + ": PLY header: " + what);
  };
  Header h;
  std::string_view line;
  if (!in.next_line(line) || line != "ply")
    throw Error(source + ": line 1: not a PLY file (the first line must be \"ply\")");
  bool have_format = false, ended = false;
  while (in.next_line(line)) {
    const auto t = io_detail::split_tokens(line);
    if (t.empty()) continue;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      if (t.size() != 1) fail("text after end_header");
      ended = true;
      break;
    }
    if (t[0] == "format") {
      if (have_format) fail("a second format line");
      if (t.size() != 3)
        fail("format: expected \"format <ascii|binary_little_endian|binary_big_endian> 1.0\"");
      if (t[1] == "ascii")
        h.format = Format::ascii;
      else if (t[1] == "binary_little_endian")
        h.format = Format::little;
      else if (t[1] == "binary_big_endian")
        h.format = Format::big;
      else
        fail("format: unknown format " + io_detail::quote(t[1]));
      if (t[2] != "1.0")
        fail("format: unsupported version " + io_detail::quote(t[2]) + " (only 1.0)");
      have_format = true;
      continue;
    }
    if (!have_format) fail("expected the format line, got " + io_detail::quote(t[0]));
    if (t[0] == "element") {
      if (t.size() != 3) fail("element: expected \"element <name> <count>\"");
      Element e;
      e.name = std::string(t[1]);
      e.line = in.line();
      std::int64_t count = 0;
      if (!io_detail::parse_int(t[2], count) || count < 0)
        fail("element " + e.name + ": count " + io_detail::quote(t[2]) +
             " is not an integer in 0.." +
             std::to_string(std::numeric_limits<std::int64_t>::max()));
      e.count = static_cast<std::uint64_t>(count);
      for (const Element& other : h.elements)
        if (other.name == e.name) fail("element " + e.name + " declared twice");
      h.elements.push_back(std::move(e));
      continue;
    }
    if (t[0] == "property") {
      if (h.elements.empty()) fail("property before any element");
      Element& e = h.elements.back();
      Property p;
      const auto type_of = [&](std::string_view name) {
        for (const TypeName& tn : kTypeNames)
          if (name == tn.name) return tn.type;
        fail("element " + e.name + ": unknown property type " + io_detail::quote(name) +
             " (char uchar short ushort int uint float double, or int8 … float64)");
        return Type::f64;
      };
      if (t.size() >= 2 && t[1] == "list") {
        if (t.size() != 5)
          fail("element " + e.name + ": expected \"property list <count type> <type> <name>\"");
        p.list = true;
        p.count_type = type_of(t[2]);
        p.type = type_of(t[3]);
        p.name = std::string(t[4]);
        if (!is_integer(p.count_type))
          fail("element " + e.name + ": property " + p.name +
               ": a list count must have an integer type");
      } else {
        if (t.size() != 3) fail("element " + e.name + ": expected \"property <type> <name>\"");
        p.type = type_of(t[1]);
        p.name = std::string(t[2]);
      }
      for (const Property& other : e.properties)
        if (other.name == p.name)
          fail("element " + e.name + ": property " + p.name + " declared twice");
      e.properties.push_back(std::move(p));
      continue;
    }
    fail("unknown header line " + io_detail::quote(t[0]));
  }
  if (!ended) throw Error(source + ": PLY header: no end_header line (the file ends first)");
  h.body = in.offset();
  h.body_line = in.line() + 1;
  // Every count against the bytes the body has, before anything is allocated: an item takes at
  // least the fixed part of its properties in binary (a list at least its count), and in ASCII at
  // least one character and one separator per property (the very last separator may be missing).
  std::uint64_t left = bytes.size() - h.body + (h.format == Format::ascii ? 1 : 0);
  for (const Element& e : h.elements) {
    std::uint64_t per_item = 0;
    for (const Property& p : e.properties)
      per_item += h.format == Format::ascii ? 2 : type_bytes(p.list ? p.count_type : p.type);
    if (per_item == 0) continue;  // no properties: nothing to read, whatever the count
    if (e.count > left / per_item) {
      throw Error(source + ": line " + std::to_string(e.line) + ": PLY header: element " + e.name +
                  ": count " + std::to_string(e.count) + " needs at least " +
                  (e.count > std::numeric_limits<std::uint64_t>::max() / per_item
                       ? std::string("2^64")
                       : std::to_string(e.count * per_item)) +
                  " bytes, the file has " + std::to_string(bytes.size() - h.body) +
                  " after the header");
    }
    left -= e.count * per_item;
  }
  return h;
}

/// Reads the body's values one at a time, in binary or ASCII, with the place for messages.
class BodyReader {
 public:
  BodyReader(std::span<const std::byte> bytes, const Header& h, const std::string& source)
      : bytes_(bytes),
        format_(h.format),
        pos_(h.body),
        text_(bytes, h.body, h.body_line),
        source_(source) {}

  [[noreturn]] void fail(const std::string& what) const {
    if (format_ == Format::ascii)
      throw Error(source_ + ": line " + std::to_string(text_.line()) + ": " + what);
    throw Error(source_ + ": byte " + std::to_string(value_at_) + ": " + what);
  }

  /// One value of type `t`, as a double (exact for every PLY integer type). Binary floats may be
  /// NaN or infinite here; the caller decides whether that matters.
  double read(Type t, const std::string& what) {
    if (format_ == Format::ascii) {
      const std::string_view token = text_.next_token();
      if (token.empty()) fail(what + ": the file ends");
      if (is_integer(t)) {
        std::int64_t x = 0;
        if (!io_detail::parse_int(token, x) || x < min_of(t) || x > max_of(t))
          fail(what + ": " + io_detail::quote(token) + " is not a " + type_label(t));
        return static_cast<double>(x);
      }
      double x = 0;
      if (!io_detail::parse_finite(token, x))
        fail(what + ": " + io_detail::quote(token) + " is not a finite number");
      return x;
    }
    value_at_ = pos_;
    const std::size_t size = type_bytes(t);
    if (bytes_.size() - pos_ < size) fail(what + ": the file ends");
    std::array<unsigned char, 8> b{};
    for (std::size_t i = 0; i < size; ++i) {
      const std::size_t from = format_ == Format::little ? i : size - 1 - i;
      b[i] = static_cast<unsigned char>(bytes_[pos_ + from]);
    }
    pos_ += size;
    std::uint64_t u = 0;
    for (std::size_t i = size; i-- > 0;) u = (u << 8) | b[i];
    switch (t) {
      case Type::i8:
        return static_cast<std::int8_t>(u);
      case Type::u8:
        return static_cast<std::uint8_t>(u);
      case Type::i16:
        return static_cast<std::int16_t>(u);
      case Type::u16:
        return static_cast<std::uint16_t>(u);
      case Type::i32:
        return static_cast<std::int32_t>(u);
      case Type::u32:
        return static_cast<std::uint32_t>(u);
      case Type::f32:
        return std::bit_cast<float>(static_cast<std::uint32_t>(u));
      case Type::f64:
        return std::bit_cast<double>(u);
    }
    return 0;
  }

  /// After the last element: nothing but whitespace (ASCII) or nothing at all (binary) is left.
  void finish() {
    if (format_ == Format::ascii) {
      const std::string_view token = text_.next_token();
      if (!token.empty()) fail("text after the last element: " + io_detail::quote(token));
    } else if (pos_ != bytes_.size()) {
      value_at_ = pos_;
      fail(std::to_string(bytes_.size() - pos_) + " bytes after the last element");
    }
  }

 private:
  static std::int64_t min_of(Type t) {
    switch (t) {
      case Type::i8:
        return -128;
      case Type::i16:
        return -32768;
      case Type::i32:
        return std::numeric_limits<std::int32_t>::min();
      default:
        return 0;
    }
  }
  static std::int64_t max_of(Type t) {
    switch (t) {
      case Type::i8:
        return 127;
      case Type::u8:
        return 255;
      case Type::i16:
        return 32767;
      case Type::u16:
        return 65535;
      case Type::i32:
        return std::numeric_limits<std::int32_t>::max();
      default:
        return std::numeric_limits<std::uint32_t>::max();
    }
  }
  static const char* type_label(Type t) {
    switch (t) {
      case Type::i8:
        return "char (-128..127)";
      case Type::u8:
        return "uchar (0..255)";
      case Type::i16:
        return "short";
      case Type::u16:
        return "ushort";
      case Type::i32:
        return "int";
      default:
        return "uint";
    }
  }

  std::span<const std::byte> bytes_;
  Format format_;
  std::size_t pos_;
  std::size_t value_at_ = 0;
  io_detail::TextScanner text_;
  const std::string& source_;
};

std::string item(const Element& e, std::uint64_t i) {
  return "element " + e.name + "[" + std::to_string(i) + "]";
}

/// An index property value: an integer in 0..vertices−1.
std::uint32_t vertex_index(BodyReader& in, double x, std::uint64_t vertices,
                           const std::string& what) {
  if (!(x >= 0 && x < static_cast<double>(vertices)) || x != std::floor(x))
    in.fail(what + ": vertex index " + detail::format_number(x) + " out of range (" +
            std::to_string(vertices) + " vertices)");
  return static_cast<std::uint32_t>(x);
}

int property_index(const Element& e, const char* name) {
  for (std::size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].name == name) return static_cast<int>(i);
  return -1;
}

/// PLY to Mesh<n> in named steps: the vertex element's roles (coordinates, colours), each
/// simplex element's roles (indices, quality), checked against the header before the body is
/// read; then the body, element by element, item by item.
template <int n>
class Decoder {
 public:
  Decoder(std::span<const std::byte> bytes, const std::string& source)
      : bytes_(bytes), source_(source), h_(parse_header(bytes, source)) {}

  Mesh<n> run() {
    find_vertex_roles();
    mesh_.vertices.resize(vertices_);  // bounded by the body's size (parse_header) and the limit
    if (colours_ == 3) mesh_.vertex_colours.resize(vertices_);
    BodyReader in(bytes_, h_, source_);
    for (const Element& e : h_.elements) {
      if (e.properties.empty()) continue;
      read_element(in, e);
    }
    in.finish();
    return std::move(mesh_);
  }

 private:
  /// The roles of one simplex element's properties.
  struct SimplexRoles {
    bool is_simplex = false;
    int indices = -1, quality = -1;
    std::array<int, 2> ends{-1, -1};
  };

  [[noreturn]] void header_fail(const Element& e, const std::string& what) const {
    throw Error(source_ + ": line " + std::to_string(e.line) + ": PLY header: element " + e.name +
                ": " + what);
  }

  /// The vertex element: x, y (z) scalars, and red, green, blue all or none.
  void find_vertex_roles() {
    for (const Element& e : h_.elements)
      if (e.name == "vertex") vertex_ = &e;
    if (vertex_ == nullptr) throw Error(source_ + ": PLY header: no element vertex");
    static constexpr std::array<const char*, 3> kAxes = {"x", "y", "z"};
    for (std::size_t i = 0; i < 3; ++i) {
      axis_[i] = property_index(*vertex_, kAxes[i]);
      if (axis_[i] < 0 && static_cast<int>(i) < n)
        header_fail(*vertex_, std::string("no property ") + kAxes[i]);
      if (axis_[i] >= 0 && vertex_->properties[static_cast<std::size_t>(axis_[i])].list)
        header_fail(*vertex_, std::string("property ") + kAxes[i] + " is a list");
    }
    static constexpr std::array<const char*, 3> kColours = {"red", "green", "blue"};
    for (std::size_t i = 0; i < 3; ++i) {
      colour_[i] = property_index(*vertex_, kColours[i]);
      if (colour_[i] < 0) continue;
      ++colours_;
      if (vertex_->properties[static_cast<std::size_t>(colour_[i])].list)
        header_fail(*vertex_, std::string("property ") + kColours[i] + " is a list");
    }
    if (colours_ != 0 && colours_ != 3)
      header_fail(*vertex_, "has some of red, green, blue but not all three");
    vertices_ = vertex_->count;
    if (vertices_ > static_cast<std::uint64_t>(kMaxMeshVertices))
      header_fail(*vertex_, "count " + std::to_string(vertices_) + " exceeds the limit of " +
                                std::to_string(kMaxMeshVertices) + " vertices");
  }

  /// A face (3-D: vertex_indices, a list of integers) or edge (2-D: vertex1, vertex2 integer
  /// scalars) element, with an optional scalar quality.
  SimplexRoles simplex_roles(const Element& e) {
    SimplexRoles r;
    r.is_simplex = (n == 3 && e.name == "face") || (n == 2 && e.name == "edge");
    if (!r.is_simplex) return r;
    r.quality = property_index(e, "quality");
    if (r.quality >= 0 && e.properties[static_cast<std::size_t>(r.quality)].list)
      header_fail(e, "property quality is a list");
    if (n == 3) {
      r.indices = property_index(e, "vertex_indices");
      if (r.indices < 0) r.indices = property_index(e, "vertex_index");
      if (r.indices < 0) header_fail(e, "no property vertex_indices");
      const Property& p = e.properties[static_cast<std::size_t>(r.indices)];
      if (!p.list || !is_integer(p.type))
        header_fail(e, "property " + p.name + " must be a list of an integer type");
    } else {
      r.ends = {property_index(e, "vertex1"), property_index(e, "vertex2")};
      for (const int k : r.ends) {
        if (k < 0) header_fail(e, "no properties vertex1 and vertex2");
        const Property& p = e.properties[static_cast<std::size_t>(k)];
        if (p.list || !is_integer(p.type))
          header_fail(e, "property " + p.name + " must be a scalar of an integer type");
      }
    }
    if (e.count > static_cast<std::uint64_t>(kMaxMeshSimplices))
      header_fail(e, "count " + std::to_string(e.count) + " exceeds the limit of " +
                         std::to_string(kMaxMeshSimplices) + " simplices");
    mesh_.simplices.reserve(e.count);
    if (r.quality >= 0) {
      mesh_.simplex_scalars.reserve(e.count);
      scalars_ = true;
    }
    return r;
  }

  void read_element(BodyReader& in, const Element& e) {
    const SimplexRoles roles = simplex_roles(e);
    for (std::uint64_t i = 0; i < e.count; ++i) {
      double quality = 0;
      std::array<std::uint32_t, 2> segment{};
      polygon_.clear();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const Property& p = e.properties[k];
        const std::string what = item(e, i) + "." + p.name;
        if (p.list) {
          read_list(in, p, roles.is_simplex && static_cast<int>(k) == roles.indices, what);
          continue;
        }
        const double x = in.read(p.type, what);
        if (&e == vertex_) {
          vertex_value(in, p, static_cast<int>(k), x, i, what);
        } else if (roles.is_simplex) {
          if (static_cast<int>(k) == roles.quality) {
            quality = x;
          } else if (static_cast<int>(k) == roles.ends[0]) {
            segment[0] = vertex_index(in, x, vertices_, what);
          } else if (static_cast<int>(k) == roles.ends[1]) {
            segment[1] = vertex_index(in, x, vertices_, what);
          }
        }
      }
      if (roles.is_simplex) add_simplex(in, e, i, segment, quality);
    }
  }

  /// A list property; the vertex indices of a face are kept in polygon_.
  void read_list(BodyReader& in, const Property& p, bool indices, const std::string& what) {
    const double count = in.read(p.count_type, what + " (count)");
    if (count < 0) in.fail(what + ": negative list count " + detail::format_number(count));
    if (indices && count < 3)
      in.fail(what + ": a face needs at least 3 vertices, got " + detail::format_number(count));
    for (double j = 0; j < count; ++j) {
      const double x = in.read(p.type, what);
      if (!indices) continue;
      if (static_cast<std::int64_t>(mesh_.simplices.size() + polygon_.size()) >=
          kMaxMeshSimplices + 2)
        in.fail(what + ": more than " + std::to_string(kMaxMeshSimplices) + " triangles");
      polygon_.push_back(vertex_index(in, x, vertices_, what));
    }
  }

  /// Property k of vertex i: a coordinate (finite; z = 0 in 2-D) or a colour (0..255 integers or
  /// [0, 1] floats).
  void vertex_value(BodyReader& in, const Property& p, int k, double x, std::uint64_t i,
                    const std::string& what) {
    for (int a = 0; a < 3; ++a) {
      if (k != axis_[static_cast<std::size_t>(a)]) continue;
      if (!std::isfinite(x))
        in.fail(what + ": " + detail::format_number(x) + " is not a finite number");
      if (a < n) {
        mesh_.vertices[i][a] = x;
      } else if (x != 0) {
        in.fail(what + ": a 2-D mesh needs z = 0, got " + detail::format_number(x));
      }
    }
    for (std::size_t c = 0; c < 3; ++c) {
      if (k != colour_[c]) continue;
      double v = x;
      if (!is_integer(p.type)) {
        if (!(x >= 0 && x <= 1))
          in.fail(what + ": colour " + detail::format_number(x) + " not in [0, 1]");
        v = std::round(x * 255);
      } else if (!(x >= 0 && x <= 255)) {
        in.fail(what + ": colour " + detail::format_number(x) + " not in 0..255");
      }
      mesh_.vertex_colours[i][c] = static_cast<std::uint8_t>(v);
    }
  }

  /// Item i of a simplex element: a polygon fanned into triangles (3-D) or a segment (2-D).
  void add_simplex(BodyReader& in, const Element& e, std::uint64_t i,
                   const std::array<std::uint32_t, 2>& segment, double quality) {
    if constexpr (n == 3) {
      (void)segment;
      for (std::size_t j = 1; j + 1 < polygon_.size(); ++j) {
        if (static_cast<std::int64_t>(mesh_.simplices.size()) >= kMaxMeshSimplices)
          in.fail(item(e, i) + ": more than " + std::to_string(kMaxMeshSimplices) + " triangles");
        mesh_.simplices.push_back({polygon_[0], polygon_[j], polygon_[j + 1]});
        if (scalars_) mesh_.simplex_scalars.push_back(static_cast<float>(quality));
      }
    } else {
      (void)in;
      (void)e;
      (void)i;
      mesh_.simplices.push_back({segment[0], segment[1]});
      if (scalars_) mesh_.simplex_scalars.push_back(static_cast<float>(quality));
    }
  }

  std::span<const std::byte> bytes_;
  const std::string& source_;
  const Header h_;
  const Element* vertex_ = nullptr;
  std::array<int, 3> axis_{}, colour_{};
  int colours_ = 0;
  std::uint64_t vertices_ = 0;
  bool scalars_ = false;
  std::vector<std::uint32_t> polygon_;
  Mesh<n> mesh_;
};

template <int n>
Mesh<n> decode(std::span<const std::byte> bytes, const std::string& source) {
  return Decoder<n>(bytes, source).run();
}

}  // namespace

namespace {

/// The PLY file's bytes in order, in pieces handed to put(span): the header, then the vertex and
/// simplex records in batches, each batch filled in parallel into one reused buffer of fixed-size
/// records (no per-record writes, no buffer the size of the file). A coordinate beyond float32
/// throws (naming the first such vertex) before its batch is put.
template <int n, class Put>
void encode_ply_pieces(const Mesh<n>& mesh, const std::string& name, Put&& put) {
  static_assert(n == 2 || n == 3, "PLY holds 2-D and 3-D meshes");
  io_detail::check_writable(mesh, name);
  const bool colours = !mesh.vertex_colours.empty();
  const bool scalars = !mesh.simplex_scalars.empty();
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by cedar\n";
  header += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (colours) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if constexpr (n == 3) {
    header += "element face " + std::to_string(mesh.simplices.size()) + "\n";
    header += "property list uchar int vertex_indices\n";
  } else {
    header += "element edge " + std::to_string(mesh.simplices.size()) + "\n";
    header += "property int vertex1\nproperty int vertex2\n";
  }
  if (scalars) header += "property float quality\n";
  header += "end_header\n";
  put(std::as_bytes(std::span(header.data(), header.size())));
  const std::size_t vertex_bytes = 12 + (colours ? 3 : 0);
  const std::size_t simplex_bytes = (n == 3 ? 1 : 0) + 4 * n + (scalars ? 4 : 0);
  constexpr std::size_t kBatch = std::size_t{1} << 18;  // records per piece (≤ 4 MiB)
  constexpr std::size_t kGrain = std::size_t{1} << 14;
  std::vector<std::byte> buffer(kBatch * std::max(vertex_bytes, simplex_bytes));
  for (std::size_t first = 0; first < mesh.vertices.size(); first += kBatch) {
    const std::size_t last = std::min(mesh.vertices.size(), first + kBatch);
    std::atomic<std::size_t> first_bad{last};  // a coordinate beyond float32
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t v = r.begin(); v != r.end(); ++v) {
                          std::byte* at = buffer.data() + (v - first) * vertex_bytes;
                          std::array<float, 3> x{};
                          for (int i = 0; i < n; ++i) {
                            x[static_cast<std::size_t>(i)] =
                                static_cast<float>(mesh.vertices[v][i]);
                            if (!std::isfinite(x[static_cast<std::size_t>(i)])) {
                              std::size_t seen = first_bad.load();
                              while (v < seen && !first_bad.compare_exchange_weak(seen, v)) {
                              }
                            }
                          }
                          for (const float f : x)
                            at = store_le(at, std::bit_cast<std::uint32_t>(f));
                          if (colours)
                            for (const std::uint8_t c : mesh.vertex_colours[v])
                              *at++ = static_cast<std::byte>(c);
                        }
                      });
    if (first_bad.load() < last) {
      const std::size_t v = first_bad.load();
      for (int i = 0; i < n; ++i) (void)io_detail::to_float(mesh.vertices[v][i], name, v);
    }
    put(std::span<const std::byte>(buffer.data(), (last - first) * vertex_bytes));
  }
  for (std::size_t first = 0; first < mesh.simplices.size(); first += kBatch) {
    const std::size_t last = std::min(mesh.simplices.size(), first + kBatch);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t s = r.begin(); s != r.end(); ++s) {
                          std::byte* at = buffer.data() + (s - first) * simplex_bytes;
                          if (n == 3) *at++ = std::byte{3};
                          for (const std::uint32_t k : mesh.simplices[s]) at = store_le(at, k);
                          if (scalars)
                            at =
                                store_le(at, std::bit_cast<std::uint32_t>(mesh.simplex_scalars[s]));
                        }
                      });
    put(std::span<const std::byte>(buffer.data(), (last - first) * simplex_bytes));
  }
}

}  // namespace

template <int n>
std::vector<std::byte> encode_ply(const Mesh<n>& mesh, const std::string& name) {
  return io_detail::collect_pieces([&](const auto& put) { encode_ply_pieces<n>(mesh, name, put); });
}

template <int n>
Mesh<n> decode_ply(std::span<const std::byte> bytes, const std::string& source_name) {
  static_assert(n == 2 || n == 3, "PLY holds 2-D and 3-D meshes");
  return decode<n>(bytes, source_name);
}

template <int n>
void write_ply(const std::string& path, const Mesh<n>& mesh) {
  // Streamed through the appending atomic writer: the file never exists whole in memory (a
  // FIFO or device target excepted, see AtomicFileWriter), and nothing is published on error.
  io_detail::AtomicFileWriter file(path);
  encode_ply_pieces<n>(mesh, path, [&](std::span<const std::byte> piece) { file.append(piece); });
  file.commit();
}

template <int n>
Mesh<n> read_ply(const std::string& path) {
  return decode_ply<n>(io_detail::read_whole_file(path), path);
}

#define CEDAR_PLY_INSTANTIATE(n)                                                     \
  template std::vector<std::byte> encode_ply<n>(const Mesh<n>&, const std::string&); \
  template Mesh<n> decode_ply<n>(std::span<const std::byte>, const std::string&);    \
  template void write_ply<n>(const std::string&, const Mesh<n>&);                    \
  template Mesh<n> read_ply<n>(const std::string&);
CEDAR_PLY_INSTANTIATE(2)
CEDAR_PLY_INSTANTIATE(3)
#undef CEDAR_PLY_INSTANTIATE

}  // namespace cedar
