#pragma once
// Shared set-up of the conversion tests: scenes from the random generators, frames with exact
// (dyadic) centres, and the value accessors the checks take.

#include <functional>
#include <random>
#include <string>

#include "cedar/convert.hpp"
#include "cedar/scene.hpp"
#include "oracles/random_scene.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/image_checks.hpp"
#include "support/test_support.hpp"

namespace cedar::test {

template <int n>
Shape<n> shape_of(const nlohmann::json& scene) {
  return parse_scene_as<n>(scene.dump(), "scene " + scene.dump()).shape;
}

template <int n, class Image>
std::function<std::int32_t(const Index<n>&)> values_of(const Image& image) {
  return [&image](const Index<n>& p) { return image.value(p); };
}

/// True when the shape or its complement is bounded, so that an image of it has a certifiable
/// uniform surround (a half-space, say, has none: its inside and outside both reach infinity).
template <int n>
bool rasterizable(const Shape<n>& shape) {
  return shape.bounds().kind != Bounds<n>::Kind::unbounded ||
         complement<n>(shape).bounds().kind != Bounds<n>::Kind::unbounded;
}

/// The primitive kinds an image can be made of (not the half-space, see rasterizable).
inline std::vector<std::string> image_kinds(int n) {
  std::vector<std::string> kinds;
  for (const std::string& k : oracle::primitive_kinds(n)) {
    if (k != "half_space") kinds.push_back(k);
  }
  return kinds;
}

/// A random CSG scene whose shape (or complement) is bounded.
template <int n>
nlohmann::json rasterizable_csg_scene(std::mt19937_64& rng) {
  while (true) {
    nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
    if (rasterizable<n>(shape_of<n>(scene))) return scene;
  }
}

/// The library's frame for a scene without a domain (cedar::frame_for, padded by δ + 2σ), with the
/// pad given directly; centres are exact because sigma is dyadic and the origin a multiple of it.
template <int n>
Frame<n> frame_for(const Shape<n>& shape, double sigma, double pad) {
  return cedar::frame_for<n>(Scene<n>{shape, std::nullopt, {}}, sigma, pad - 2 * sigma);
}

/// A sampler of the shape's boundary over the frame's domain grown by `margin`.
template <int n>
oracle::BoundarySampler sampler_for(const oracle::Oracle& shape, const Frame<n>& frame,
                                    double margin, double spacing) {
  std::vector<double> lo(n), hi(n);
  for (int i = 0; i < n; ++i) {
    lo[static_cast<std::size_t>(i)] = frame.origin[i] - margin;
    hi[static_cast<std::size_t>(i)] =
        frame.origin[i] + frame.sigma * static_cast<double>(frame.size[i]) + margin;
  }
  return oracle::BoundarySampler(shape, n, lo, hi, spacing);
}

/// The seed's 2-D disk: radius 5 mm at (8, 8) in a 16 × 16 mm domain [Fig 1.2–8.1].
inline const char* const kDiskScene =
    R"({"dimension": 2, "domain": {"min": [0, 0], "max": [16, 16]}, "shape": {"ball": {"center": [8, 8], "radius": 5}}})";

}  // namespace cedar::test
