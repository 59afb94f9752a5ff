#pragma once
// Shared set-up of the interchange tests (nrrd_test, metaimage_test, vdb_test): images of a ball
// in every kind, n = 2 and 3, b ∈ {2, 8, 16}; comparisons through the native encoding (the
// acceptance criterion: the same .cedar bytes); and a foreign signed-distance volume computed by
// the test itself (not by cedar) for the SPEC §3.1 import checks.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <variant>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/nrrd.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/image_checks.hpp"
#include "support/test_support.hpp"

namespace cedar::test {

/// The test ball: radius 5 at (8, ..., 8).
inline nlohmann::json ball_json(int n) {
  return nlohmann::json{
      {"ball",
       {{"center", std::vector<double>(static_cast<std::size_t>(n), 8.0)}, {"radius", 5.0}}}};
}

template <int n>
Shape<n> test_ball() {
  IBox<n> c;
  for (int i = 0; i < n; ++i) c[i] = Interval(8.0);
  return ball<n>(c, Interval(5.0));
}

/// σ = ½ and a dyadic origin that is not a multiple of σ/2 on every axis, so that the exported
/// origin (the centre of cell 0) differs from o; 36 cells per axis cover the ball with a margin.
template <int n>
Frame<n> test_frame(double sigma = 0.5, std::int64_t cells = 36) {
  Vec<n> o;
  for (int i = 0; i < n; ++i) o[i] = i == 0 ? -1.25 : i == 1 ? 0.375 : -0.5;
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = cells + i;  // different sizes per axis catch transposes
  return Frame<n>::make(sigma, o, size);
}

/// Every kind of image of the test ball: BIR, TIR and CDRs with b = 2, 8, 16 (and the +m/−m
/// surround both ways: the complement of the ball for b = 8).
template <int n>
std::vector<AnyImage> test_images() {
  const Shape<n> shape = test_ball<n>();
  const Frame<n> frame = test_frame<n>();
  std::vector<AnyImage> out;
  out.emplace_back(to_bir<n>(shape, frame));
  out.emplace_back(to_tir<n>(shape, frame));
  for (const int b : {2, 8, 16})
    out.emplace_back(to_cdr<n>(shape, frame, Quant::from_delta(1.0, b)));
  out.emplace_back(to_cdr<n>(complement<n>(shape), frame, Quant::from_delta(1.5, 8)));
  return out;
}

/// cedar::describe, with the bits of a CDR.
inline std::string describe_with_bits(const AnyImage& image) {
  std::string s = cedar::describe(image);
  std::visit(
      [&](const auto& im) {
        if constexpr (std::decay_t<decltype(im)>::kind == ImageKind::cdr)
          s += ", b = " + std::to_string(im.quant.bits);
      },
      image);
  return s;
}

/// The native bytes of any image (the acceptance criterion compares these).
inline std::vector<std::byte> native_bytes(const AnyImage& image) {
  return std::visit(
      [](const auto& im) {
        return encode_native<image_dimension<std::decay_t<decltype(im)>>>(im, "image");
      },
      image);
}

inline std::vector<std::byte> bytes_of(const std::string& s) {
  std::vector<std::byte> b(s.size());
  if (!s.empty()) std::memcpy(b.data(), s.data(), s.size());
  return b;
}

inline std::string text_of(const std::vector<std::byte>& b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

/// A foreign float32 signed-distance volume of the test ball (negative inside), computed here in
/// double at the sample positions first + σ·k and rounded to float32: little-endian bytes, axis 0
/// fastest. `scale` > 1 breaks the stated assumption on purpose (distances overstated).
template <int n>
std::vector<std::byte> ball_distances(const std::vector<double>& first, double sigma,
                                      const std::vector<std::int64_t>& size, double scale = 1.0) {
  std::int64_t count = 1;
  for (const std::int64_t s : size) count *= s;
  std::vector<std::byte> out(static_cast<std::size_t>(count * 4));
  for (std::int64_t k = 0; k < count; ++k) {
    std::int64_t rest = k;
    double r2 = 0;
    for (int i = 0; i < n; ++i) {
      const double x = first[static_cast<std::size_t>(i)] +
                       sigma * static_cast<double>(rest % size[static_cast<std::size_t>(i)]);
      rest /= size[static_cast<std::size_t>(i)];
      r2 += (x - 8.0) * (x - 8.0);
    }
    const float d = static_cast<float>(scale * (std::sqrt(r2) - 5.0));
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(d);
    for (int j = 0; j < 4; ++j)
      out[static_cast<std::size_t>(k * 4 + j)] = static_cast<std::byte>((bits >> (8 * j)) & 0xFF);
  }
  return out;
}

/// SPEC §3.1 validity of an imported CDR against the exact ball (every cell and a ring of
/// surround cells), via the independent MPFR oracle.
template <int n>
CheckReport check_against_ball(const Cdr<n>& cdr) {
  EXPECT_TRUE(check_exact_centres<n>(cdr.frame)) << "the test needs exact centres";
  const oracle::Oracle exact(ball_json(n), n);
  return check_cdr_exact<n>(
      cdr.frame, cdr.quant, [&cdr](const Index<n>& p) { return cdr.value(p); }, exact);
}

}  // namespace cedar::test
