#pragma once
// SPEC §9, DESIGN "Reliability": what the mesh readers and writers of src/io (stl.cpp, ply.cpp,
// obj.cpp, svg.cpp) share — the checks a mesh passes before it is written, little-endian byte
// output, and a text scanner that counts lines so that every message can name one. Internal.

#include <bit>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/io/mesh_io.hpp"
#include "cedar/mesh.hpp"

namespace cedar::io_detail {

/// A writer never produces a file a reader rejects: indices in range, finite coordinates, the
/// optional attributes one per vertex / simplex.
template <int n>
void check_writable(const Mesh<n>& mesh, const std::string& name) {
  if (static_cast<std::int64_t>(mesh.vertices.size()) > kMaxMeshVertices)
    throw Error(name + ": " + std::to_string(mesh.vertices.size()) + " vertices, more than the " +
                std::to_string(kMaxMeshVertices) + " a mesh file may hold");
  if (static_cast<std::int64_t>(mesh.simplices.size()) > kMaxMeshSimplices)
    throw Error(name + ": " + std::to_string(mesh.simplices.size()) + " simplices, more than the " +
                std::to_string(kMaxMeshSimplices) + " a mesh file may hold");
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(mesh.vertices[v][i]))
        throw Error(name + ": vertex " + std::to_string(v) + ": coordinate " + std::to_string(i) +
                    " is " + detail::format_number(mesh.vertices[v][i]) + ", not a finite number");
  for (std::size_t s = 0; s < mesh.simplices.size(); ++s)
    for (const std::uint32_t k : mesh.simplices[s])
      if (k >= mesh.vertices.size())
        throw Error(name + ": simplex " + std::to_string(s) + ": vertex index " +
                    std::to_string(k) + " out of range (" + std::to_string(mesh.vertices.size()) +
                    " vertices)");
  if (!mesh.vertex_colours.empty() && mesh.vertex_colours.size() != mesh.vertices.size())
    throw Error(name + ": " + std::to_string(mesh.vertex_colours.size()) + " vertex colours for " +
                std::to_string(mesh.vertices.size()) + " vertices");
  if (!mesh.simplex_scalars.empty() && mesh.simplex_scalars.size() != mesh.simplices.size())
    throw Error(name + ": " + std::to_string(mesh.simplex_scalars.size()) +
                " simplex scalars for " + std::to_string(mesh.simplices.size()) + " simplices");
}

/// `x` as a float32, which must be finite (binary STL and PLY store float32).
inline float to_float(double x, const std::string& name, std::size_t vertex) {
  const float f = static_cast<float>(x);
  if (!std::isfinite(f))
    throw Error(name + ": vertex " + std::to_string(vertex) + ": coordinate " +
                detail::format_number(x) + " does not fit a float32");
  return f;
}

/// Little-endian output.
class ByteWriter {
 public:
  void reserve(std::size_t bytes) { out_.reserve(bytes); }
  void text(std::string_view s) {
    for (const char c : s) out_.push_back(static_cast<std::byte>(c));
  }
  void u8(std::uint8_t x) { out_.push_back(static_cast<std::byte>(x)); }
  void u32(std::uint32_t x) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  void i32(std::int32_t x) { u32(static_cast<std::uint32_t>(x)); }
  void f32(float x) { u32(std::bit_cast<std::uint32_t>(x)); }
  std::vector<std::byte> take() { return std::move(out_); }

 private:
  std::vector<std::byte> out_;
};

/// The bytes of a piecewise encoder (the mesh writers stream pieces to their files; encode_obj,
/// encode_ply and encode_stl collect them): `encode(put)` calls put(piece) in order.
template <class Encode>
std::vector<std::byte> collect_pieces(Encode&& encode, std::size_t reserve = 0) {
  std::vector<std::byte> out;
  out.reserve(reserve);
  encode(
      [&](std::span<const std::byte> piece) { out.insert(out.end(), piece.begin(), piece.end()); });
  return out;
}

/// The shortest decimal that reads back as the same double, "-0" for −0.
inline void append_number(std::string& out, double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

/// A finite double from a whole token, or false ("nan", "inf", "1e999", "1x" are not numbers).
inline bool parse_finite(std::string_view token, double& x) {
  if (token.empty()) return false;
  const char* first = token.data();
  if (*first == '+') ++first;  // from_chars does not take a leading '+'
  const char* last = token.data() + token.size();
  if (first == last || *first == 'n' || *first == 'N' || *first == 'i' || *first == 'I')
    return false;
  const auto r = std::from_chars(first, last, x);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(x);
}

/// A signed integer from a whole token, or false.
inline bool parse_int(std::string_view token, std::int64_t& x) {
  if (token.empty()) return false;
  const char* first = token.data();
  if (*first == '+') ++first;
  const char* last = token.data() + token.size();
  const auto r = std::from_chars(first, last, x);
  return r.ec == std::errc() && r.ptr == last && first != last;
}

/// Splits text into lines and whitespace-separated tokens, counting lines from 1 (for messages).
class TextScanner {
 public:
  TextScanner(std::span<const std::byte> bytes, std::size_t offset = 0, int line = 1)
      : text_(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
        pos_(offset),
        line_(line) {}

  bool at_end() const noexcept { return pos_ >= text_.size(); }
  int line() const noexcept { return line_; }
  std::size_t offset() const noexcept { return pos_; }
  std::size_t remaining() const noexcept { return text_.size() - pos_; }

  /// The next line without its terminator (\n, \r\n or \r); false at the end.
  bool next_line(std::string_view& line) {
    if (at_end()) return false;
    line_ = next_line_number_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r') ++pos_;
    line = text_.substr(start, pos_ - start);
    if (pos_ < text_.size() && text_[pos_] == '\r') {
      ++pos_;
      if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
    } else if (pos_ < text_.size()) {
      ++pos_;  // '\n'
    }
    ++next_line_number_;
    return true;
  }

  /// The next whitespace-separated token, possibly on a later line; empty at the end.
  std::string_view next_token() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n' ||
          (text_[pos_] == '\r' && (pos_ + 1 >= text_.size() || text_[pos_ + 1] != '\n')))
        ++next_line_number_;
      ++pos_;
    }
    line_ = next_line_number_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  /// Skips the rest of the current line (after a token: "solid name with spaces").
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r') ++pos_;
  }

  static bool is_space(char c) noexcept {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }

 private:
  std::string_view text_;
  std::size_t pos_;
  int line_;
  int next_line_number_ = line_;
};

/// Splits one line into whitespace-separated tokens.
inline std::vector<std::string_view> split_tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && TextScanner::is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !TextScanner::is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

/// A token for a message: at most 40 characters, non-printable bytes as '?'.
inline std::string quote(std::string_view token) {
  std::string s = "\"";
  for (std::size_t i = 0; i < token.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    s += (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  if (token.size() > 40) s += "...";
  return s + "\"";
}

/// The lower-cased extension of `path` including the dot ("" when there is none).
inline std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return ext;
}

}  // namespace cedar::io_detail
