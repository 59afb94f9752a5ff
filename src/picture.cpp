// The picture type of include/cedar/picture.hpp.

#include "cedar/picture.hpp"

namespace cedar {

RgbImage RgbImage::filled(int width, int height, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  RgbImage im;
  im.width = width;
  im.height = height;
  im.channels = 3;
  im.pixels.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < im.pixels.size(); i += 3) {
    im.pixels[i] = r;
    im.pixels[i + 1] = g;
    im.pixels[i + 2] = b;
  }
  return im;
}

}  // namespace cedar
