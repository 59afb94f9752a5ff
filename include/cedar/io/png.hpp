#pragma once
// SPEC §9, DESIGN "Reliability": PNG pictures through libpng. The writer encodes in memory and
// writes atomically (temporary file, fsync, rename); the reader (for tests and tools) decodes
// any PNG to 8-bit RGB and rejects malformed or oversized files with a message naming the source
// and the problem. The same picture always gives the same bytes (fixed compression settings, no
// time stamp) with a given libpng and zlib.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cedar/picture.hpp"

namespace cedar {

/// Largest width and height the reader accepts, and the largest number of pixels.
inline constexpr int kPngMaxSide = 1 << 15;
inline constexpr std::int64_t kPngMaxPixels = std::int64_t{1} << 26;

/// The PNG encoding of `image`. Throws cedar::Error ("<name>: ...") when the picture is not
/// well formed (size, channels, pixel count) or libpng fails.
std::vector<std::byte> encode_png(const RgbImage& image, const std::string& name = "image");
/// Writes `image` as a PNG file atomically; cedar::Error names `path`.
void write_png(const std::string& path, const RgbImage& image);

/// Decodes a PNG held in memory to 8-bit RGB (palette, grey and 16-bit are expanded, alpha is
/// dropped). Throws cedar::Error ("<source_name>: png: <problem>") on a bad signature, a
/// truncated or corrupt stream, or a size beyond kPngMaxSide / kPngMaxPixels.
RgbImage decode_png(std::span<const std::byte> bytes, const std::string& source_name);
/// Reads and decodes a PNG file.
RgbImage read_png(const std::string& path);

}  // namespace cedar
