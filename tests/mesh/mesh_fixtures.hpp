#pragma once
// Images the mesh-certificate and adaptive-mesh tests share: the test ball (seed chapter 10) at
// 1/σ = res with b bits, and the CDR of a scene with δ = 2σ.

#include <nlohmann/json.hpp>

#include "cedar/cdr.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {

inline constexpr const char* kTestBall =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";

inline Cdr<3> test_ball(int res, int bits) {
  const Scene<3> s = parse_scene_as<3>(kTestBall, "test ball");
  const double sigma = 1.0 / res;
  return to_cdr<3>(s.shape, frame_covering<3>(*s.domain, sigma),
                   Quant::from_delta(2 * sigma, bits));
}

inline Cdr<3> cdr_of(const nlohmann::json& scene, double sigma, int bits) {
  const Shape<3> shape = shape_of<3>(scene);
  const Quant q = Quant::from_delta(2 * sigma, bits);
  return to_cdr<3>(shape, frame_for<3>(shape, sigma, q.delta() + 2 * sigma), q);
}

}  // namespace cedar::test
