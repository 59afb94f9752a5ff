#pragma once
// SPEC §2: scene files. A scene is JSON: {"dimension": n, "domain": {min, max}?, "shape": node}.
// The format, node by node, is in docs/scene.md. Every error names the source and the JSON path,
// e.g. "scene.json: shape.union[2].ball.radius: must be > 0, got -1".

#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "cedar/error.hpp"
#include "cedar/shape.hpp"
#include "cedar/vec.hpp"

namespace cedar {

/// A scene's optional "expect": what its author states about the shape's topology
/// (docs/scene.md), so that a test can check the statement against the shape's mesh
/// (tests/examples/examples_topology_test.cpp). Boundary pieces = components + cavities.
struct SceneExpect {
  int components = 0;        ///< connected pieces of the solid (of the region, in 2-D)
  int cavities = 0;          ///< bounded pieces of the complement: sealed voids (2-D: holes)
  std::optional<int> genus;  ///< 3-D: the sum of the genera of the boundary surfaces (tunnels)
  bool operator==(const SceneExpect&) const = default;
};

template <int n>
struct Scene {
  Shape<n> shape;
  std::optional<Box<n>> domain;       ///< the scene's "domain", when given
  std::string description;            ///< the optional "description" string
  std::optional<SceneExpect> expect;  ///< the optional "expect" object
};

using AnyScene = std::variant<Scene<1>, Scene<2>, Scene<3>, Scene<4>>;

/// Parses a scene from JSON text. `source` names it in error messages (usually the file path).
/// Throws cedar::Error on malformed JSON, duplicate or unknown keys, missing keys, wrong types,
/// non-finite numbers, vectors of the wrong length, empty operator lists, invalid parameters.
AnyScene parse_scene(std::string_view text, const std::string& source);

/// Reads and parses a scene file.
AnyScene load_scene(const std::string& path);

/// The dimension n of a parsed scene.
inline int dimension(const AnyScene& scene) noexcept {
  return static_cast<int>(scene.index()) + 1;
}

/// parse_scene for a known dimension; a scene of another dimension is an error.
template <int n>
Scene<n> parse_scene_as(std::string_view text, const std::string& source) {
  AnyScene s = parse_scene(text, source);
  if (auto* p = std::get_if<Scene<n>>(&s)) return std::move(*p);
  throw Error(source + ": dimension: expected " + std::to_string(n) + ", got " +
              std::to_string(dimension(s)));
}

}  // namespace cedar
