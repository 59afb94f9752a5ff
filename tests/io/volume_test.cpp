// SPEC §9, issue 19 item 5: the streamed export of src/io/volume.cpp and the writers built on it.
// The samples stream_samples hands out, slab by slab on any number of threads, are checked
// against a dense array the test builds cell by cell with Grid::get (not by tiles), converted
// by the rules of docs/format.md "Interchange" written out here; the checksum against XXH64 of
// the keys and values computed here; the Deflater against zlib's one-shot deflate of the whole
// input cut at random places; and the NRRD and MetaImage writers (raw and gzip, integers and
// distances, .nrrd, .mha, .mhd) give the same bytes for 1, 2 and 3 threads and for slabs of one
// plane, a few cells and the default size.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>
#include <zlib.h>

#include <algorithm>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cedar/io/files.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/nrrd.hpp"
#include "io/volume.hpp"
#include "support/temp_dir.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using io_detail::SampleStreamOptions;
using io_detail::SampleType;
using io_detail::Volume;

/// A random image of kind Image: values in range, about half of the 8ⁿ blocks one value (so
/// that the grid holds uniform and dense tiles), sizes not multiples of 8.
template <class Image>
Image random_image(std::mt19937_64& rng, std::int32_t m) {
  constexpr int n = image_dimension<Image>;
  const std::int64_t most = n == 1 ? 300 : n == 2 ? 70 : n == 3 ? 23 : 11;
  std::uniform_int_distribution<std::int64_t> side(1, most);
  Index<n> size;
  Vec<n> origin;
  for (int i = 0; i < n; ++i) {
    size[i] = side(rng);
    origin[i] = -0.25 * static_cast<double>(i + 1);
  }
  Image im;
  im.frame = Frame<n>::make(0.5, origin, size);
  const std::int32_t lo = Image::kind == ImageKind::tir   ? -1
                          : Image::kind == ImageKind::cdr ? -m
                                                          : 0;
  const std::int32_t hi = Image::kind == ImageKind::cdr ? m : 1;
  im.surround = hi;
  im.grid = Grid<n>(size, Grid<n>::width_for(Image::kind == ImageKind::cdr ? m : 1), hi);
  std::uniform_int_distribution<std::int32_t> value(lo, hi);
  std::bernoulli_distribution uniform_block(0.5);
  std::vector<std::int32_t> block_value;
  std::vector<char> block_uniform;
  std::int64_t blocks = 1;
  Index<n> per;
  for (int i = 0; i < n; ++i) {
    per[i] = (size[i] + 7) / 8;
    blocks *= per[i];
  }
  for (std::int64_t b = 0; b < blocks; ++b) {
    block_value.push_back(value(rng));
    block_uniform.push_back(uniform_block(rng) ? 1 : 0);
  }
  Index<n> p{};
  do {
    std::int64_t b = 0, stride = 1;
    for (int i = 0; i < n; ++i) {
      b += (p[i] / 8) * stride;
      stride *= per[i];
    }
    const auto ub = static_cast<std::size_t>(b);
    im.grid.set(p, block_uniform[ub] ? block_value[ub] : value(rng));
    int i = 0;
    while (i < n && ++p[i] == size[i]) p[i++] = 0;
    if (i == n) break;
  } while (true);
  if constexpr (Image::kind == ImageKind::cdr)
    im.quant = Quant::make(0.5 / m, m, Quant::bits_for(m));
  return im;
}

/// The oracle: every cell in sample order (axis 0 fastest) by Grid::get, as the samples of
/// `type` (the low bytes of u, or float32 γ·u), and the checksum values (u sign-extended from
/// the sample, or the nearest integer to the float over γ).
template <int n>
void dense_oracle(const Grid<n>& grid, SampleType type, double gamma, std::vector<std::byte>& bytes,
                  std::vector<std::int32_t>& sums) {
  const Index<n> size = grid.size();
  Index<n> p{};
  const int b = io_detail::sample_bytes(type);
  while (true) {
    const std::int32_t u = grid.get(p);
    std::uint32_t raw = 0;
    std::int32_t sum = 0;
    if (type == SampleType::float32) {
      const float f = static_cast<float>(gamma * u);
      raw = std::bit_cast<std::uint32_t>(f);
      sum = static_cast<std::int32_t>(std::nearbyint(static_cast<double>(f) / gamma));
    } else {
      raw = static_cast<std::uint32_t>(u);
      sum = b == 1 ? static_cast<std::int8_t>(u) : b == 2 ? static_cast<std::int16_t>(u) : u;
    }
    for (int k = 0; k < b; ++k) bytes.push_back(static_cast<std::byte>(raw >> (8 * k)));
    sums.push_back(sum);
    int i = 0;
    while (i < n && ++p[i] == size[i]) p[i++] = 0;
    if (i == n) return;
  }
}

/// docs/format.md: XXH64 (seed 0) of "cedar_<key>=<value>\n" of every key but checksum, in
/// ascending order, then each value as 4 bytes little-endian.
std::string oracle_checksum(const Volume& v, const std::vector<std::int32_t>& sums) {
  std::string text;
  for (const auto& [key, value] : v.keys)
    if (key != "checksum") text += "cedar_" + key + "=" + value + "\n";
  for (const std::int32_t u : sums)
    for (int k = 0; k < 4; ++k)
      text.push_back(static_cast<char>(static_cast<std::uint32_t>(u) >> (8 * k)));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx",
                static_cast<unsigned long long>(XXH64(text.data(), text.size(), 0)));
  return hex;
}

template <class Image>
void check_stream(std::uint64_t salt, std::int32_t m, VolumeValues values) {
  std::mt19937_64 rng = rng_for(salt);
  for (int trial = 0; trial < 4; ++trial) {
    const Image im = random_image<Image>(rng, m);
    const AnyImage any(im);
    const Volume header = io_detail::volume_header_of(any, values, "image");
    double gamma = 0.0;
    if constexpr (Image::kind == ImageKind::cdr) gamma = im.quant.gamma;
    std::vector<std::byte> want;
    std::vector<std::int32_t> sums;
    dense_oracle<image_dimension<Image>>(im.grid, header.type, gamma, want, sums);
    const std::string want_sum = oracle_checksum(header, sums);
    std::int64_t plane = 1;
    for (int i = 0; i + 1 < image_dimension<Image>; ++i) plane *= im.frame.size[i];
    for (const std::int64_t slab :
         {std::int64_t{1}, plane * 3, std::int64_t{777}, std::int64_t{0}}) {
      for (const int threads : {1, 2, 3}) {
        SCOPED_TRACE(seed_note() + ", trial " + std::to_string(trial) + ", slab " +
                     std::to_string(slab) + ", threads " + std::to_string(threads));
        SampleStreamOptions o;
        o.exec.threads = threads;
        if (slab > 0) o.slab_cells = slab;
        std::vector<std::byte> got;
        int calls = 0, lasts = 0;
        const std::string sum =
            io_detail::stream_samples(any, header, o, [&](std::span<const std::byte> s, bool last) {
              EXPECT_EQ(lasts, 0) << "a slab after the last";
              got.insert(got.end(), s.begin(), s.end());
              ++calls;
              lasts += last ? 1 : 0;
            });
        EXPECT_EQ(lasts, 1);
        if (slab == 1) {
          // One plane of the last axis per slab.
          EXPECT_EQ(calls, im.frame.size[image_dimension<Image> - 1]);
        }
        ASSERT_EQ(got.size(), want.size());
        EXPECT_TRUE(got == want) << "samples differ from the cell-by-cell oracle";
        EXPECT_EQ(sum, want_sum);
      }
    }
    // volume_of holds the same samples and checksum.
    const Volume v = io_detail::volume_of(any, values, "image");
    EXPECT_TRUE(v.data == want);
    EXPECT_EQ(v.keys.at("checksum"), want_sum);
    EXPECT_EQ(io_detail::checksum_of(v, gamma), want_sum);
  }
}

TEST(Volume, StreamedSamplesMatchCellByCellOracle) {
  check_stream<Bir<1>>(1, 1, VolumeValues::integers);
  check_stream<Tir<2>>(2, 1, VolumeValues::integers);
  check_stream<Bir<3>>(3, 1, VolumeValues::integers);
  check_stream<Tir<4>>(4, 1, VolumeValues::integers);
  check_stream<Cdr<2>>(5, 127, VolumeValues::integers);            // int8
  check_stream<Cdr<3>>(6, 32767, VolumeValues::integers);          // int16
  check_stream<Cdr<3>>(7, 1 << 20, VolumeValues::integers);        // int32
  check_stream<Cdr<3>>(8, 127, VolumeValues::distance);            // float32
  check_stream<Cdr<1>>(9, (1 << 30) - 1, VolumeValues::distance);  // γ·u inexact in float32
}

/// zlib's one-shot deflate of the whole input (the oracle of Deflater).
std::vector<std::byte> one_shot_deflate(const std::vector<std::byte>& raw, bool gzip) {
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, gzip ? 31 : 15, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::vector<std::byte> out(deflateBound(&z, static_cast<uLong>(raw.size())) + 64);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

TEST(Volume, DeflaterCutAnywhereIsOneShotDeflate) {
  std::mt19937_64 rng = rng_for(10);
  for (int trial = 0; trial < 6; ++trial) {
    SCOPED_TRACE(seed_note() + ", trial " + std::to_string(trial));
    // Runs and noise: a few MB, so that the deflate window and its buffers wrap.
    std::vector<std::byte> raw;
    const std::size_t total = (std::size_t{1} << 20) * (1 + trial);
    std::uniform_int_distribution<int> byte(0, 255), run(1, 5000);
    while (raw.size() < total) {
      const auto b = static_cast<std::byte>(byte(rng));
      const int r = run(rng);
      for (int k = 0; k < r; ++k) raw.push_back(trial % 2 ? static_cast<std::byte>(byte(rng)) : b);
    }
    for (const bool gzip : {false, true}) {
      const std::vector<std::byte> want = one_shot_deflate(raw, gzip);
      EXPECT_TRUE(io_detail::deflate_bytes(raw, gzip) == want);
      std::vector<std::byte> got;
      io_detail::Deflater d(gzip);
      std::size_t at = 0;
      std::uniform_int_distribution<std::size_t> cut(0, 200000);
      while (at < raw.size()) {
        const std::size_t piece = std::min(raw.size() - at, cut(rng));
        d.add(std::span<const std::byte>(raw).subspan(at, piece), at + piece == raw.size(),
              [&](std::span<const std::byte> z) { got.insert(got.end(), z.begin(), z.end()); });
        at += piece;
      }
      EXPECT_TRUE(got == want) << (gzip ? "gzip" : "zlib");
    }
  }
}

/// The test's slab size for the writers, restored when it ends.
struct SlabCells {
  explicit SlabCells(std::int64_t cells) { io_detail::test_slab_cells = cells; }
  ~SlabCells() { io_detail::test_slab_cells = 0; }
};

std::vector<std::byte> file_bytes(const std::filesystem::path& p) {
  return read_file(p.string());
}

/// `image` written as dir/a.nrrd, dir/a.mha and dir/a.mhd (with its a.raw or a.zraw).
void write_volumes(const std::filesystem::path& dir, const AnyImage& image,
                   const ImageWriteOptions& w) {
  write_nrrd((dir / "a.nrrd").string(), image, w);
  write_metaimage((dir / "a.mha").string(), image, w);
  write_metaimage((dir / "a.mhd").string(), image, w);
}

TEST(Volume, WritersGiveTheSameBytesForAnyThreadsAndSlabs) {
  namespace fs = std::filesystem;
  std::mt19937_64 rng = rng_for(11);
  const TempDir tmp("cedar_volume");
  const fs::path& dir = tmp.path;
  const std::vector<AnyImage> images = {AnyImage(random_image<Cdr<3>>(rng, 127)),
                                        AnyImage(random_image<Tir<2>>(rng, 1)),
                                        AnyImage(random_image<Cdr<3>>(rng, 32767))};
  for (std::size_t k = 0; k < images.size(); ++k) {
    for (const bool gzip : {false, true}) {
      for (const VolumeValues values : {VolumeValues::integers, VolumeValues::distance}) {
        if (values == VolumeValues::distance && !std::holds_alternative<Cdr<3>>(images[k]))
          continue;
        std::vector<std::vector<std::byte>> first;  // nrrd, mha, mhd header, mhd data
        for (const std::int64_t slab : {std::int64_t{0}, std::int64_t{1}, std::int64_t{100}}) {
          for (const int threads : {1, 2, 3}) {
            SCOPED_TRACE(seed_note() + ", image " + std::to_string(k) + (gzip ? " gzip" : " raw") +
                         ", slab " + std::to_string(slab) + ", threads " + std::to_string(threads));
            const SlabCells slabs(slab);
            ImageWriteOptions w;
            w.threads = threads;
            w.compress = gzip;
            w.values = values;
            write_volumes(dir, images[k], w);
            std::vector<std::vector<std::byte>> got = {
                file_bytes(dir / "a.nrrd"), file_bytes(dir / "a.mha"), file_bytes(dir / "a.mhd"),
                file_bytes(dir / (gzip ? "a.zraw" : "a.raw"))};
            // The in-memory encoders give the files' bytes.
            EXPECT_TRUE(encode_nrrd(images[k], w, (dir / "a.nrrd").string()) == got[0]);
            EXPECT_TRUE(encode_metaimage(images[k], w, (dir / "a.mha").string()) == got[1]);
            if (first.empty()) {
              first = got;
              // And they read back as the image.
              EXPECT_TRUE(read_nrrd((dir / "a.nrrd").string()) == images[k] ||
                          values == VolumeValues::distance);
              EXPECT_TRUE(read_metaimage((dir / "a.mhd").string()) == images[k] ||
                          values == VolumeValues::distance);
            } else {
              for (std::size_t f = 0; f < got.size(); ++f)
                EXPECT_TRUE(got[f] == first[f]) << "file " << f << " differs";
            }
          }
        }
        fs::remove(dir / (gzip ? "a.zraw" : "a.raw"));
      }
    }
  }
}

/// A CDR of `size` cells of noise in [-m, m] (int16 for m = 32767): compresses badly, so that its
/// zlib stream outgrows the Deflater's 1 MiB buffer and a file size limit is met mid-stream.
Cdr<3> noisy_cdr(std::mt19937_64& rng, const Index<3>& size, std::int32_t m) {
  Cdr<3> im;
  im.frame = Frame<3>::make(0.5, Vec<3>{0, 0, 0}, size);
  im.quant = Quant::make(0.5 / m, m, Quant::bits_for(m));
  im.surround = m;
  im.grid = Grid<3>(size, Grid<3>::width_for(m), m);
  std::uniform_int_distribution<std::int32_t> value(-m, m);
  // Chunk by chunk, tile by tile (Grid::set re-encodes a whole tile per cell: 9 s for 85·87·89).
  constexpr int side = Grid<3>::kChunkTiles;
  const auto chunks = [&](int i) {
    return (size[i] + Grid<3>::kChunkSide - 1) / Grid<3>::kChunkSide;
  };
  std::vector<std::int32_t> values(Grid<3>::kTileCells);
  std::vector<std::uint8_t> mask(Grid<3>::kTileCells);
  for (std::int64_t cz = 0; cz < chunks(2); ++cz)
    for (std::int64_t cy = 0; cy < chunks(1); ++cy)
      for (std::int64_t cx = 0; cx < chunks(0); ++cx) {
        const Index<3> c{cx, cy, cz};
        Grid<3>::ChunkBuilder chunk = im.grid.chunk_builder(m);
        for (int tile = 0; tile < side * side * side; ++tile) {
          im.grid.in_grid_mask(c, tile, mask);
          for (std::size_t k = 0; k < values.size(); ++k) values[k] = mask[k] ? value(rng) : 0;
          chunk.set_values(tile, values, mask);
        }
        im.grid.set_chunk(c, std::move(chunk));
      }
  return im;
}

/// The cell-by-cell samples of `image` (integers), by dense_oracle.
std::vector<std::byte> oracle_samples(const AnyImage& image) {
  const Volume header = io_detail::volume_header_of(image, VolumeValues::integers, "image");
  std::vector<std::byte> bytes;
  std::vector<std::int32_t> sums;
  std::visit([&](const auto& im) { dense_oracle(im.grid, header.type, 0.0, bytes, sums); }, image);
  return bytes;
}

// A compressed .mha is streamed: its header (written first) holds CompressedDataSize in a field
// of 20 characters (the digits, then blanks), filled in once the data are written. The field
// names exactly the bytes after the header, and those bytes are one zlib stream (inflated here
// by zlib itself) of the samples cell by cell — for small images and one whose stream is longer
// than the Deflater's buffer, on 1, 2 and 3 threads and slabs of one plane and the default.
TEST(Volume, CompressedMhaHoldsItsStreamedSizeAndTheSamples) {
  namespace fs = std::filesystem;
  std::mt19937_64 rng = rng_for(13);
  const TempDir tmp("cedar_volume");
  const std::vector<AnyImage> images = {
      AnyImage(random_image<Cdr<3>>(rng, 127)), AnyImage(random_image<Tir<2>>(rng, 1)),
      AnyImage(random_image<Cdr<4>>(rng, 32767)), AnyImage(random_image<Bir<1>>(rng, 1)),
      AnyImage(noisy_cdr(rng, Index<3>{85, 87, 89}, 32767))};  // 1.3 MB
  const std::string path = tmp.file("a.mha");
  for (std::size_t k = 0; k < images.size(); ++k) {
    const std::vector<std::byte> want = oracle_samples(images[k]);
    std::vector<std::byte> first;
    for (const std::int64_t slab : {std::int64_t{0}, std::int64_t{1}}) {
      for (const int threads : {1, 2, 3}) {
        SCOPED_TRACE(seed_note() + ", image " + std::to_string(k) + ", slab " +
                     std::to_string(slab) + ", threads " + std::to_string(threads));
        const SlabCells slabs(slab);
        ImageWriteOptions w;
        w.threads = threads;
        w.compress = true;
        write_metaimage(path, images[k], w);
        const std::vector<std::byte> bytes = file_bytes(path);
        const std::string text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        const std::string end = "ElementDataFile = LOCAL\n", field = "\nCompressedDataSize = ";
        const std::size_t data_at = text.find(end) + end.size();
        const std::size_t at = text.find(field);
        ASSERT_NE(text.find(end), std::string::npos);
        ASSERT_LT(at, data_at);
        const std::string value = text.substr(at + field.size(), 21);
        ASSERT_EQ(value.back(), '\n') << "the size field is not 20 characters: '" << value << "'";
        const std::size_t digits = value.find_first_not_of("0123456789");
        ASSERT_GT(digits, 0u);
        EXPECT_EQ(value.find_first_not_of(' ', digits), 20u) << "'" << value << "'";
        EXPECT_EQ(std::stoull(value.substr(0, digits)), bytes.size() - data_at);
        std::vector<std::byte> samples(want.size() + 1);
        uLongf made = samples.size();
        ASSERT_EQ(::uncompress(reinterpret_cast<Bytef*>(samples.data()), &made,
                               reinterpret_cast<const Bytef*>(bytes.data() + data_at),
                               bytes.size() - data_at),
                  Z_OK);
        samples.resize(made);
        EXPECT_TRUE(samples == want) << "the inflated data are not the cells' samples";
        ImageReadOptions r;
        r.threads = threads;
        EXPECT_TRUE(read_metaimage(path, r) == images[k]);
        if (first.empty()) first = bytes;
        EXPECT_TRUE(bytes == first) << "the bytes depend on threads or slabs";
        EXPECT_TRUE(encode_metaimage(images[k], w, path) == bytes);
      }
    }
  }
}

/// The files of `dir`, temporaries included.
std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// A compressed export cut mid-stream (a file size limit of 256 KiB, met inside write(2) once the
// streamed data outgrow it; SIGXFSZ ignored, so write fails with EFBIG) throws an error naming
// the file, leaves no temporary file, and the file that was there before is untouched.
TEST(Volume, CompressedExportCutMidWriteLeavesTheOldFile) {
  std::mt19937_64 rng = rng_for(14);
  const TempDir tmp("cedar_volume");
  const AnyImage small(random_image<Cdr<3>>(rng, 127));
  const AnyImage big(noisy_cdr(rng, Index<3>{64, 64, 64}, 32767));  // 0.5 MB of zlib
  for (const char* name : {"a.mha", "a.nrrd"}) {
    SCOPED_TRACE(seed_note() + ", " + name);
    const std::string path = tmp.file(name);
    ImageWriteOptions w;
    w.compress = true;
    const bool nrrd = std::string(name) == "a.nrrd";
    nrrd ? write_nrrd(path, small, w) : write_metaimage(path, small, w);
    const std::vector<std::byte> before = file_bytes(path);
    const std::vector<std::string> files = names_in(tmp.path);
    rlimit old{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
    void (*old_handler)(int) = ::signal(SIGXFSZ, SIG_IGN);
    rlimit cut = old;
    cut.rlim_cur = 256 * 1024;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &cut), 0);
    std::string error;
    try {
      nrrd ? write_nrrd(path, big, w) : write_metaimage(path, big, w);
    } catch (const Error& e) {
      error = e.what();
    }
    ::setrlimit(RLIMIT_FSIZE, &old);
    ::signal(SIGXFSZ, old_handler);
    EXPECT_EQ(error.rfind(path + ": ", 0), 0u) << "'" << error << "'";
    EXPECT_NE(error.find("File too large"), std::string::npos) << error;
    EXPECT_TRUE(file_bytes(path) == before) << "the old file was changed";
    EXPECT_EQ(names_in(tmp.path), files) << "a temporary file was left";
  }
}

/// All the bytes a reader of the FIFO `fifo` gets while `write` writes it (run in a thread that
/// opens the FIFO for reading; if `write` throws before opening it, the FIFO is opened for writing
/// here and closed, so that the reader sees an end and the error is passed on).
template <class Write>
std::vector<std::byte> read_fifo_while(const std::string& fifo, Write write) {
  std::vector<std::byte> got;
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    std::byte buf[65536];
    for (ssize_t r; (r = ::read(fd, buf, sizeof buf)) != 0;) {
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) break;
      got.insert(got.end(), buf, buf + r);
    }
    ::close(fd);
  });
  try {
    write();
  } catch (...) {
    if (const int fd = ::open(fifo.c_str(), O_WRONLY | O_CLOEXEC); fd >= 0) ::close(fd);
    reader.join();
    throw;
  }
  reader.join();
  return got;
}

// A compressed .mha to an output that cannot be seeked (a FIFO, like -o /dev/stdout on a pipe):
// the header's CompressedDataSize is filled in after the data, so the writer keeps the file in
// memory and writes it whole; the reader gets the very bytes of the regular file, the FIFO stays
// a FIFO and no temporary file is left — for a small image and one whose zlib stream is longer
// than the Deflater's buffer.
TEST(Volume, CompressedMhaToAFifoIsTheRegularFilesBytes) {
  std::mt19937_64 rng = rng_for(15);
  const TempDir tmp("cedar_volume");
  const std::string regular = tmp.file("a.mha"), fifo = tmp.file("pipe.mha");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::vector<AnyImage> images = {AnyImage(random_image<Cdr<3>>(rng, 127)),
                                        AnyImage(noisy_cdr(rng, Index<3>{85, 87, 89}, 32767))};
  for (std::size_t k = 0; k < images.size(); ++k) {
    SCOPED_TRACE(seed_note() + ", image " + std::to_string(k));
    ImageWriteOptions w;
    w.compress = true;
    write_metaimage(regular, images[k], w);
    const std::vector<std::byte> want = file_bytes(regular);
    const std::vector<std::byte> got =
        read_fifo_while(fifo, [&] { write_metaimage(fifo, images[k], w); });
    EXPECT_EQ(got.size(), want.size());
    EXPECT_TRUE(got == want) << "the FIFO's bytes are not the regular file's";
    struct stat st {};
    ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
    EXPECT_EQ(names_in(tmp.path), (std::vector<std::string>{"a.mha", "pipe.mha"}));
  }
}

/// A CDR of `size` cells, all at the surround m = 127 (int8 samples), its NRRD export and the
/// offset of the export's samples, for tests that plant bad samples.
struct Int8Export {
  Cdr<3> image;
  std::vector<std::byte> nrrd;
  std::size_t data = 0;
};

Int8Export int8_export(const Index<3>& size) {
  Int8Export ex;
  ex.image.frame = Frame<3>::make(0.5, Vec<3>{0, 0, 0}, size);
  ex.image.quant = Quant::make(0.5 / 127, 127, 8);
  ex.image.surround = 127;
  ex.image.grid = Grid<3>(size, Grid<3>::width_for(127), 127);
  ex.nrrd = encode_nrrd(AnyImage(ex.image));
  const std::string text(reinterpret_cast<const char*>(ex.nrrd.data()), ex.nrrd.size());
  ex.data = text.find("\n\n") + 2;
  EXPECT_EQ(ex.nrrd.size() - ex.data, static_cast<std::size_t>(size[0] * size[1] * size[2]));
  return ex;
}

/// decode_nrrd of `bytes` (named x.nrrd) on `threads` threads fails with a message holding `want`.
void expect_decode_error(const std::vector<std::byte>& bytes, int threads,
                         const std::string& want) {
  ImageReadOptions r;
  r.threads = threads;
  try {
    (void)decode_nrrd(bytes, "x.nrrd", r);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
  }
}

TEST(Volume, ImportNamesTheFirstBadSampleForAnyThreads) {
  // A CDR export (int8 samples) with two out-of-range samples in different parallel blocks:
  // the message names the first, on 1, 2 and 3 threads.
  const Int8Export ex = int8_export({200, 200, 5});
  const Cdr<3>& im = ex.image;
  const std::vector<std::byte>& good = ex.nrrd;
  const std::size_t data = ex.data;
  std::vector<std::byte> bad = good;
  bad[data + 150000] = std::byte{0x80};  // -128
  bad[data + 70001] = std::byte{0x80};
  for (const int threads : {1, 2, 3}) {
    expect_decode_error(bad, threads, "x.nrrd: sample 70001 (cell (1, 150, 1)): -128 is outside");
    ImageReadOptions r;
    r.threads = threads;
    EXPECT_TRUE(decode_nrrd(good, "x.nrrd", r) == AnyImage(im));
  }
}

// ---- streamed import (image_of of a SampleSource) -------------------------------------------

/// The test's slab size for the readers, restored when it ends.
struct ReadSlabCells {
  explicit ReadSlabCells(std::int64_t cells) { io_detail::test_read_slab_cells = cells; }
  ~ReadSlabCells() { io_detail::test_read_slab_cells = 0; }
};

/// The native (.cedar) bytes of an image: they depend on its tiling (which tiles and chunks are
/// stored uniform), not only on its values.
std::vector<std::byte> native_bytes(const AnyImage& image) {
  return std::visit([](const auto& im) { return encode_native(im); }, image);
}

// A reader builds its grid slab by slab (whole tile layers, within a chunk layer or whole chunk
// layers) straight into the chunks: for slabs of one tile layer (8 planes), 16 and 32 planes,
// whole chunk layers and the default, on 1, 2 and 3 threads, every file (.nrrd raw and gzip, .mha,
// .mhd) of random images of every dimension and kind reads back as the image (cell by cell), with
// the native bytes of the in-memory read of one slab holding the whole volume.
TEST(Volume, ReadersGiveTheSameImageForAnySlabAndThreads) {
  namespace fs = std::filesystem;
  std::mt19937_64 rng = rng_for(12);
  const TempDir tmp("cedar_volume");
  const fs::path& dir = tmp.path;
  const std::vector<AnyImage> images = {
      AnyImage(random_image<Cdr<3>>(rng, 127)), AnyImage(random_image<Tir<2>>(rng, 1)),
      AnyImage(random_image<Bir<1>>(rng, 1)), AnyImage(random_image<Cdr<4>>(rng, 32767)),
      AnyImage(random_image<Cdr<2>>(rng, 100000))};
  for (std::size_t k = 0; k < images.size(); ++k) {
    for (const bool gzip : {false, true}) {
      ImageWriteOptions w;
      w.compress = gzip;
      write_volumes(dir, images[k], w);
      const std::vector<std::byte> nrrd = file_bytes(dir / "a.nrrd");
      std::vector<std::byte> reference;
      {
        const ReadSlabCells whole(std::int64_t{1} << 40);  // one slab: the whole volume
        const AnyImage one = decode_nrrd(nrrd, "a.nrrd");
        ASSERT_TRUE(one == images[k]) << seed_note() << ", image " << k;
        reference = native_bytes(one);
      }
      for (const std::int64_t slab : {std::int64_t{0}, std::int64_t{1}, std::int64_t{300},
                                      std::int64_t{5000}, std::int64_t{100000}}) {
        for (const int threads : {1, 2, 3}) {
          SCOPED_TRACE(seed_note() + ", image " + std::to_string(k) + (gzip ? " gzip" : " raw") +
                       ", slab cells " + std::to_string(slab) + ", threads " +
                       std::to_string(threads));
          const ReadSlabCells slabs(slab);
          ImageReadOptions r;
          r.threads = threads;
          for (const AnyImage& got :
               {read_nrrd((dir / "a.nrrd").string(), r), decode_nrrd(nrrd, "a.nrrd", r),
                read_metaimage((dir / "a.mha").string(), r),
                read_metaimage((dir / "a.mhd").string(), r)}) {
            EXPECT_TRUE(got == images[k]);
            EXPECT_TRUE(native_bytes(got) == reference);
          }
        }
      }
      fs::remove(dir / (gzip ? "a.zraw" : "a.raw"));
    }
  }
}

/// A foreign NRRD (no cedar keys) of uint8 samples, axis 0 fastest.
std::vector<std::byte> foreign_nrrd(const Index<3>& size, const std::vector<std::uint8_t>& s) {
  std::string text = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: " + std::to_string(size[0]) +
                     " " + std::to_string(size[1]) + " " + std::to_string(size[2]) +
                     "\nencoding: raw\n\n";
  std::vector<std::byte> out(text.size() + s.size());
  std::memcpy(out.data(), text.data(), text.size());
  std::memcpy(out.data() + text.size(), s.data(), s.size());
  return out;
}

// A foreign label volume learns its surround only at its last sample (inside when every border
// sample is): the reader builds with the outside fill and rebuilds the edge chunks when the
// border is all inside. Checked against the samples cell by cell, and — for the tiling — against
// the cedar export of the result read back (whose surround is known before the first sample), on
// slabs of 8 planes to whole volumes and 1 to 3 threads.
TEST(Volume, ForeignSurroundLearntAtTheEndGivesTheDirectBuild) {
  std::mt19937_64 rng = rng_for(13);
  for (int trial = 0; trial < 4; ++trial) {
    std::uniform_int_distribution<std::int64_t> side(1, 150);
    const Index<3> size{side(rng), side(rng) % 90 + 1, side(rng) % 20 + 1};
    const bool border_inside = trial % 2 == 0;
    std::vector<std::uint8_t> s(static_cast<std::size_t>(size[0] * size[1] * size[2]));
    std::bernoulli_distribution coin(0.3);
    std::size_t k = 0;
    for (std::int64_t z = 0; z < size[2]; ++z)
      for (std::int64_t y = 0; y < size[1]; ++y)
        for (std::int64_t x = 0; x < size[0]; ++x, ++k) {
          const bool border = x == 0 || y == 0 || z == 0 || x == size[0] - 1 || y == size[1] - 1 ||
                              z == size[2] - 1;
          // Samples random in the box [1, 40)^3 (inside the first chunk) and, when the border is
          // inside, non-zero (1..255) everywhere else, so that whole edge chunks are inside (the
          // fill decides whether they collapse to one value); random everywhere else.
          const bool core = x >= 1 && y >= 1 && z >= 1 && x < 40 && y < 40 && z < 40;
          s[k] = (border || !core) && border_inside
                     ? static_cast<std::uint8_t>(1 + rng() % 255)
                     : (coin(rng) ? static_cast<std::uint8_t>(rng() % 256) : 0);
        }
    const std::vector<std::byte> file = foreign_nrrd(size, s);
    for (const std::int64_t slab : {std::int64_t{1}, std::int64_t{20000}, std::int64_t{0}}) {
      for (const int threads : {1, 3}) {
        SCOPED_TRACE(seed_note() + ", trial " + std::to_string(trial) + ", size " +
                     std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" +
                     std::to_string(size[2]) + ", slab " + std::to_string(slab) + ", threads " +
                     std::to_string(threads));
        const ReadSlabCells slabs(slab);
        ImageReadOptions r;
        r.threads = threads;
        const AnyImage got = decode_nrrd(file, "f.nrrd", r);
        ASSERT_TRUE(std::holds_alternative<Bir<3>>(got));
        const Bir<3>& b = std::get<Bir<3>>(got);
        bool all_inside = true;
        k = 0;
        for (std::int64_t z = 0; z < size[2]; ++z)
          for (std::int64_t y = 0; y < size[1]; ++y)
            for (std::int64_t x = 0; x < size[0]; ++x, ++k) {
              const bool border = x == 0 || y == 0 || z == 0 || x == size[0] - 1 ||
                                  y == size[1] - 1 || z == size[2] - 1;
              if (border && s[k] == 0) all_inside = false;
              ASSERT_EQ(b.grid.get(Index<3>{x, y, z}), s[k] != 0 ? 1 : 0)
                  << x << " " << y << " " << z;
            }
        EXPECT_EQ(all_inside, border_inside || s.size() == 0);
        EXPECT_EQ(b.surround, all_inside ? 1 : 0);
        const AnyImage direct = decode_nrrd(encode_nrrd(got), "again.nrrd", r);
        EXPECT_TRUE(native_bytes(direct) == native_bytes(got));
        // The same chunks stored as one value, the same memory.
        const Grid<3>& g = std::get<Bir<3>>(direct).grid;
        EXPECT_EQ(g.memory_bytes(), b.grid.memory_bytes());
        for (std::int64_t c = 0; c < g.chunk_count(); ++c) {
          const Index<3> per = g.chunk_counts();
          const Index<3> ci{c % per[0], c / per[0] % per[1], c / (per[0] * per[1])};
          std::int32_t v1 = 0, v2 = 0;
          const bool u1 = g.chunk_uniform(ci, v1), u2 = b.grid.chunk_uniform(ci, v2);
          EXPECT_EQ(u1, u2) << "chunk " << c;
          if (u1 && u2) {
            EXPECT_EQ(v1, v2) << "chunk " << c;
          }
        }
      }
    }
  }
}

// The first bad sample is named when the bad ones lie in different slabs, in one slab, and in
// different parallel blocks of one slab, on 1, 2 and 3 threads.
TEST(Volume, StreamedImportNamesTheFirstBadSample) {
  const Int8Export ex = int8_export({100, 50, 40});
  const std::vector<std::byte>& good = ex.nrrd;
  const std::size_t data = ex.data;
  // Slabs of 8 planes (40000 cells) with 1 slab cell; the default slab holds the volume.
  const std::vector<std::pair<std::size_t, std::size_t>> pairs = {
      {170001, 30002}, {30002, 170001}, {30002, 39999}, {100, 5}};
  for (const auto& [a, b] : pairs) {
    std::vector<std::byte> bad = good;
    bad[data + a] = std::byte{0x80};
    bad[data + b] = std::byte{0x80};
    const std::size_t first = std::min(a, b);
    const std::string want = "x.nrrd: sample " + std::to_string(first) + " (cell (" +
                             std::to_string(first % 100) + ", " + std::to_string(first / 100 % 50) +
                             ", " + std::to_string(first / 5000) + ")): -128 is outside";
    for (const std::int64_t slab : {std::int64_t{1}, std::int64_t{0}}) {
      for (const int threads : {1, 2, 3}) {
        const ReadSlabCells slabs(slab);
        expect_decode_error(bad, threads, want);
      }
    }
  }
}

// Hostile files: a header that claims far more samples than the body holds is refused from the
// file's size (raw) or the most gzip can expand to, before anything of that size is allocated,
// and a gzip body that ends early, or goes on, is refused as it is inflated — read from a file,
// whose bytes are never read whole.
TEST(Volume, ShortAndLongBodiesAreRefusedFromTheFile) {
  namespace fs = std::filesystem;
  const TempDir tmp("cedar_volume");
  const fs::path& dir = tmp.path;
  const auto write = [&](const std::string& name, const std::string& header,
                         std::span<const std::byte> body) {
    // (Not memcpy: the empty header of a data file would pass it the null data() of an empty
    // vector, which UBSan rejects.)
    const auto* h = reinterpret_cast<const std::byte*>(header.data());
    std::vector<std::byte> bytes(h, h + header.size());
    bytes.insert(bytes.end(), body.begin(), body.end());
    write_file((dir / name).string(), bytes);
    return (dir / name).string();
  };
  const auto error_of = [](const auto& f) {
    try {
      (void)f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // A read of `path` (read_nrrd or read_metaimage) fails with a message that holds `want`.
  const auto expect_error = [&](bool meta, const std::string& path, const std::string& want) {
    const std::string got = error_of([&] { return meta ? read_metaimage(path) : read_nrrd(path); });
    EXPECT_NE(got.find(want), std::string::npos) << got;
  };
  const std::string nrrd = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8000 8000 8000\n";
  const std::vector<std::byte> ten(10, std::byte{1});
  std::string p = write("raw.nrrd", nrrd + "encoding: raw\n\n", ten);
  expect_error(false, p,
               "raw.nrrd: sizes: the header declares 512000000000 bytes of data, the "
               "file holds 10");
  p = write("gz.nrrd", nrrd + "encoding: gzip\n\n", ten);
  expect_error(false, p,
               "gz.nrrd: sizes: the header declares 512000000000 bytes of data, more "
               "than 10 bytes of gzip can hold");
  // A gzip stream of 1 MB of random bytes: claimed as 3 MB it decodes to too little, as 0.5 MB
  // to too much, cut in half it ends early; with a byte after it, that byte is named.
  std::mt19937_64 rng = rng_for(14);
  std::vector<std::byte> zeros(1000000);
  for (std::byte& b : zeros) b = static_cast<std::byte>(rng() & 0xff);
  std::vector<std::byte> z = io_detail::deflate_bytes(zeros, true);
  const std::string mb3 = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100 100 300\n";
  p = write("short.nrrd", mb3 + "encoding: gzip\n\n", z);
  expect_error(false, p,
               "short.nrrd: encoding: the compressed data decode to 1000000 bytes, the "
               "header declares 3000000");
  const std::string mb1 = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100 100 100\n";
  const std::span<const std::byte> half(z.data(), z.size() / 2);
  p = write("cut.nrrd", mb1 + "encoding: gzip\n\n", half);
  expect_error(false, p, "cut.nrrd: encoding: the compressed data end early (");
  const std::string kb500 = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100 100 50\n";
  p = write("long.nrrd", kb500 + "encoding: gzip\n\n", z);
  expect_error(false, p,
               "long.nrrd: encoding: the compressed data decode to more than the 500000 "
               "bytes the header declares");
  std::vector<std::byte> trailing = z;
  trailing.push_back(std::byte{7});
  p = write("trailing.nrrd", mb1 + "encoding: gzip\n\n", trailing);
  expect_error(false, p,
               "trailing.nrrd: encoding: 1 bytes follow the end of the compressed stream");
  p = write("ok.nrrd", mb1 + "encoding: gzip\n\n", z);
  EXPECT_EQ(error_of([&] { return read_nrrd(p); }), "accepted");
  // MetaImage: the same from the header's file and from a data file.
  const std::string mha =
      "ObjectType = Image\nNDims = 3\nDimSize = 8000 8000 8000\n"
      "ElementType = MET_UCHAR\nElementSpacing = 1 1 1\n";
  p = write("raw.mha", mha + "ElementDataFile = LOCAL\n", ten);
  expect_error(true, p,
               "raw.mha: DimSize: the header declares 512000000000 bytes of data, the "
               "file holds 10");
  (void)write("d.raw", "", ten);
  p = write("d.mhd", mha + "ElementDataFile = d.raw\n", {});
  expect_error(true, p,
               "d.mhd: DimSize: the header declares 512000000000 bytes of data, " +
                   (dir / "d.raw").string() + " holds 10");
  const std::string mha3 =
      "ObjectType = Image\nNDims = 3\nDimSize = 100 100 300\n"
      "ElementType = MET_UCHAR\nElementSpacing = 1 1 1\nCompressedData = True\n";
  std::vector<std::byte> zl = io_detail::deflate_bytes(zeros, false);
  const std::span<const std::byte> zl_half(zl.data(), zl.size() / 2);
  p = write("cut.mha", mha3 + "ElementDataFile = LOCAL\n", zl_half);
  expect_error(true, p, "cut.mha: CompressedData: the compressed data end early (");
}

}  // namespace
}  // namespace cedar::test
