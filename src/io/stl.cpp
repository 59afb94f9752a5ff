// SPEC §9 (interchange: STL binary and ASCII read, binary write), §7 (the orientation convention:
// (v₁ − v₀) × (v₂ − v₀) points out, as STL's normal does). The reader welds vertices with
// identical coordinates, because STL stores every triangle's corners separately and check_mesh
// can judge closedness and manifoldness only on shared vertices.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "cedar/io/mesh_io.hpp"
#include "core/atomic_file.hpp"
#include "mesh_common.hpp"

namespace cedar {
namespace {

constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kTriangleBytes = 50;  // normal, 3 vertices (float32 × 12), u16 attribute

/// Stores x little-endian at `at`; returns the byte after it.
std::byte* store_u32(std::byte* at, std::uint32_t x) {
  for (int i = 0; i < 4; ++i) *at++ = static_cast<std::byte>(x >> (8 * i));
  return at;
}

/// Welds vertices by exact coordinate equality (−0 and +0 are equal), numbering them in order of
/// first appearance so the result does not depend on hashing.
class Welder {
 public:
  explicit Welder(std::size_t expected) { index_.reserve(expected); }
  std::uint32_t add(const Vec<3>& p, Mesh<3>& mesh) {
    Key key{};
    for (int i = 0; i < 3; ++i)
      key[static_cast<std::size_t>(i)] = std::bit_cast<std::uint64_t>(p[i] + 0.0);
    const auto [it, inserted] =
        index_.try_emplace(key, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(p);
    return it->second;
  }

 private:
  using Key = std::array<std::uint64_t, 3>;
  struct Hash {
    std::size_t operator()(const Key& k) const noexcept {
      std::uint64_t h = 0x9E3779B97F4A7C15ull;
      for (const std::uint64_t x : k) {
        h ^= x + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
        h *= 0xBF58476D1CE4E5B9ull;
      }
      return static_cast<std::size_t>(h ^ (h >> 31));
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> index_;
};

std::uint32_t load_u32(const std::byte* p) {
  std::uint32_t x = 0;
  for (int i = 3; i >= 0; --i) x = (x << 8) | static_cast<std::uint32_t>(p[i]);
  return x;
}

float load_f32(const std::byte* p) {
  return std::bit_cast<float>(load_u32(p));
}

bool looks_like_text(std::span<const std::byte> bytes) {
  for (const std::byte b : bytes) {
    const auto c = static_cast<unsigned char>(b);
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\v' && c != '\f') return false;
    if (c == 0x7F) return false;
  }
  return true;
}

bool starts_with_solid(std::span<const std::byte> bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && io_detail::TextScanner::is_space(static_cast<char>(bytes[i]))) ++i;
  static constexpr char kSolid[] = "solid";
  for (std::size_t k = 0; k < 5; ++k, ++i)
    if (i >= bytes.size() || static_cast<char>(bytes[i]) != kSolid[k]) return false;
  return i == bytes.size() || io_detail::TextScanner::is_space(static_cast<char>(bytes[i]));
}

Mesh<3> decode_binary(std::span<const std::byte> bytes, std::uint32_t count,
                      const std::string& source) {
  if (count > kMaxMeshSimplices)
    throw Error(source + ": byte 80: binary STL: " + std::to_string(count) +
                " triangles, more than the limit of " + std::to_string(kMaxMeshSimplices));
  Mesh<3> mesh;
  mesh.simplices.reserve(count);
  mesh.vertices.reserve(std::min<std::size_t>(count, std::size_t{1} << 20));
  Welder welder(std::min<std::size_t>(count, std::size_t{1} << 20));
  for (std::uint32_t t = 0; t < count; ++t) {
    const std::size_t at = kHeaderBytes + 4 + std::size_t{t} * kTriangleBytes;
    Mesh<3>::Simplex simplex{};
    for (int k = 0; k < 3; ++k) {
      Vec<3> p;
      for (int i = 0; i < 3; ++i) {
        const std::size_t off =
            at + 12 + 12 * static_cast<std::size_t>(k) + 4 * static_cast<std::size_t>(i);
        const float x = load_f32(bytes.data() + off);
        if (!std::isfinite(x))
          throw Error(source + ": byte " + std::to_string(off) + ": triangle " + std::to_string(t) +
                      ", vertex " + std::to_string(k) + ": coordinate " + std::to_string(i) +
                      " is " + detail::format_number(x) + ", not a finite number");
        p[i] = x;
      }
      simplex[static_cast<std::size_t>(k)] = welder.add(p, mesh);
    }
    mesh.simplices.push_back(simplex);
  }
  return mesh;
}

Mesh<3> decode_ascii(std::span<const std::byte> bytes, const std::string& source) {
  io_detail::TextScanner in(bytes);
  Mesh<3> mesh;
  Welder welder(1024);
  const auto fail = [&](const std::string& what) -> void {
    throw Error(source + ": line " + std::to_string(in.line()) + ": ASCII STL: " + what);
  };
  const auto expect = [&](std::string_view keyword, const char* context) {
    const std::string_view t = in.next_token();
    if (t != keyword) {
      fail(std::string("expected \"") + std::string(keyword) + "\" " + context + ", got " +
           (t.empty() ? std::string("the end of the file") : io_detail::quote(t)));
    }
  };
  const auto number = [&](const char* what) {
    const std::string_view t = in.next_token();
    double x = 0;
    if (!io_detail::parse_finite(t, x))
      fail(std::string(what) + ": expected a finite number, got " +
           (t.empty() ? std::string("the end of the file") : io_detail::quote(t)));
    return x;
  };
  int solids = 0;
  for (;;) {
    std::string_view t = in.next_token();
    if (t.empty()) break;
    if (t != "solid") fail("expected \"solid\", got " + io_detail::quote(t));
    in.skip_line();  // the name, which may hold spaces
    ++solids;
    for (;;) {
      t = in.next_token();
      if (t == "endsolid") {
        in.skip_line();
        break;
      }
      if (t != "facet")
        fail("expected \"facet\" or \"endsolid\", got " +
             (t.empty() ? std::string("the end of the file") : io_detail::quote(t)));
      expect("normal", "after \"facet\"");
      // The normal is not used (the vertex order is the orientation); it must still be there.
      for (int i = 0; i < 3; ++i) {
        const std::string_view nt = in.next_token();
        if (nt.empty()) fail("facet normal: expected 3 numbers, got the end of the file");
      }
      expect("outer", "after the facet normal");
      expect("loop", "after \"outer\"");
      Mesh<3>::Simplex simplex{};
      for (int k = 0; k < 3; ++k) {
        expect("vertex", k == 0 ? "after \"outer loop\"" : "(a facet has 3 vertices)");
        Vec<3> p;
        p[0] = number("vertex x");
        p[1] = number("vertex y");
        p[2] = number("vertex z");
        simplex[static_cast<std::size_t>(k)] = welder.add(p, mesh);
      }
      expect("endloop", "after 3 vertices (only triangles are allowed)");
      expect("endfacet", "after \"endloop\"");
      if (static_cast<std::int64_t>(mesh.simplices.size()) >= kMaxMeshSimplices)
        fail("more than " + std::to_string(kMaxMeshSimplices) + " triangles");
      mesh.simplices.push_back(simplex);
    }
  }
  if (solids == 0) throw Error(source + ": ASCII STL: no \"solid\"");
  return mesh;
}

}  // namespace

namespace {

/// The binary STL file's bytes in order, in pieces handed to put(span): the 84-byte header, then
/// the 50-byte triangle records in batches, each filled in parallel into one reused buffer (no
/// per-triangle writes, no buffer the size of the file, no float copy of the vertices: a corner's
/// float is computed where it is stored). A coordinate beyond float32 throws first (naming the
/// first such vertex).
template <class Put>
void encode_stl_pieces(const Mesh<3>& mesh, const std::string& name, Put&& put) {
  io_detail::check_writable(mesh, name);
  constexpr std::size_t kGrain = std::size_t{1} << 14;
  std::atomic<std::size_t> first_bad{mesh.vertices.size()};  // a coordinate beyond float32
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertices.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v)
                        for (int i = 0; i < 3; ++i)
                          if (!std::isfinite(static_cast<float>(mesh.vertices[v][i]))) {
                            std::size_t seen = first_bad.load();
                            while (v < seen && !first_bad.compare_exchange_weak(seen, v)) {
                            }
                          }
                    });
  if (first_bad.load() < mesh.vertices.size()) {
    const std::size_t v = first_bad.load();
    for (int i = 0; i < 3; ++i) (void)io_detail::to_float(mesh.vertices[v][i], name, v);
  }
  std::array<std::byte, kHeaderBytes + 4> head{};
  std::string header = "binary STL written by cedar";  // never "solid…": readers would guess ASCII
  header.resize(kHeaderBytes, ' ');
  std::memcpy(head.data(), header.data(), kHeaderBytes);
  store_u32(head.data() + kHeaderBytes, static_cast<std::uint32_t>(mesh.simplices.size()));
  put(std::span<const std::byte>(head));
  constexpr std::size_t kBatch = std::size_t{1} << 16;  // triangles per piece (3.2 MiB)
  std::vector<std::byte> buffer(kBatch * kTriangleBytes);
  for (std::size_t first = 0; first < mesh.simplices.size(); first += kBatch) {
    const std::size_t last = std::min(mesh.simplices.size(), first + kBatch);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(first, last, kGrain),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t t = r.begin(); t != r.end(); ++t) {
            const auto& s = mesh.simplices[t];
            // The corners as stored (float32); the normal computed from them in double and
            // normalised.
            std::array<std::array<float, 3>, 3> f{};
            std::array<std::array<double, 3>, 3> c{};
            for (int k = 0; k < 3; ++k)
              for (int i = 0; i < 3; ++i)
                f[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] =
                    static_cast<float>(mesh.vertices[s[static_cast<std::size_t>(k)]][i]);
            for (int k = 0; k < 3; ++k)
              for (int i = 0; i < 3; ++i)
                c[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] =
                    f[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
            const double ax = c[1][0] - c[0][0], ay = c[1][1] - c[0][1], az = c[1][2] - c[0][2];
            const double bx = c[2][0] - c[0][0], by = c[2][1] - c[0][1], bz = c[2][2] - c[0][2];
            double nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
            const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
            if (len > 0 && std::isfinite(len)) {
              nx /= len;
              ny /= len;
              nz /= len;
            } else {
              nx = ny = nz = 0;
            }
            std::byte* at = buffer.data() + (t - first) * kTriangleBytes;
            for (const double x : {nx, ny, nz})
              at = store_u32(at, std::bit_cast<std::uint32_t>(static_cast<float>(x)));
            for (const auto& corner : f)
              for (const float x : corner) at = store_u32(at, std::bit_cast<std::uint32_t>(x));
            at[0] = at[1] = std::byte{0};
          }
        });
    put(std::span<const std::byte>(buffer.data(), (last - first) * kTriangleBytes));
  }
}

}  // namespace

std::vector<std::byte> encode_stl(const Mesh<3>& mesh, const std::string& name) {
  return io_detail::collect_pieces([&](const auto& put) { encode_stl_pieces(mesh, name, put); },
                                   kHeaderBytes + 4 + kTriangleBytes * mesh.simplices.size());
}

Mesh<3> decode_stl(std::span<const std::byte> bytes, const std::string& source_name) {
  // Binary iff the size is exactly what the count at byte 80 says: a binary header may well start
  // with "solid" (many exporters write that). The one exception, a text file starting with
  // "solid" whose size happens to match, is ASCII: its count bytes are then text, so T ≥ 0x20202020
  // which exceeds kMaxMeshSimplices anyway.
  if (bytes.size() >= kHeaderBytes + 4) {
    const std::uint32_t count = load_u32(bytes.data() + kHeaderBytes);
    const std::uint64_t expected = kHeaderBytes + 4 + std::uint64_t{count} * kTriangleBytes;
    if (expected == bytes.size() && !(starts_with_solid(bytes) && looks_like_text(bytes)))
      return decode_binary(bytes, count, source_name);
    if (starts_with_solid(bytes) && looks_like_text(bytes)) return decode_ascii(bytes, source_name);
    throw Error(
        source_name + ": byte 80: binary STL: " + std::to_string(count) +
        " triangles need 84 + 50·" + std::to_string(count) + " = " + std::to_string(expected) +
        " bytes, the file has " + std::to_string(bytes.size()) + " (and it is not an ASCII STL: " +
        (starts_with_solid(bytes) ? "it has non-text bytes" : "no \"solid\" at the start") + ")");
  }
  if (starts_with_solid(bytes) && looks_like_text(bytes)) return decode_ascii(bytes, source_name);
  throw Error(source_name + ": not an STL file: " + std::to_string(bytes.size()) +
              " bytes, shorter than a binary STL's 84-byte header, and no ASCII \"solid\"");
}

void write_stl(const std::string& path, const Mesh<3>& mesh) {
  // Streamed through the appending atomic writer (see write_ply).
  io_detail::AtomicFileWriter file(path);
  encode_stl_pieces(mesh, path, [&](std::span<const std::byte> piece) { file.append(piece); });
  file.commit();
}

Mesh<3> read_stl(const std::string& path) {
  return decode_stl(io_detail::read_whole_file(path), path);
}

}  // namespace cedar
