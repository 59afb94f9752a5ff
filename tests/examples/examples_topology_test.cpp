// Examples that say what they are (docs/scene.md "expect"): every scene of examples/ and
// tests/data/ states its topology — components, cavities (2-D: holes), genus — and this test
// meshes each one (SPEC §4 to_cdr, SPEC §7 marching simplices) and counts the same things on the
// mesh with its own code: the pieces of the boundary (union–find over shared vertices), the sign
// of each piece's enclosed volume (> 0: the outer boundary of a component, < 0: a cavity's
// boundary, by mesh.hpp's outward orientation) and each piece's Euler characteristic V − E + F
// (a closed orientable surface of genus g has 2 − 2g). The statement is the oracle; the bite test
// shows a wrong statement fails.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/scene.hpp"

namespace cedar {
namespace {

namespace fs = std::filesystem;

/// What the mesh shows, counted the way SceneExpect states it.
struct Counted {
  int components = 0, cavities = 0, genus = 0;
  std::vector<std::string> problems;  ///< a piece that is not a closed surface (loop), etc.
};

class UnionFind {
 public:
  explicit UnionFind(std::size_t size) : parent_(size) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(std::size_t a, std::size_t b) { parent_[find(a)] = find(b); }

 private:
  std::vector<std::size_t> parent_;
};

template <int n>
double signed_volume(const Mesh<n>& mesh, const typename Mesh<n>::Simplex& s) {
  const Vec<n>& a = mesh.vertices[s[0]];
  const Vec<n>& b = mesh.vertices[s[1]];
  if constexpr (n == 2) {
    return 0.5 * (a[0] * b[1] - a[1] * b[0]);
  } else {
    const Vec<n>& c = mesh.vertices[s[2]];
    return (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
            a[2] * (b[0] * c[1] - b[1] * c[0])) /
           6.0;
  }
}

template <int n>
Counted count_topology(const Mesh<n>& mesh) {
  UnionFind pieces(mesh.vertices.size());
  for (const auto& s : mesh.simplices)
    for (int k = 1; k < n; ++k) pieces.unite(s[0], s[static_cast<std::size_t>(k)]);
  struct Piece {
    std::set<std::uint32_t> vertices;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;  // 3-D: edge → faces using it
    std::int64_t simplices = 0;
    double volume = 0;
  };
  std::map<std::size_t, Piece> by_root;
  for (const auto& s : mesh.simplices) {
    Piece& p = by_root[pieces.find(s[0])];
    ++p.simplices;
    p.volume += signed_volume<n>(mesh, s);
    for (int k = 0; k < n; ++k) p.vertices.insert(s[static_cast<std::size_t>(k)]);
    if constexpr (n == 3) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = s[static_cast<std::size_t>(k)],
                            b = s[static_cast<std::size_t>((k + 1) % 3)];
        ++p.edges[{std::min(a, b), std::max(a, b)}];
      }
    }
  }
  Counted c;
  for (const auto& [root, p] : by_root) {
    const std::string what = "a piece of " + std::to_string(p.simplices) + " simplices";
    (p.volume > 0 ? c.components : c.cavities) += 1;
    if constexpr (n == 2) {
      // A closed loop has as many vertices as segments.
      if (static_cast<std::int64_t>(p.vertices.size()) != p.simplices)
        c.problems.push_back(what + " is not a closed loop");
    } else {
      for (const auto& [edge, uses] : p.edges) {
        if (uses != 2) {
          c.problems.push_back(what + " has an edge used by " + std::to_string(uses) + " faces");
          break;
        }
      }
      const std::int64_t euler = static_cast<std::int64_t>(p.vertices.size()) -
                                 static_cast<std::int64_t>(p.edges.size()) + p.simplices;
      if (euler > 2 || euler % 2 != 0) {
        c.problems.push_back(what + " has Euler characteristic " + std::to_string(euler) +
                             ", not that of a closed orientable surface");
      }
      c.genus += static_cast<int>((2 - euler) / 2);
    }
  }
  return c;
}

/// Cell size of the check: the thinnest feature of the examples (the bracket's cross hole,
/// radius 1.2 mm) spans about 10 cells.
constexpr double kSigma = 0.25;

/// "" when the mesh of the scene's CDR (σ = kSigma, δ = 2σ ≥ σ√n so that it closes) shows the
/// stated topology, else what differs.
template <int n>
std::string topology_mismatch(const Scene<n>& scene, const SceneExpect& expect) {
  const Quant q = Quant::from_delta(2 * kSigma, 8);
  const Frame<n> frame = scene.domain ? frame_covering<n>(*scene.domain, kSigma)
                                      : frame_around<n>(scene.shape, kSigma, 4 * kSigma);
  const Mesh<n> mesh = to_mesh<n>(to_cdr<n>(scene.shape, frame, q));
  const Counted c = count_topology<n>(mesh);
  std::string diff;
  for (const std::string& p : c.problems) diff += p + "; ";
  const char* cavities = n == 2 ? "holes" : "cavities";
  if (c.components != expect.components)
    diff += "components: stated " + std::to_string(expect.components) + ", the mesh has " +
            std::to_string(c.components) + "; ";
  if (c.cavities != expect.cavities)
    diff += std::string(cavities) + ": stated " + std::to_string(expect.cavities) +
            ", the mesh has " + std::to_string(c.cavities) + "; ";
  if (expect.genus && c.genus != *expect.genus)
    diff += "genus: stated " + std::to_string(*expect.genus) + ", the mesh has " +
            std::to_string(c.genus) + "; ";
  return diff;
}

template <int n>
std::string any_topology_mismatch(const Scene<n>& scene, const SceneExpect& expect) {
  if constexpr (n == 2 || n == 3) {
    return topology_mismatch<n>(scene, expect);
  } else {
    return "a " + std::to_string(n) + "-D scene: no mesh to count on";
  }
}

std::string topology_mismatch(const AnyScene& scene, const SceneExpect& expect) {
  return std::visit([&](const auto& s) { return any_topology_mismatch(s, expect); }, scene);
}

std::optional<SceneExpect> expect_of(const AnyScene& scene) {
  return std::visit([](const auto& s) { return s.expect; }, scene);
}

/// Every scene file of examples/ (not examples/bad/) and tests/data/.
std::vector<fs::path> scene_files() {
  std::vector<fs::path> files;
  for (const char* dir : {"examples", "tests/data"}) {
    for (const auto& e : fs::directory_iterator(fs::path(CEDAR_SOURCE_DIR) / dir))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ExamplesTopology, EveryExampleStatesWhatItIs) {
  const std::vector<fs::path> files = scene_files();
  ASSERT_GE(files.size(), 6u);  // ball, bracket, csg, disk, tolerance, bracket_sealed
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    const AnyScene scene = load_scene(file.string());
    const std::optional<SceneExpect> expect = expect_of(scene);
    ASSERT_TRUE(expect.has_value()) << file << ": no \"expect\" (docs/scene.md)";
    if (dimension(scene) == 3) {
      EXPECT_TRUE(expect->genus.has_value()) << "a 3-D scene: state the genus";
    }
    EXPECT_EQ(topology_mismatch(scene, *expect), "");
  }
}

// The issue's finding: the old bracket's capsule lies wholly inside the boss — a sealed void.
// Its test copy says so; the fixed example does not have one, and goes through with genus 3.
TEST(ExamplesTopology, TheOldBracketHasACavityTheNewOneATunnel) {
  const AnyScene sealed = load_scene(CEDAR_SOURCE_DIR "/tests/data/bracket_sealed.json");
  const AnyScene bracket = load_scene(CEDAR_SOURCE_DIR "/examples/bracket.json");
  EXPECT_EQ(*expect_of(sealed), (SceneExpect{1, 1, 2}));
  EXPECT_EQ(*expect_of(bracket), (SceneExpect{1, 0, 3}));
  EXPECT_EQ(topology_mismatch(sealed, *expect_of(sealed)), "");
  EXPECT_EQ(topology_mismatch(bracket, *expect_of(bracket)), "");
}

// The check bites: the old bracket's geometry with the new bracket's statement (what its
// description used to claim), and each count off by one.
TEST(ExamplesTopology, AWrongStatementFails) {
  const AnyScene sealed = load_scene(CEDAR_SOURCE_DIR "/tests/data/bracket_sealed.json");
  EXPECT_EQ(topology_mismatch(sealed, SceneExpect{1, 0, 3}),
            "cavities: stated 0, the mesh has 1; genus: stated 3, the mesh has 2; ");
  const AnyScene disk = load_scene(CEDAR_SOURCE_DIR "/examples/disk.json");
  EXPECT_EQ(topology_mismatch(disk, SceneExpect{2, 0, std::nullopt}),
            "components: stated 2, the mesh has 1; ");
  EXPECT_EQ(topology_mismatch(disk, SceneExpect{1, 1, std::nullopt}),
            "holes: stated 1, the mesh has 0; ");
}

// The counter on shapes whose topology is known: a torus (genus 1), a ball with a
// spherical void (1 component, 1 cavity), two disks of which one has a hole.
TEST(ExamplesTopology, CountsKnownShapes) {
  const auto torus = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"torus": {"center": [0, 0, 0], "axis": [0, 0, 1], "major": 3, "minor": 1}}})",
      "torus");
  EXPECT_EQ(topology_mismatch<3>(torus, SceneExpect{1, 0, 1}), "");
  const auto hollow = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"difference": [{"ball": {"center": [0, 0, 0], "radius": 3}}, {"ball": {"center": [0, 0, 0], "radius": 1.5}}]}})",
      "hollow");
  EXPECT_EQ(topology_mismatch<3>(hollow, SceneExpect{1, 1, 0}), "");
  const auto two = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"union": [{"ball": {"center": [0, 0], "radius": 1}}, {"difference": [{"ball": {"center": [6, 0], "radius": 2}}, {"ball": {"center": [6, 0], "radius": 1}}]}]}})",
      "two disks, one with a hole");
  EXPECT_EQ(topology_mismatch<2>(two, SceneExpect{2, 1, std::nullopt}), "");
}

}  // namespace
}  // namespace cedar
