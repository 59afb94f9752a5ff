// SPEC §9: PNG writer and reader through libpng (DESIGN "Dependencies": the reference
// implementation). libpng reports errors by longjmp; every function below that calls setjmp holds
// only trivially destructible locals, and all C++ objects it touches belong to its caller, so a
// longjmp never skips a destructor. The error text is copied into a fixed buffer and turned into
// a cedar::Error by the caller.

#include "cedar/io/png.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>

#include "cedar/error.hpp"
#include "core/atomic_file.hpp"

namespace cedar {
namespace {

struct ErrorSink {
  char message[256] = {0};
};

extern "C" void png_error_to_sink(png_structp png, png_const_charp text) {
  auto* sink = static_cast<ErrorSink*>(png_get_error_ptr(png));
  if (sink != nullptr) std::snprintf(sink->message, sizeof sink->message, "%s", text);
  png_longjmp(png, 1);
}
extern "C" void png_warning_ignored(png_structp, png_const_charp) {}

/// libpng's structures for writing (or reading), errors going to `sink`; false with "out of
/// memory" in the sink when libpng cannot allocate them.
template <bool writing>
bool create_png(ErrorSink& sink, png_structp& png, png_infop& info) {
  png = writing ? png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, png_error_to_sink,
                                          png_warning_ignored)
                : png_create_read_struct(PNG_LIBPNG_VER_STRING, &sink, png_error_to_sink,
                                         png_warning_ignored);
  info = png == nullptr ? nullptr : png_create_info_struct(png);
  if (info != nullptr) return true;
  if (png != nullptr) {
    if (writing) {
      png_destroy_write_struct(&png, nullptr);
    } else {
      png_destroy_read_struct(&png, nullptr, nullptr);
    }
  }
  std::snprintf(sink.message, sizeof sink.message, "out of memory");
  return false;
}

// ---- writing ------------------------------------------------------------------------------
struct WriteState {
  ErrorSink sink;
  std::vector<std::byte>* out = nullptr;
};

extern "C" void png_write_to_vector(png_structp png, png_bytep data, png_size_t length) {
  auto* state = static_cast<WriteState*>(png_get_io_ptr(png));
  const auto* p = reinterpret_cast<const std::byte*>(data);
  state->out->insert(state->out->end(), p, p + length);
}
extern "C" void png_flush_nothing(png_structp) {}

// Returns false with state.sink.message set on failure. `rows` points to height row pointers.
bool write_core(WriteState& state, const RgbImage& image, png_bytep* rows) {
  png_structp png;
  png_infop info;
  if (!create_png<true>(state.sink, png, info)) return false;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &state, png_write_to_vector, png_flush_nothing);
  // Fixed settings: the same picture always gives the same bytes.
  png_set_compression_level(png, 9);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_ALL_FILTERS);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8,
               image.channels == 4 ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// ---- reading ------------------------------------------------------------------------------
struct ReadState {
  ErrorSink sink;
  const std::byte* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  png_uint_32 width = 0, height = 0;
};

extern "C" void png_read_from_memory(png_structp png, png_bytep into, png_size_t length) {
  auto* state = static_cast<ReadState*>(png_get_io_ptr(png));
  if (length > state->size - state->pos) png_error(png, "truncated file (unexpected end of data)");
  std::memcpy(into, state->data + state->pos, length);
  state->pos += length;
}

// Decodes into `pixels` (resized here, once IHDR has passed the limits). Returns false with the
// message set on failure.
bool read_core(ReadState& state, std::vector<std::uint8_t>& pixels, std::vector<png_bytep>& rows) {
  png_structp png;
  png_infop info;
  if (!create_png<false>(state.sink, png, info)) return false;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &state, png_read_from_memory);
  // Limits before anything is allocated: libpng checks IHDR against them, and ancillary chunks
  // may not make it allocate more than a few MiB.
  png_set_user_limits(png, 1u << 24, 1u << 24);  // ours, with clearer messages, follow IHDR
  png_set_chunk_cache_max(png, 1000);
  png_set_chunk_malloc_max(png, 8u << 20);
  png_read_info(png, info);
  png_uint_32 width = 0, height = 0;
  int depth = 0, colour = 0, interlace = 0;
  png_get_IHDR(png, info, &width, &height, &depth, &colour, &interlace, nullptr, nullptr);
  if (width > static_cast<png_uint_32>(kPngMaxSide) ||
      height > static_cast<png_uint_32>(kPngMaxSide)) {
    std::snprintf(state.sink.message, sizeof state.sink.message,
                  "image too large: width %u, height %u (at most %d each)", width, height,
                  kPngMaxSide);
    png_longjmp(png, 1);
  }
  if (static_cast<std::int64_t>(width) * static_cast<std::int64_t>(height) > kPngMaxPixels)
    png_error(png, "image too large (more than 2^26 pixels)");
  // Deflate expands at most ~1032:1 and a 1-bit grey pixel becomes 3 bytes (×24): a header whose
  // size the file's bytes cannot hold is refused before the pixels are allocated.
  if (static_cast<double>(width) * height * 3 > 1032.0 * 24.0 * static_cast<double>(state.size))
    png_error(png, "image size in the header is larger than the file's data can hold");
  // Everything to 8-bit RGB.
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (depth == 16) png_set_strip_16(png);
  if (colour == PNG_COLOR_TYPE_GRAY || colour == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(png);
  png_set_strip_alpha(png);
  if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != static_cast<png_size_t>(width) * 3)
    png_error(png, "unexpected row size after conversion to RGB");
  state.width = width;
  state.height = height;
  pixels.resize(static_cast<std::size_t>(width) * height * 3);
  rows.resize(height);
  for (png_uint_32 y = 0; y < height; ++y)
    rows[y] = pixels.data() + static_cast<std::size_t>(y) * width * 3;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

std::vector<std::byte> encode_png(const RgbImage& image, const std::string& name) {
  if (image.width < 1 || image.height < 1 || image.width > kPngMaxSide ||
      image.height > kPngMaxSide) {
    throw Error(name + ": png: size must be 1.." + std::to_string(kPngMaxSide) + " per side, got " +
                std::to_string(image.width) + " x " + std::to_string(image.height));
  }
  if (static_cast<std::int64_t>(image.width) * image.height > kPngMaxPixels)
    throw Error(name + ": png: more than 2^26 pixels");
  if (image.channels != 3 && image.channels != 4)
    throw Error(name + ": png: channels must be 3 or 4, got " + std::to_string(image.channels));
  const std::size_t row_bytes =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels);
  if (image.pixels.size() != row_bytes * static_cast<std::size_t>(image.height)) {
    throw Error(name + ": png: pixels holds " + std::to_string(image.pixels.size()) +
                " bytes, expected " + std::to_string(row_bytes * image.height));
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height));
  for (int y = 0; y < image.height; ++y) {
    rows[static_cast<std::size_t>(y)] =
        const_cast<png_bytep>(image.pixels.data() + static_cast<std::size_t>(y) * row_bytes);
  }
  std::vector<std::byte> out;
  WriteState state;
  state.out = &out;
  if (!write_core(state, image, rows.data()))
    throw Error(name + ": png: cannot encode: " + state.sink.message);
  return out;
}

void write_png(const std::string& path, const RgbImage& image) {
  const std::vector<std::byte> bytes = encode_png(image, path);
  io_detail::write_file_atomic(path, bytes);
}

RgbImage decode_png(std::span<const std::byte> bytes, const std::string& source_name) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0)
    throw Error(source_name + ": png: not a PNG file (bad signature)");
  ReadState state;
  state.data = bytes.data();
  state.size = bytes.size();
  RgbImage image;
  std::vector<png_bytep> rows;
  if (!read_core(state, image.pixels, rows))
    throw Error(source_name + ": png: " + state.sink.message);
  image.width = static_cast<int>(state.width);
  image.height = static_cast<int>(state.height);
  image.channels = 3;
  return image;
}

RgbImage read_png(const std::string& path) {
  const std::vector<std::byte> bytes = io_detail::read_whole_file(path);
  return decode_png(bytes, path);
}

}  // namespace cedar
