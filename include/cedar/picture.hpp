#pragma once
// A picture: 8-bit pixels, what cedar render draws and the PNG reader and writer
// (include/cedar/io/png.hpp) take and give.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cedar {

/// An 8-bit picture, rows from the top (PNG order), `channels` bytes a pixel (3: RGB, 4: RGBA).
struct RgbImage {
  int width = 0;
  int height = 0;
  int channels = 3;
  std::vector<std::uint8_t> pixels;  ///< height · width · channels bytes

  /// A width × height picture filled with one colour.
  static RgbImage filled(int width, int height, std::uint8_t r, std::uint8_t g, std::uint8_t b);
  /// The first three channels of pixel (x, y), y counted from the top.
  std::uint8_t* at(int x, int y) noexcept {
    return pixels.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                            static_cast<std::size_t>(x)) *
                               static_cast<std::size_t>(channels);
  }
  const std::uint8_t* at(int x, int y) const noexcept {
    return const_cast<RgbImage*>(this)->at(x, y);
  }
};

}  // namespace cedar
