// SPEC §9, issue 19 item 5: the streamed export of src/io/volume.cpp and the writers built on it.
// The samples stream_samples hands out, slab by slab on any number of threads, are checked
// against a dense array the test builds cell by cell with Grid::get (not by tiles), converted
// by the rules of docs/format.md "Interchange" written out here; the checksum against XXH64 of
// the keys and values computed here; the Deflater against zlib's one-shot deflate of the whole
// input cut at random places; and the NRRD and MetaImage writers (raw and gzip, integers and
// distances, .nrrd, .mha, .mhd) give the same bytes for 1, 2 and 3 threads and for slabs of one
// plane, a few cells and the default size.

#include <gtest/gtest.h>
#include <unistd.h>
#include <xxhash.h>
#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cedar/io/files.hpp"
#include "cedar/io/nrrd.hpp"
#include "io/volume.hpp"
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

TEST(Volume, WritersGiveTheSameBytesForAnyThreadsAndSlabs) {
  namespace fs = std::filesystem;
  std::mt19937_64 rng = rng_for(11);
  const fs::path dir =
      fs::temp_directory_path() / ("cedar_volume_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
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
            write_nrrd((dir / "a.nrrd").string(), images[k], w);
            write_metaimage((dir / "a.mha").string(), images[k], w);
            write_metaimage((dir / "a.mhd").string(), images[k], w);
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
  fs::remove_all(dir);
}

TEST(Volume, ImportNamesTheFirstBadSampleForAnyThreads) {
  // A CDR export (int8 samples) with two out-of-range samples in different parallel blocks:
  // the message names the first, on 1, 2 and 3 threads.
  Cdr<3> im;
  const Index<3> size{200, 200, 5};
  im.frame = Frame<3>::make(0.5, Vec<3>{0, 0, 0}, size);
  im.quant = Quant::make(0.5 / 127, 127, 8);
  im.surround = 127;
  im.grid = Grid<3>(size, Grid<3>::width_for(127), 127);
  const std::vector<std::byte> good = encode_nrrd(AnyImage(im));
  const std::string text(reinterpret_cast<const char*>(good.data()), good.size());
  const std::size_t data = text.find("\n\n") + 2;
  ASSERT_EQ(good.size() - data, std::size_t{200 * 200 * 5});
  std::vector<std::byte> bad = good;
  bad[data + 150000] = std::byte{0x80};  // -128
  bad[data + 70001] = std::byte{0x80};
  for (const int threads : {1, 2, 3}) {
    ImageReadOptions r;
    r.threads = threads;
    try {
      (void)decode_nrrd(bad, "x.nrrd", r);
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_NE(
          std::string(e.what()).find("x.nrrd: sample 70001 (cell (1, 150, 1)): -128 is outside"),
          std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(decode_nrrd(good, "x.nrrd", r) == AnyImage(im));
  }
}

}  // namespace
}  // namespace cedar::test
