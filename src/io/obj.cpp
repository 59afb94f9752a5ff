// SPEC §9 (interchange: OBJ), §7 (meshes). Wavefront OBJ geometry only: `v` vertices, `f` faces
// (3-D) or `l` lines (2-D). Indices are 1-based, negative ones count back from the last vertex
// read so far; positive ones may refer forward and are range-checked once all vertices are known.
// The writer prints shortest round-trip decimals, so a mesh reads back bit for bit.

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "cedar/io/mesh_io.hpp"
#include "core/atomic_file.hpp"
#include "mesh_common.hpp"

namespace cedar {

namespace {

/// The OBJ file's text in order, in pieces handed to put(span) (issue 19): the header line, then
/// the `v` lines and the `f` / `l` lines in runs of kPiece records, kPieces runs formatted in
/// parallel (inside the caller's arena) into reused strings, then put in order. The text is the one
/// a serial loop prints; memory is a few megabytes whatever the mesh (the whole text was built in
/// one string and copied once more before).
template <int n, class Put>
void encode_obj_pieces(const Mesh<n>& mesh, const std::string& name, Put&& put) {
  static_assert(n == 2 || n == 3, "OBJ holds 2-D and 3-D meshes");
  io_detail::check_writable(mesh, name);
  const std::string header = "# written by cedar: " + std::to_string(mesh.vertices.size()) +
                             " vertices, " + std::to_string(mesh.simplices.size()) +
                             (n == 3 ? " triangles\n" : " segments\n");
  put(std::as_bytes(std::span(header.data(), header.size())));
  constexpr std::size_t kPiece = std::size_t{1} << 14, kPieces = 16;
  std::array<std::string, kPieces> text;
  const auto in_pieces = [&](std::size_t count, std::size_t bytes_each, auto&& line) {
    for (std::size_t first = 0; first < count; first += kPiece * kPieces) {
      const std::size_t pieces = std::min(kPieces, (count - first + kPiece - 1) / kPiece);
      tbb::parallel_for(std::size_t{0}, pieces, [&](std::size_t p) {
        std::string& out = text[p];
        out.clear();
        out.reserve(kPiece * bytes_each);
        const std::size_t lo = first + p * kPiece, hi = std::min(count, lo + kPiece);
        for (std::size_t k = lo; k < hi; ++k) line(out, k);
      });
      for (std::size_t p = 0; p < pieces; ++p)
        put(std::as_bytes(std::span(text[p].data(), text[p].size())));
    }
  };
  in_pieces(mesh.vertices.size(), 40, [&](std::string& out, std::size_t k) {
    out += 'v';
    for (int i = 0; i < n; ++i) {
      out += ' ';
      io_detail::append_number(out, mesh.vertices[k][i]);
    }
    if (n == 2) out += " 0";
    out += '\n';
  });
  in_pieces(mesh.simplices.size(), 24, [&](std::string& out, std::size_t k) {
    out += n == 3 ? 'f' : 'l';
    for (const std::uint32_t v : mesh.simplices[k]) {
      out += ' ';
      out += std::to_string(std::uint64_t{v} + 1);
    }
    out += '\n';
  });
}

}  // namespace

template <int n>
std::vector<std::byte> encode_obj(const Mesh<n>& mesh, const std::string& name) {
  return io_detail::collect_pieces([&](const auto& put) { encode_obj_pieces<n>(mesh, name, put); });
}

template <int n>
Mesh<n> decode_obj(std::span<const std::byte> bytes, const std::string& source_name) {
  static_assert(n == 2 || n == 3, "OBJ holds 2-D and 3-D meshes");
  io_detail::TextScanner in(bytes);
  const auto fail = [&](const std::string& what) -> void {
    throw Error(source_name + ": line " + std::to_string(in.line()) + ": " + what);
  };
  Mesh<n> mesh;
  // Positive indices may refer to vertices not read yet: those are resolved (and range-checked)
  // once every vertex is known, with the line they came from.
  struct Forward {
    std::size_t slot;  // simplex · n + corner
    std::int64_t index;
    int line;
  };
  std::vector<Forward> forward;
  std::vector<std::int64_t> polygon;
  std::string_view line;
  while (in.next_line(line)) {
    const auto t = io_detail::split_tokens(line.substr(0, line.find('#')));  // comments end lines
    if (t.empty()) continue;
    const std::string_view kw = t[0];
    if (kw == "v") {
      // 2-D files may leave z out; 3-D ones need it.
      if (t.size() < static_cast<std::size_t>(n) + 1)
        fail(std::string(n == 3 ? "v: expected \"v x y z\"" : "v: expected \"v x y [z]\"") +
             ", got " + std::to_string(t.size() - 1) + " numbers");
      Vec<n> p;
      for (int i = 0; i < std::min<int>(3, static_cast<int>(t.size()) - 1); ++i) {
        double x = 0;
        if (!io_detail::parse_finite(t[static_cast<std::size_t>(i) + 1], x))
          fail(std::string("v: coordinate ") + "xyz"[i] + ": " +
               io_detail::quote(t[static_cast<std::size_t>(i) + 1]) + " is not a finite number");
        if (i < n) {
          p[i] = x;
        } else if (x != 0) {
          fail("v: a 2-D mesh needs z = 0, got " + detail::format_number(x));
        }
      }
      if (static_cast<std::int64_t>(mesh.vertices.size()) >= kMaxMeshVertices)
        fail("more than " + std::to_string(kMaxMeshVertices) + " vertices");
      mesh.vertices.push_back(p);
      continue;
    }
    const bool simplex_kw = (n == 3 && kw == "f") || (n == 2 && kw == "l");
    if (simplex_kw) {
      polygon.clear();
      for (std::size_t j = 1; j < t.size(); ++j) {
        // "i", "i/j", "i//k", "i/j/k": the vertex index is the part before the first '/'.
        const std::string_view entry = t[j];
        const std::string_view first = entry.substr(0, entry.find('/'));
        std::int64_t k = 0;
        if (!io_detail::parse_int(first, k) || k == 0)
          fail(std::string(kw) + ": " + io_detail::quote(entry) +
               " is not a vertex reference (a non-zero integer, optionally /texture/normal)");
        const auto count = static_cast<std::int64_t>(mesh.vertices.size());
        if (k < 0) {
          if (k < -count)  // not -k > count: -k overflows for INT64_MIN
            fail(std::string(kw) + ": relative vertex index " + std::to_string(k) +
                 " before the first vertex (" + std::to_string(count) + " so far)");
          k = count + k;
        } else {
          if (k > kMaxMeshVertices)
            fail(std::string(kw) + ": vertex index " + std::to_string(k) +
                 " exceeds the limit of " + std::to_string(kMaxMeshVertices) + " vertices");
          k = k - 1;
        }
        polygon.push_back(k);
      }
      if (n == 3 && polygon.size() < 3)
        fail("f: a face needs at least 3 vertices, got " + std::to_string(polygon.size()));
      if (n == 2 && polygon.size() < 2)
        fail("l: a line needs at least 2 vertices, got " + std::to_string(polygon.size()));
      const std::size_t added = n == 3 ? polygon.size() - 2 : polygon.size() - 1;
      if (static_cast<std::int64_t>(mesh.simplices.size() + added) > kMaxMeshSimplices)
        fail("more than " + std::to_string(kMaxMeshSimplices) + " simplices");
      for (std::size_t j = 0; j < added; ++j) {
        // 3-D: a fan over the polygon; 2-D: consecutive pairs of the polyline.
        const std::array<std::int64_t, n> corners = [&] {
          if constexpr (n == 3) {
            return std::array<std::int64_t, 3>{polygon[0], polygon[j + 1], polygon[j + 2]};
          } else {
            return std::array<std::int64_t, 2>{polygon[j], polygon[j + 1]};
          }
        }();
        typename Mesh<n>::Simplex simplex{};
        const auto count = static_cast<std::int64_t>(mesh.vertices.size());
        for (std::size_t c = 0; c < static_cast<std::size_t>(n); ++c) {
          if (corners[c] < count) {
            simplex[c] = static_cast<std::uint32_t>(corners[c]);
          } else {
            forward.push_back({mesh.simplices.size() * n + c, corners[c], in.line()});
          }
        }
        mesh.simplices.push_back(simplex);
      }
      continue;
    }
    if (n == 2 && kw == "f") fail("f: a face in a 2-D mesh (use l lines)");
    static constexpr std::string_view kIgnored[] = {
        "vt",     "vn",     "vp",         "o",         "g",     "s",     "usemtl",   "mtllib",
        "l",      "p",      "cstype",     "deg",       "curv",  "curv2", "surf",     "parm",
        "trim",   "hole",   "end",        "mg",        "lod",   "bevel", "c_interp", "d_interp",
        "usemap", "maplib", "shadow_obj", "trace_obj", "ctech", "stech"};
    if (std::find(std::begin(kIgnored), std::end(kIgnored), kw) != std::end(kIgnored)) continue;
    fail("unknown statement " + io_detail::quote(kw));
  }
  const auto count = static_cast<std::int64_t>(mesh.vertices.size());
  for (const Forward& f : forward) {
    if (f.index >= count)
      throw Error(source_name + ": line " + std::to_string(f.line) + ": vertex index " +
                  std::to_string(f.index + 1) + " out of range (" + std::to_string(count) +
                  " vertices)");
    mesh.simplices[f.slot / n][f.slot % n] = static_cast<std::uint32_t>(f.index);
  }
  return mesh;
}

template <int n>
void write_obj(const std::string& path, const Mesh<n>& mesh) {
  // Streamed through the appending atomic writer, as PLY and STL are: the text never exists
  // whole in memory (a FIFO or device target excepted, see AtomicFileWriter), and nothing is
  // published on error.
  io_detail::AtomicFileWriter file(path);
  encode_obj_pieces<n>(mesh, path, [&](std::span<const std::byte> piece) { file.append(piece); });
  file.commit();
}

template <int n>
Mesh<n> read_obj(const std::string& path) {
  return decode_obj<n>(io_detail::read_whole_file(path), path);
}

#define CEDAR_OBJ_INSTANTIATE(n)                                                     \
  template std::vector<std::byte> encode_obj<n>(const Mesh<n>&, const std::string&); \
  template Mesh<n> decode_obj<n>(std::span<const std::byte>, const std::string&);    \
  template void write_obj<n>(const std::string&, const Mesh<n>&);                    \
  template Mesh<n> read_obj<n>(const std::string&);
CEDAR_OBJ_INSTANTIATE(2)
CEDAR_OBJ_INSTANTIATE(3)
#undef CEDAR_OBJ_INSTANTIATE

}  // namespace cedar
