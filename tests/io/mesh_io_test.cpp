// SPEC §9 (interchange), §7 (meshes): the mesh files of include/cedar/io/mesh_io.hpp. Round trips
// for every writer/reader pair (binary formats exact at float precision, OBJ exact in double),
// colours and scalars through PLY, hand-written ASCII STL / ASCII and big-endian PLY / OBJ with
// negative indices and quads, the layout of binary STL checked against an independent
// computation, malformed files (truncated at every byte, counts that overflow or exceed the file,
// bad indices, NaN) rejected with messages naming the file and the place and without large
// allocations, random byte mutations that never crash (run under ASan in CI), well-formed SVG
// parsed by Python's XML parser, and atomic, extension-dispatched writes.

#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <new>
#include <optional>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "cedar/io/mesh_io.hpp"
#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "support/test_support.hpp"

// ---- allocation probe (as in native_test.cpp) ---------------------------------------------------
#include "support/allocation_probe.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::byte>;

Bytes to_bytes(const std::string& s) {
  Bytes b(s.size());
  if (!s.empty()) std::memcpy(b.data(), s.data(), s.size());  // data() may be null when empty
  return b;
}

std::string to_string(const Bytes& b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

/// The message of the cedar::Error `f` throws (fails the test when it throws nothing).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no cedar::Error thrown";
  return "";
}

template <int n>
void expect_equal(const Mesh<n>& a, const Mesh<n>& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.simplices.size(), b.simplices.size());
  for (std::size_t v = 0; v < a.vertices.size(); ++v)
    for (int i = 0; i < n; ++i)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a.vertices[v][i] + 0.0),
                std::bit_cast<std::uint64_t>(b.vertices[v][i] + 0.0))
          << "vertex " << v << " coordinate " << i << ": " << a.vertices[v][i] << " vs "
          << b.vertices[v][i];
  for (std::size_t s = 0; s < a.simplices.size(); ++s) ASSERT_EQ(a.simplices[s], b.simplices[s]);
  EXPECT_EQ(a.vertex_colours, b.vertex_colours);
  ASSERT_EQ(a.simplex_scalars.size(), b.simplex_scalars.size());
  for (std::size_t s = 0; s < a.simplex_scalars.size(); ++s)
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.simplex_scalars[s]),
              std::bit_cast<std::uint32_t>(b.simplex_scalars[s]));
}

/// A closed, outward-oriented octahedron scaled and moved by random float-exact amounts: the
/// vertices in the order their triangles first use them (as the STL reader's welding numbers
/// them), so that a round trip through STL gives back the same mesh.
Mesh<3> octahedron(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-100, 100);
  const double c[3] = {static_cast<float>(u(rng)), static_cast<float>(u(rng)),
                       static_cast<float>(u(rng))};
  const double r = static_cast<float>(1 + std::abs(u(rng)));
  Mesh<3> m;
  // +x, +y, +z, −x, −y, −z
  const int axis[6] = {0, 1, 2, 0, 1, 2};
  const double sign[6] = {1, 1, 1, -1, -1, -1};
  std::vector<Vec<3>> corners(6);
  for (int k = 0; k < 6; ++k) {
    Vec<3> p{{c[0], c[1], c[2]}};
    p[axis[k]] = static_cast<float>(c[axis[k]] + sign[k] * r);
    corners[static_cast<std::size_t>(k)] = p;
  }
  // Outward triangles: (a, b, c) with (b − a) × (c − a) pointing away from the centre.
  const std::vector<std::array<int, 3>> tris = {{0, 1, 2}, {1, 3, 2}, {3, 4, 2}, {4, 0, 2},
                                                {1, 0, 5}, {3, 1, 5}, {4, 3, 5}, {0, 4, 5}};
  std::vector<int> number(6, -1);
  for (const auto& t : tris) {
    Mesh<3>::Simplex s{};
    for (int k = 0; k < 3; ++k) {
      const int v = t[static_cast<std::size_t>(k)];
      if (number[static_cast<std::size_t>(v)] < 0) {
        number[static_cast<std::size_t>(v)] = static_cast<int>(m.vertices.size());
        m.vertices.push_back(corners[static_cast<std::size_t>(v)]);
      }
      s[static_cast<std::size_t>(k)] =
          static_cast<std::uint32_t>(number[static_cast<std::size_t>(v)]);
    }
    m.simplices.push_back(s);
  }
  return m;
}

/// A counterclockwise polygon of k float-exact points around a random centre (a closed 2-D mesh).
Mesh<2> polygon(std::mt19937_64& rng, int k) {
  std::uniform_real_distribution<double> u(-50, 50);
  const double cx = u(rng), cy = u(rng), r = 1 + std::abs(u(rng));
  Mesh<2> m;
  for (int i = 0; i < k; ++i) {
    const double a = 2 * M_PI * i / k;
    m.vertices.push_back(Vec<2>{
        {static_cast<float>(cx + r * std::cos(a)), static_cast<float>(cy + r * std::sin(a))}});
    m.simplices.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>((i + 1) % k)});
  }
  return m;
}

template <int n>
void add_attributes(Mesh<n>& m, std::mt19937_64& rng) {
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    m.vertex_colours.push_back({static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()),
                                static_cast<std::uint8_t>(rng())});
  std::normal_distribution<float> g(0, 1e3f);
  for (std::size_t s = 0; s < m.simplices.size(); ++s) m.simplex_scalars.push_back(g(rng));
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("cedar-mesh-io-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(path_), {}));
  }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

// ---- round trips --------------------------------------------------------------------------------

TEST(MeshRoundTrip, StlBinaryIsExactAtFloatPrecision) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Mesh<3> m = octahedron(rng);
    const Bytes bytes = encode_stl(m);
    ASSERT_EQ(bytes.size(), 84 + 50 * m.simplices.size());
    expect_equal(decode_stl(bytes, "t.stl"), m);
    EXPECT_EQ(encode_stl(m), bytes);  // deterministic
    const MeshReport r = check_mesh(decode_stl(bytes, "t.stl"));
    EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
  }
}

TEST(MeshRoundTrip, StlLayoutAndNormals) {
  auto rng = rng_for(2);
  const Mesh<3> m = octahedron(rng);
  const Bytes b = encode_stl(m);
  EXPECT_NE(to_string(b).substr(0, 5), "solid");  // readers must not guess ASCII
  std::uint32_t count = 0;
  std::memcpy(&count, b.data() + 80, 4);
  EXPECT_EQ(count, m.simplices.size());
  // Centre of the octahedron: the mean of its vertices. Each stored normal is a unit vector
  // pointing away from it, and the stored corners are the mesh's.
  double centre[3] = {0, 0, 0};
  for (const auto& v : m.vertices)
    for (int i = 0; i < 3; ++i) centre[i] += v[i] / 6;
  for (std::size_t t = 0; t < m.simplices.size(); ++t) {
    float f[12];
    std::memcpy(f, b.data() + 84 + 50 * t, sizeof f);
    const double len = std::sqrt(double{f[0]} * f[0] + double{f[1]} * f[1] + double{f[2]} * f[2]);
    EXPECT_NEAR(len, 1.0, 1e-6);
    double out = 0;
    for (int i = 0; i < 3; ++i) out += f[i] * (f[3 + i] - centre[i]);
    EXPECT_GT(out, 0) << "triangle " << t << " normal points inward";
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) EXPECT_EQ(f[3 + 3 * k + i], m.vertices[m.simplices[t][k]][i]);
    EXPECT_EQ(static_cast<int>(b[84 + 50 * t + 48]) | static_cast<int>(b[84 + 50 * t + 49]), 0);
  }
}

TEST(MeshRoundTrip, PlyThreeDWithColoursAndScalars) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(3);
  for (int trial = 0; trial < 10; ++trial) {
    Mesh<3> m = octahedron(rng);
    expect_equal(decode_ply<3>(encode_ply(m), "t.ply"), m);  // neither
    add_attributes(m, rng);
    expect_equal(decode_ply<3>(encode_ply(m), "t.ply"), m);  // both
    Mesh<3> only_scalars = m;
    only_scalars.vertex_colours.clear();
    expect_equal(decode_ply<3>(encode_ply(only_scalars), "t.ply"), only_scalars);
  }
}

TEST(MeshRoundTrip, PlyTwoDEdges) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(4);
  Mesh<2> m = polygon(rng, 17);
  expect_equal(decode_ply<2>(encode_ply(m), "t.ply"), m);
  add_attributes(m, rng);
  const Bytes b = encode_ply(m);
  expect_equal(decode_ply<2>(b, "t.ply"), m);
  EXPECT_NE(to_string(b).find("element edge 17\n"), std::string::npos);
  // The 2-D file is a 3-D point set with z = 0 and no faces: the 3-D reader gives no simplices.
  EXPECT_TRUE(decode_ply<3>(b, "t.ply").simplices.empty());
  // A 3-D file with z ≠ 0 is not a 2-D mesh.
  const std::string msg = error_of([&] { decode_ply<2>(encode_ply(octahedron(rng)), "o.ply"); });
  EXPECT_NE(msg.find("z = 0"), std::string::npos) << msg;
}

TEST(MeshRoundTrip, ObjIsExactInDouble) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(5);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  Mesh<3> m = octahedron(rng);
  for (auto& v : m.vertices)
    for (int i = 0; i < 3; ++i) v[i] += u(rng) * 1e-7;                   // doubles, not floats
  m.vertices.push_back(Vec<3>{{-0.0, 5e-324, 1.7976931348623157e308}});  // unused, extreme
  expect_equal(decode_obj<3>(encode_obj(m), "t.obj"), m);
  Mesh<2> p = polygon(rng, 9);
  p.vertices[3][0] = std::nextafter(p.vertices[3][0], 1e9);
  expect_equal(decode_obj<2>(encode_obj(p), "t.obj"), p);
}

// Issue 19: OBJ is formatted in runs of records in parallel and streamed to the file. A mesh of
// two rounds of runs (2¹⁸ records each), on 1 and 2 threads, gives the text of a plain serial
// loop written here (shortest round-trip decimals from std::to_chars, 1-based indices), in memory
// and in the file, and reads back exactly.
TEST(MeshRoundTrip, ObjStreamedInParallelIsTheSerialText) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  std::uniform_int_distribution<std::uint32_t> pick(0, 270000 - 1);
  Mesh<3> m;
  m.vertices.resize(270000);
  for (auto& v : m.vertices)
    for (int i = 0; i < 3; ++i) v[i] = u(rng);
  m.simplices.resize(280001);
  for (auto& t : m.simplices) t = {pick(rng), pick(rng), pick(rng)};
  std::string expected = "# written by cedar: 270000 vertices, 280001 triangles\n";
  char buf[64];
  for (const auto& v : m.vertices) {
    expected += 'v';
    for (int i = 0; i < 3; ++i) {
      const auto r = std::to_chars(buf, buf + sizeof buf, v[i]);
      expected += ' ';
      expected.append(buf, r.ptr);
    }
    expected += '\n';
  }
  for (const auto& t : m.simplices)
    expected += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
                std::to_string(t[2] + 1) + "\n";
  TempDir dir;
  for (const int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    tbb::task_arena arena(threads);
    arena.execute([&] {
      EXPECT_TRUE(to_string(encode_obj(m)) == expected);
      write_obj<3>(dir.file("big.obj"), m);
    });
    std::ifstream in(dir.file("big.obj"), std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(file == expected) << file.size() << " bytes, expected " << expected.size();
  }
  expect_equal(read_obj<3>(dir.file("big.obj")), m);
  EXPECT_EQ(dir.entries(), 1u);
}

TEST(MeshRoundTrip, FilesByExtension) {
  auto rng = rng_for(6);
  TempDir dir;
  Mesh<3> m = octahedron(rng);
  for (const char* name : {"a.stl", "a.PLY", "a.obj"}) {
    SCOPED_TRACE(name);
    write_mesh(dir.file(name), m);
    expect_equal(read_mesh<3>(dir.file(name)), m);
  }
  const Mesh<2> p = polygon(rng, 5);
  for (const char* name : {"b.ply", "b.obj"}) {
    write_mesh(dir.file(name), p);
    expect_equal(read_mesh<2>(dir.file(name)), p);
  }
  write_mesh(dir.file("b.svg"), p);
  EXPECT_EQ(dir.entries(), 6u);  // no temporary files left behind
}

// ---- readers on hand-written files --------------------------------------------------------------

// A tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1), outward: 4 vertices after welding.
const char* kAsciiTetrahedron =
    "solid a name with spaces\r\n"
    "  facet normal 0 0 -1\r\n    outer loop\r\n"
    "      vertex 0 0 0\r\n      vertex 0 1 0\r\n      vertex 1 0 0\r\n"
    "    endloop\r\n  endfacet\r\n"
    "facet normal 0 -1 0 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 0 1 endloop endfacet\n"
    "facet normal -1 0 0\n outer loop\n\tvertex 0 0 0\n\tvertex 0 0 1\n\tvertex 0 1 0\n"
    " endloop\n endfacet\n"
    "facet normal 1 1 1\n outer loop\n vertex 1e0 0 0\n vertex 0 +1 0\n vertex 0 0 1.0\n"
    " endloop\n endfacet\n"
    "endsolid a name with spaces\n";

TEST(MeshReaders, AsciiStlIsWelded) {
  const Mesh<3> m = decode_stl(to_bytes(kAsciiTetrahedron), "t.stl");
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.simplices.size(), 4u);
  const MeshReport r = check_mesh(m);
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
  EXPECT_NEAR(r.volume, 1.0 / 6, 1e-15);
  // The same through binary STL: identical mesh.
  expect_equal(decode_stl(encode_stl(m), "t.stl"), m);
}

TEST(MeshReaders, BinaryStlWhoseHeaderSaysSolid) {
  auto rng = rng_for(7);
  const Mesh<3> m = octahedron(rng);
  Bytes b = encode_stl(m);
  std::memcpy(b.data(), "solid octahedron", 16);
  expect_equal(decode_stl(b, "t.stl"), m);
}

TEST(MeshReaders, PlyAsciiAndBigEndianWithQuadsAndUnknownProperties) {
  // A unit cube as 6 quads (outward), with normals and an unknown element in between.
  const std::string head =
      "ply\nformat ascii 1.0\ncomment a cube\nelement vertex 8\n"
      "property float x\nproperty float y\nproperty float z\nproperty float nx\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element material 2\nproperty list uchar float weights\nproperty int id\n"
      "element face 6\nproperty list uchar int vertex_indices\nproperty double quality\n"
      "end_header\n";
  std::string body;
  for (int v = 0; v < 8; ++v)
    body += std::to_string(v & 1) + " " + std::to_string((v >> 1) & 1) + " " +
            std::to_string((v >> 2) & 1) + " 0.5 " + std::to_string(10 * v) + " 1 255\n";
  body += "3 1 2 3 7\n0 8\n";
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    body += "4";
    for (int k = 0; k < 4; ++k) body += " " + std::to_string(quads[f][k]);
    body += " " + std::to_string(f) + ".5\n";
  }
  const Mesh<3> m = decode_ply<3>(to_bytes(head + body), "cube.ply");
  ASSERT_EQ(m.vertices.size(), 8u);
  ASSERT_EQ(m.simplices.size(), 12u);
  const MeshReport r = check_mesh(m);
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
  EXPECT_NEAR(r.volume, 1.0, 1e-15);
  EXPECT_EQ(m.vertex_colours[3], (std::array<std::uint8_t, 3>{30, 1, 255}));
  EXPECT_EQ(m.simplex_scalars[0], 0.5f);
  EXPECT_EQ(m.simplex_scalars[11], 5.5f);
  // The same cube in binary big-endian: the same mesh.
  std::string bin = head;
  bin.replace(bin.find("ascii"), 5, "binary_big_endian");
  const auto be32 = [&](std::uint32_t x) {
    for (int i = 3; i >= 0; --i) bin += static_cast<char>((x >> (8 * i)) & 0xFF);
  };
  const auto be64 = [&](std::uint64_t x) {
    for (int i = 7; i >= 0; --i) bin += static_cast<char>((x >> (8 * i)) & 0xFF);
  };
  for (int v = 0; v < 8; ++v) {
    for (int i = 0; i < 3; ++i)
      be32(std::bit_cast<std::uint32_t>(static_cast<float>((v >> i) & 1)));
    be32(std::bit_cast<std::uint32_t>(0.5f));
    bin += static_cast<char>(10 * v);
    bin += static_cast<char>(1);
    bin += static_cast<char>(255);
  }
  for (int k = 0; k < 2; ++k) {
    bin += static_cast<char>(k == 0 ? 3 : 0);
    for (int j = 0; j < (k == 0 ? 3 : 0); ++j) be32(std::bit_cast<std::uint32_t>(1.0f));
    be32(static_cast<std::uint32_t>(k));
  }
  for (int f = 0; f < 6; ++f) {
    bin += static_cast<char>(4);
    for (int k = 0; k < 4; ++k) be32(static_cast<std::uint32_t>(quads[f][k]));
    be64(std::bit_cast<std::uint64_t>(f + 0.5));
  }
  expect_equal(decode_ply<3>(to_bytes(bin), "cube.ply"), m);
}

TEST(MeshReaders, ObjNegativeIndicesQuadsAndSlashes) {
  // The unit cube again: quads with every index form, negative (relative) indices and a forward
  // reference, comments, texture and normal statements and groups ignored.
  const std::string obj =
      "# cube\nmtllib cube.mtl\no cube\n"
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
      "vt 0 0\nvn 0 0 -1\ng bottom\nusemtl red\ns off\n"
      "f -4/1/1 -2/1/1 -1/1/1 -3/1/1\n"  // 1 3 4 2
      "f 1//1 2//1 6//1 5//1\n"          // forward: vertices 5, 6 come later
      "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1 1\n"
      "f 5/1 6/1 8/1 7/1\n"
      "f 3 7 8 4\nf -8 -4 -2 -6\nf 2 4 8 6 # the last face\n"
      "l 1 2\np 1\n";
  const Mesh<3> m = decode_obj<3>(to_bytes(obj), "cube.obj");
  ASSERT_EQ(m.vertices.size(), 8u);
  ASSERT_EQ(m.simplices.size(), 12u);
  EXPECT_EQ(m.simplices[0], (Mesh<3>::Simplex{0, 2, 3}));
  EXPECT_EQ(m.simplices[1], (Mesh<3>::Simplex{0, 3, 1}));
  EXPECT_EQ(m.simplices[2], (Mesh<3>::Simplex{0, 1, 5}));
  const MeshReport r = check_mesh(m);
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
  EXPECT_NEAR(r.volume, 1.0, 1e-15);
  // 2-D: a polyline of 4 points closes a square with 4 segments.
  const Mesh<2> s =
      decode_obj<2>(to_bytes("v 0 0 0\nv 1 0\nv 1 1 0\nv 0 1 0\nl 1 2 3 -1 1\n"), "sq.obj");
  ASSERT_EQ(s.simplices.size(), 4u);
  EXPECT_EQ(s.simplices[3], (Mesh<2>::Simplex{3, 0}));
  EXPECT_NEAR(check_mesh(s).volume, 1.0, 1e-15);
}

// ---- malformed inputs ---------------------------------------------------------------------------

/// `decode` on every prefix of `file` shorter than `up_to`: each must throw cedar::Error (or, when
/// `may_parse`, may succeed: a text prefix can be a valid file) — never crash.
template <class F>
void every_prefix(const Bytes& file, std::size_t up_to, bool may_parse, F&& decode) {
  for (std::size_t len = 0; len < std::min(up_to, file.size()); ++len) {
    const Bytes prefix(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(len));
    bool threw = false;
    try {
      decode(prefix);
    } catch (const Error& e) {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("bad.file"), std::string::npos) << e.what();
    }
    if (!may_parse) {
      EXPECT_TRUE(threw) << "prefix of " << len << " bytes accepted";
    }
  }
}

TEST(MeshMalformed, TruncatedAtEveryByte) {
  auto rng = rng_for(8);
  Mesh<3> m = octahedron(rng);
  every_prefix(encode_stl(m), 10000, false, [](const Bytes& b) { decode_stl(b, "bad.file"); });
  add_attributes(m, rng);
  every_prefix(encode_ply(m), 10000, false, [](const Bytes& b) { decode_ply<3>(b, "bad.file"); });
  Mesh<2> p = polygon(rng, 6);
  add_attributes(p, rng);
  every_prefix(encode_ply(p), 10000, false, [](const Bytes& b) { decode_ply<2>(b, "bad.file"); });
  // Text formats: a prefix may be a valid file (a shorter number), but never crashes.
  every_prefix(encode_obj(m), 10000, true, [](const Bytes& b) { decode_obj<3>(b, "bad.file"); });
  every_prefix(to_bytes(kAsciiTetrahedron), 10000, true,
               [](const Bytes& b) { decode_stl(b, "bad.file"); });
  // ... but an ASCII STL cut before its endsolid is rejected.
  const std::string t = kAsciiTetrahedron;
  for (std::size_t len = 0; len < t.rfind("endsolid"); ++len)
    EXPECT_THROW(decode_stl(to_bytes(t.substr(0, len)), "bad.file"), Error) << len;
}

TEST(MeshMalformed, StlCountsAndCoordinates) {
  auto rng = rng_for(9);
  const Bytes good = encode_stl(octahedron(rng));
  Bytes b = good;
  b[80] = b[81] = b[82] = b[83] = std::byte{0xFF};  // 2³² − 1 triangles in a 484-byte file
  std::string msg = error_of([&] { decode_stl(b, "big.stl"); });
  EXPECT_NE(msg.find("big.stl: byte 80: binary STL: 4294967295 triangles"), std::string::npos)
      << msg;
  b = good;
  b.push_back(std::byte{0});  // one byte too many
  msg = error_of([&] { decode_stl(b, "long.stl"); });
  EXPECT_NE(msg.find("the file has 485"), std::string::npos) << msg;
  b = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(b.data() + 84 + 50 * 3 + 12 + 4, &nan, 4);  // triangle 3, vertex 0, y
  msg = error_of([&] { decode_stl(b, "nan.stl"); });
  EXPECT_NE(msg.find("nan.stl: byte 250: triangle 3, vertex 0: coordinate 1 is nan"),
            std::string::npos)
      << msg;
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(b.data() + 84 + 50 * 3 + 12 + 4, &inf, 4);
  EXPECT_THROW(decode_stl(b, "inf.stl"), Error);
  // ASCII: NaN, a quad, a missing keyword, and text that is not STL at all.
  std::string t = kAsciiTetrahedron;
  for (const auto& [from, to, expected] : std::vector<std::array<std::string, 3>>{
           {"vertex 0 1 0\r\n", "vertex 0 nan 0\r\n", "line 5: ASCII STL: vertex y"},
           {"vertex 1 0 0\r\n", "vertex 1 0 0\r\n vertex 1 1 1\r\n",
            "line 7: ASCII STL: expected \"endloop\""},
           {"outer loop\r\n", "outer\r\n",
            "line 4: ASCII STL: expected \"loop\" after \"outer\", got \"vertex\""},
           {"vertex 0 0 0\r\n", "vertex 0 0\r\n", "line 5: ASCII STL: vertex z"},
           {"solid", "solix", "not an ASCII STL: no \"solid\" at the start"}}) {
    std::string bad = t;
    bad.replace(bad.find(from), from.size(), to);
    msg = error_of([&] { decode_stl(to_bytes(bad), "a.stl"); });
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
  }
  msg = error_of([&] { decode_stl(to_bytes("solid x\nendsolid x\nsolid"), "a.stl"); });
  EXPECT_NE(msg.find("expected \"facet\" or \"endsolid\", got the end"), std::string::npos) << msg;
  // Writers refuse what readers would reject.
  Mesh<3> m = octahedron(rng);
  m.vertices[2][1] = std::nan("");
  EXPECT_THROW(encode_stl(m), Error);
  m.vertices[2][1] = 1e300;  // not a float
  msg = error_of([&] { encode_stl(m, "w.stl"); });
  EXPECT_NE(msg.find("w.stl: vertex 2: coordinate 1e+300 does not fit a float32"),
            std::string::npos)
      << msg;
  m = octahedron(rng);
  m.simplices[4][1] = 6;
  msg = error_of([&] { encode_stl(m, "w.stl"); });
  EXPECT_NE(msg.find("w.stl: simplex 4: vertex index 6 out of range"), std::string::npos) << msg;
}

TEST(MeshMalformed, PlyHeadersCountsAndIndices) {
  const std::string vertex3 =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string bin = "ply\nformat binary_little_endian 1.0\n";
  std::string body;  // 3 vertices, one face
  const auto le32 = [&](std::uint32_t x) {
    for (int i = 0; i < 4; ++i) body += static_cast<char>((x >> (8 * i)) & 0xFF);
  };
  for (int v = 0; v < 3; ++v)
    for (int i = 0; i < 3; ++i) le32(std::bit_cast<std::uint32_t>(v == i ? 1.0f : 0.0f));
  body += '\3';
  for (std::uint32_t k = 0; k < 3; ++k) le32(k);
  const std::string good = bin + vertex3 + face + "end_header\n" + body;
  EXPECT_EQ(decode_ply<3>(to_bytes(good), "ok.ply").simplices.size(), 1u);
  struct Case {
    std::string file, expected;
  };
  const std::vector<Case> cases = {
      {"plx\n", "bad.ply: line 1: not a PLY file"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "line 2: PLY header: format: unknown"},
      {"ply\nformat ascii 2.0\nend_header\n", "unsupported version \"2.0\""},
      {"ply\nelement vertex 1\n", "line 2: PLY header: expected the format line"},
      {bin + "element vertex 18446744073709551616\n", "line 3: PLY header: element vertex: count"},
      {bin + "element vertex -1\n", "element vertex: count \"-1\" is not an integer"},
      {bin + "element vertex 9223372036854775807\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n",
       "line 3: PLY header: element vertex: count 9223372036854775807 needs at least 2^64 bytes, "
       "the file has 0 after the header"},
      {bin +
           "element vertex 1000\nproperty float x\nproperty float y\nproperty float z\n"
           "end_header\n" +
           body,
       "element vertex: count 1000 needs at least 12000 bytes, the file has 49"},
      {bin + "element vertex 3\nproperty int128 x\n",
       "line 4: PLY header: element vertex: unknown property type \"int128\""},
      {bin + "element vertex 3\nproperty list float int x\n",
       "a list count must have an integer type"},
      {bin + "property float x\n", "property before any element"},
      {bin + vertex3 + "property float x\n", "property x declared twice"},
      {bin + vertex3 + vertex3, "element vertex declared twice"},
      {bin + vertex3 + "bogus\n", "unknown header line \"bogus\""},
      {bin + vertex3, "no end_header line"},
      {bin + "element face 0\nproperty list uchar int vertex_indices\nend_header\n",
       "no element vertex"},
      {bin + "element vertex 3\nproperty float x\nproperty float y\nend_header\n" +
           body.substr(0, 24),
       "element vertex: no property z"},
      {bin +
           "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
           "property uchar red\nend_header\n" +
           std::string(64, '\0'),
       "has some of red, green, blue but not all three"},
      {bin + vertex3 + "element face 1\nproperty list uchar float vertex_indices\nend_header\n" +
           body,
       "must be a list of an integer type"},
      {bin + vertex3 + "element face 1\nproperty uchar n\nend_header\n" + body,
       "no property vertex_indices"},
      {bin + vertex3 + face + "end_header\n" + body + "x",
       "bad.ply: byte " + std::to_string(good.size()) + ": 1 bytes after the last element"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of([&] { decode_ply<3>(to_bytes(c.file), "bad.ply"); });
    EXPECT_NE(msg.find(c.expected), std::string::npos)
        << "expected: " << c.expected << "\ngot: " << msg;
  }
  // Bad indices and counts in the body (byte offsets: the header is `h` bytes).
  const std::string h = bin + vertex3 + face + "end_header\n";
  const std::size_t at_list = h.size() + 36;
  std::string bad = good;
  bad[at_list + 1 + 4] = '\3';  // index 3 of 3 vertices
  std::string msg = error_of([&] { decode_ply<3>(to_bytes(bad), "bad.ply"); });
  EXPECT_NE(msg.find("bad.ply: byte " + std::to_string(at_list + 5) +
                     ": element face[0].vertex_indices: vertex index 3 out of range (3 vertices)"),
            std::string::npos)
      << msg;
  bad = good;
  bad[at_list + 1 + 4 + 3] = '\x80';  // index −2147483648 + 1
  EXPECT_THROW(decode_ply<3>(to_bytes(bad), "bad.ply"), Error);
  bad = good;
  bad[at_list] = '\2';  // a face of 2 vertices
  msg = error_of([&] { decode_ply<3>(to_bytes(bad), "bad.ply"); });
  EXPECT_NE(msg.find("a face needs at least 3 vertices, got 2"), std::string::npos) << msg;
  bad = good;
  bad[at_list] = '\xFF';  // 255 indices in a file that has 3
  msg = error_of([&] { decode_ply<3>(to_bytes(bad), "bad.ply"); });
  EXPECT_NE(msg.find("the file ends"), std::string::npos) << msg;
  bad = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bad.data() + h.size() + 16, &nan, 4);  // vertex 1, y
  msg = error_of([&] { decode_ply<3>(to_bytes(bad), "bad.ply"); });
  EXPECT_NE(msg.find("bad.ply: byte " + std::to_string(h.size() + 16) +
                     ": element vertex[1].y: nan is not a finite number"),
            std::string::npos)
      << msg;
  // ASCII: NaN, a non-integer index, a value out of its type's range, a short body.
  const std::string a = "ply\nformat ascii 1.0\n" + vertex3 + face + "end_header\n";
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {"0 0 0\n1 nan 0\n0 0 1\n3 0 1 2\n",
            "line 11: element vertex[1].y: \"nan\" is not a finite number"},
           {"0 0 0\n1 0 0\n0 0 1\n3 0 1.5 2\n",
            "line 13: element face[0].vertex_indices: \"1.5\" is not a int"},
           {"0 0 0\n1 0 0\n0 0 1\n256 0 1 2\n", "\"256\" is not a uchar (0..255)"},
           {"0 0 0\n1 0 0\n0 0 1\n3 0 1 -1\n", "vertex index -1 out of range"},
           {"0 0 0\n1 0 0\n0 0 1\n3 0 1 2 7\n", "text after the last element: \"7\""},
           {"0 0 0\n1 0 0\n0 0 1\n3 0 1\n", "element face[0].vertex_indices: the file ends"}}) {
    msg = error_of([&] { decode_ply<3>(to_bytes(a + text), "a.ply"); });
    EXPECT_NE(msg.find(expected), std::string::npos)
        << "expected: " << expected << "\ngot: " << msg;
  }
  // Writers refuse inconsistent attributes.
  auto rng = rng_for(10);
  Mesh<3> m = octahedron(rng);
  m.vertex_colours.resize(2);
  msg = error_of([&] { encode_ply(m, "w.ply"); });
  EXPECT_NE(msg.find("w.ply: 2 vertex colours for 6 vertices"), std::string::npos) << msg;
  m.vertex_colours.clear();
  m.simplex_scalars.resize(9);
  msg = error_of([&] { encode_ply(m, "w.ply"); });
  EXPECT_NE(msg.find("w.ply: 9 simplex scalars for 8 simplices"), std::string::npos) << msg;
}

TEST(MeshMalformed, ObjStatementsAndIndices) {
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {v + "f 1 2 4\n", "bad.obj: line 4: vertex index 4 out of range (3 vertices)"},
           {v + "f 1 2 0\n", "line 4: f: \"0\" is not a vertex reference"},
           {v + "f 1 2 -4\n",
            "line 4: f: relative vertex index -4 before the first vertex (3 so far)"},
           {"f -1 -2 -3\n" + v,
            "line 1: f: relative vertex index -1 before the first vertex (0 so far)"},
           {v + "f 1 2\n", "line 4: f: a face needs at least 3 vertices, got 2"},
           {v + "f 1 2 x/1\n", "\"x/1\" is not a vertex reference"},
           {v + "f 1 2 99999999999999999999\n", "is not a vertex reference"},
           {v + "f 1 2 999999999999\n", "exceeds the limit"},
           {"v 0 0\n", "line 1: v: expected \"v x y z\", got 2 numbers"},
           {"v 0 nan 0\n", "line 1: v: coordinate y: \"nan\" is not a finite number"},
           {"v 0 0 inf\n", "coordinate z: \"inf\" is not a finite number"},
           {"v 0 0 1e999\n", "\"1e999\" is not a finite number"},
           {"v 0 0 0\r\nwhat 1 2\r\n", "line 2: unknown statement \"what\""}}) {
    const std::string msg = error_of([&] { decode_obj<3>(to_bytes(text), "bad.obj"); });
    EXPECT_NE(msg.find(expected), std::string::npos)
        << "expected: " << expected << "\ngot: " << msg;
  }
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {v + "f 1 2 3\n", "line 4: f: a face in a 2-D mesh"},
           {"v 0 0 1\n", "line 1: v: a 2-D mesh needs z = 0, got 1"},
           {v + "l 1\n", "line 4: l: a line needs at least 2 vertices, got 1"},
           {v + "l 1 5\n", "vertex index 5 out of range"}}) {
    const std::string msg = error_of([&] { decode_obj<2>(to_bytes(text), "bad.obj"); });
    EXPECT_NE(msg.find(expected), std::string::npos)
        << "expected: " << expected << "\ngot: " << msg;
  }
}

TEST(MeshMalformed, HugeClaimsInATinyFileAllocateLittle) {
  const std::string header = "ply\nformat binary_little_endian 1.0\nelement vertex ";
  const std::string props = "\nproperty uchar x\nproperty uchar y\nproperty uchar z\n";
  for (const std::string count : {"100000", "134217728", "4294967296"}) {
    const Bytes b = to_bytes(header + count + props + "end_header\n" + std::string(30000, 'a'));
    const std::size_t largest =
        largest_allocation([&] { EXPECT_THROW(decode_ply<3>(b, "huge.ply"), Error); });
    EXPECT_LT(largest, std::size_t{1} << 20) << count;
  }
  Bytes stl(84 + 50, std::byte{0});
  stl[80] = stl[81] = stl[82] = std::byte{0xFF};
  const std::size_t largest =
      largest_allocation([&] { EXPECT_THROW(decode_stl(stl, "h.stl"), Error); });
  EXPECT_LT(largest, std::size_t{1} << 16);
}

/// Every simplex names vertices the mesh has.
template <int n>
bool indices_in_range(const Mesh<n>& mesh) {
  for (const auto& s : mesh.simplices)
    for (const std::uint32_t v : s)
      if (v >= mesh.vertices.size()) return false;
  return true;
}

/// Writes the mesh as PLY and OBJ: each either succeeds or refuses a coordinate (cedar::Error);
/// any other refusal — an index out of range above all — is a failure.
template <int n>
void expect_writable(const Mesh<n>& mesh) {
  for (int format = 0; format < 2; ++format) {
    try {
      if (format == 0) (void)encode_ply(mesh);
      if (format == 1) (void)encode_obj(mesh);
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("does not fit"), std::string::npos) << what;
    }
  }
}

/// Random byte mutations of valid files: every outcome is a mesh or a cedar::Error; a mesh that
/// is read has its indices in range (so that check_mesh and the writers accept it).
TEST(MeshMalformed, RandomMutationsNeverCrash) {
  SCOPED_TRACE(seed_note());
  auto rng = rng_for(11);
  Mesh<3> m = octahedron(rng);
  add_attributes(m, rng);
  Mesh<2> p = polygon(rng, 5);
  const std::vector<std::pair<Bytes, int>> files = {
      {encode_stl(m), 0}, {to_bytes(kAsciiTetrahedron), 0},
      {encode_ply(m), 1}, {encode_obj(m), 2},
      {encode_ply(p), 3}, {encode_obj(p), 4}};
  const std::size_t trials = cases(400, 20000);
  std::size_t accepted = 0;
  for (const auto& [file, kind] : files) {
    for (std::size_t t = 0; t < trials; ++t) {
      Bytes b = file;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = rng() % b.size();
        switch (rng() % 3) {
          case 0:
            b[at] = static_cast<std::byte>(rng());
            break;
          case 1:
            b.erase(b.begin() + static_cast<std::ptrdiff_t>(at));
            break;
          default:
            b.insert(b.begin() + static_cast<std::ptrdiff_t>(at),
                     static_cast<std::byte>("0123456789 -\n/e."[rng() % 16]));
        }
        if (b.empty()) break;
      }
      // Decoding may refuse the file (cedar::Error); a mesh it accepts is checked here, outside
      // the try, by a loop of its own: the writers' own index check must not be what catches it
      // (issue 18). The writers may still refuse a coordinate beyond float32 (OBJ reads doubles),
      // never an index.
      std::optional<Mesh<3>> r3;
      std::optional<Mesh<2>> r2;
      try {
        if (kind == 0) r3 = decode_stl(b, "mut");
        if (kind == 1) r3 = decode_ply<3>(b, "mut");
        if (kind == 2) r3 = decode_obj<3>(b, "mut");
        if (kind == 3) r2 = decode_ply<2>(b, "mut");
        if (kind == 4) r2 = decode_obj<2>(b, "mut");
      } catch (const Error&) {
      }
      if (r3) {
        EXPECT_TRUE(indices_in_range(*r3)) << "file kind " << kind << ", trial " << t;
        expect_writable(*r3);
        ++accepted;
      }
      if (r2) {
        EXPECT_TRUE(indices_in_range(*r2)) << "file kind " << kind << ", trial " << t;
        expect_writable(*r2);
        ++accepted;
      }
    }
  }
  RecordProperty("accepted", static_cast<int>(accepted));
}

// ---- SVG ----------------------------------------------------------------------------------------

/// Parses the SVG with Python's XML parser (an independent well-formedness check) and prints, per
/// contour path, the number of points and whether it is closed; "" when Python is missing.
std::string parse_svg_with_python(const std::string& path) {
  if (::access("/usr/bin/python3", X_OK) != 0) return "";
  const std::string out = path + ".txt";
  const std::string cmd =
      "/usr/bin/python3 -c \"import sys, re, xml.dom.minidom as m\n"
      "d = m.parse(sys.argv[1])\n"
      "assert d.documentElement.tagName == 'svg'\n"
      "for p in d.getElementsByTagName('path'):\n"
      "    if p.getAttribute('class') == 'contour':\n"
      "        s = p.getAttribute('d')\n"
      "        print(len(re.findall('[ML]', s)), 'Z' if s.endswith('Z') else 'open')\n"
      "\" '" +
      path + "' > '" + out + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(out);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (rc != 0) ADD_FAILURE() << "python could not parse " << path << ":\n" << text;
  return text;
}

TEST(MeshSvg, WellFormedWithTheExpectedPaths) {
  auto rng = rng_for(12);
  TempDir dir;
  // Two loops (17 and 4 points, the second given in scrambled segment order) and an open chain of
  // 3 segments (4 points).
  Mesh<2> m = polygon(rng, 17);
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (const auto& v : {Vec<2>{{0, 0}}, Vec<2>{{1, 0}}, Vec<2>{{1, 1}}, Vec<2>{{0, 1}}})
    m.vertices.push_back(v);
  for (const auto& s : std::vector<Mesh<2>::Simplex>{
           {base + 2, base + 3}, {base + 0, base + 1}, {base + 3, base + 0}, {base + 1, base + 2}})
    m.simplices.push_back(s);
  const auto open = static_cast<std::uint32_t>(m.vertices.size());
  for (int i = 0; i < 4; ++i) m.vertices.push_back(Vec<2>{{5.0 + i, -3.0 + i * i}});
  for (std::uint32_t i = 0; i < 3; ++i) m.simplices.push_back({open + 2 - i, open + 3 - i});
  write_svg(dir.file("m.svg"), m);
  const std::string parsed = parse_svg_with_python(dir.file("m.svg"));
  if (parsed.empty()) GTEST_SKIP() << "/usr/bin/python3 not available";
  EXPECT_EQ(parsed, "4 open\n17 Z\n4 Z\n");
  // y axis up: the point with the largest y is drawn nearest the top.
  const std::string svg = to_string(encode_svg(m));
  EXPECT_NE(svg.find("<path class=\"contour\" d=\"M"), std::string::npos);
  // Over a BIR's grid, with the cells filled.
  Bir<2> bir;
  bir.frame = Frame<2>::make(0.5, Vec<2>{{-1, -2}}, Index<2>{{8, 6}});
  bir.grid = Grid<2>(bir.frame.size, 1, 0);
  bir.grid.set(Index<2>{{2, 3}}, 1);
  bir.grid.set(Index<2>{{3, 3}}, 1);
  SvgOptions o;
  o.bir = &bir;
  write_svg(dir.file("g.svg"), m, o);
  EXPECT_EQ(parse_svg_with_python(dir.file("g.svg")), "4 open\n17 Z\n4 Z\n");
  const std::string g = to_string(encode_svg(m, o));
  EXPECT_EQ(std::count(g.begin(), g.end(), '\n') > 0, true);
  std::size_t rects = 0;
  for (std::size_t at = g.find("fill=\"#aaaaaa\""); at != std::string::npos;
       at = g.find("fill=\"#aaaaaa\"", at + 1))
    ++rects;
  EXPECT_EQ(rects, 2u);
  // 9 vertical and 7 horizontal grid lines.
  const std::size_t grid = g.find("id=\"grid\"");
  ASSERT_NE(grid, std::string::npos);
  const std::string d = g.substr(grid, g.find("\"/>", grid) - grid);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'V'), 9);
  EXPECT_EQ(std::count(d.begin(), d.end(), 'H'), 7);
}

TEST(MeshSvg, YAxisPointsUp) {
  Mesh<2> m;
  m.vertices = {Vec<2>{{0, 0}}, Vec<2>{{0, 10}}};
  m.simplices = {{0, 1}};
  SvgOptions o;
  o.scale = 1;
  const std::string svg = to_string(encode_svg(m, o));
  // Margin 10: (0, 0) is at the bottom (y = 20), (0, 10) at the top (y = 10).
  EXPECT_NE(svg.find("d=\"M10.000 20.000L10.000 10.000\""), std::string::npos) << svg;
}

// ---- files --------------------------------------------------------------------------------------

TEST(MeshFiles, BadExtensionsWriteNothing) {
  auto rng = rng_for(13);
  TempDir dir;
  const Mesh<3> m = octahedron(rng);
  const Mesh<2> p = polygon(rng, 4);
  for (const char* name : {"a.xyz", "a", "a.stl.txt", "dir.ply/a"}) {
    const std::string msg = error_of([&] { write_mesh(dir.file(name), m); });
    EXPECT_NE(msg.find(dir.file(name)), std::string::npos) << msg;
  }
  std::string msg = error_of([&] { write_mesh(dir.file("a.xyz"), m); });
  EXPECT_NE(msg.find("unknown mesh file extension \".xyz\" (use .stl, .ply, .obj or .svg)"),
            std::string::npos)
      << msg;
  msg = error_of([&] { write_mesh(dir.file("a.svg"), m); });
  EXPECT_NE(msg.find("SVG draws 2-D meshes"), std::string::npos) << msg;
  msg = error_of([&] { write_mesh(dir.file("a.stl"), p); });
  EXPECT_NE(msg.find("STL holds triangles"), std::string::npos) << msg;
  Mesh<3> bad = m;
  bad.vertices[0][0] = std::nan("");
  EXPECT_THROW(write_mesh(dir.file("bad.stl"), bad), Error);
  EXPECT_EQ(dir.entries(), 0u);
  // An existing file is replaced whole, or kept when the new mesh is refused.
  write_mesh(dir.file("k.obj"), m);
  EXPECT_THROW(write_mesh(dir.file("k.obj"), bad), Error);
  expect_equal(read_mesh<3>(dir.file("k.obj")), m);
  EXPECT_EQ(dir.entries(), 1u);
  msg = error_of([&] { read_mesh<3>(dir.file("missing.stl")); });
  EXPECT_NE(msg.find("missing.stl: cannot open"), std::string::npos) << msg;
  msg = error_of([&] { read_mesh<2>(dir.file("k.stl")); });
  EXPECT_NE(msg.find("unknown mesh file extension \".stl\" (use .ply or .obj)"), std::string::npos)
      << msg;
}

}  // namespace
}  // namespace cedar::test

namespace cedar::test {
namespace {

// The fuzz seeds (fuzz/corpus/{stl,ply,obj}) are valid, closed, oriented meshes: the fuzzers
// start from files that reach the end of the readers.
TEST(MeshCorpus, SeedFilesAreValid) {
  int files = 0;
  for (const char* format : {"stl", "ply", "obj"}) {
    const fs::path dir = fs::path(CEDAR_SOURCE_DIR) / "fuzz" / "corpus" / format;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string path = entry.path().string();
      SCOPED_TRACE(path);
      ++files;
      const bool two_d = path.find("square") != std::string::npos;
      const MeshReport r = two_d ? check_mesh(read_mesh<2>(path)) : check_mesh(read_mesh<3>(path));
      EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
      EXPECT_GT(r.simplices, 0);
    }
  }
  EXPECT_GE(files, 9);
}

}  // namespace
}  // namespace cedar::test
