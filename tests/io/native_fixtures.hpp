#pragma once
// Fixtures of the native-format tests (native_test.cpp, native_v2_test.cpp): random images of
// every kind with uniform chunks, uniform and dense tiles and edge chunks; scratch directories;
// whole files in and out. Include from one source file per test executable (anonymous namespace).

#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "cedar/image.hpp"

namespace cedar::test {
namespace {

namespace fixtures_fs = std::filesystem;
using Bytes = std::vector<std::byte>;

// ---- random images ------------------------------------------------------------------------------
template <int n>
Index<n> random_size(std::mt19937_64& rng) {
  constexpr std::array<std::int64_t, 5> axis_max = {0, 700, 150, 80, 40};
  constexpr std::int64_t budget = n == 1 ? 700 : n == 2 ? 12000 : 40000;
  Index<n> s;
  for (int i = 0; i < n; ++i) s[i] = 1 + static_cast<std::int64_t>(rng() % axis_max[n]);
  while (true) {
    std::int64_t cells = 1;
    for (int i = 0; i < n; ++i) cells *= s[i];
    if (cells <= budget) break;
    const int i = static_cast<int>(rng() % n);
    s[i] = std::max<std::int64_t>(1, s[i] / 2);
  }
  return s;
}

template <int n>
Frame<n> random_frame(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  const std::array<double, 4> sigmas = {1.0 / 16, 0.37, 2.5, std::ldexp(1.0 + u(rng) / 1000, -7)};
  Vec<n> origin;
  for (int i = 0; i < n; ++i) origin[i] = rng() % 4 == 0 ? 0.0 : u(rng);
  return Frame<n>::make(sigmas[rng() % 4], origin, random_size<n>(rng));
}

struct Values {
  std::int32_t lo, hi;
  std::int32_t operator()(std::mt19937_64& rng) const {
    // The extremes often, the rest uniformly.
    switch (rng() % 6) {
      case 0:
        return lo;
      case 1:
        return hi;
      default: {
        const auto span = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
        return static_cast<std::int32_t>(lo + static_cast<std::int64_t>(rng() % span));
      }
    }
  }
};

/// Random values in every tile pattern: uniform chunks, uniform tiles, dense tiles with few or
/// many distinct values; built with ChunkBuilder, then a few cells changed with Grid::set.
template <int n>
void fill_random(ImageBase<n>& im, int value_bytes, Values values, std::mt19937_64& rng) {
  im.grid = Grid<n>(im.frame.size, value_bytes, im.surround);
  Grid<n>& g = im.grid;
  constexpr int cells = Grid<n>::kTileCells;
  std::array<std::int32_t, cells> v;
  std::array<std::uint8_t, cells> mask;
  const Index<n> chunks = g.chunk_counts();
  const std::int64_t chunk_count = g.chunk_count();
  for (std::int64_t k = 0; k < chunk_count; ++k) {
    Index<n> c;
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      c[i] = rest % chunks[i];
      rest /= chunks[i];
    }
    const int style = static_cast<int>(rng() % 8);
    if (style == 0) continue;  // stays the surround
    if (style == 1) {
      g.set_chunk(c, g.chunk_builder(values(rng)));
      continue;
    }
    auto b = g.chunk_builder(values(rng));
    std::array<std::int32_t, 4> palette;
    for (auto& p : palette) p = values(rng);
    for (int tile = 0; tile < Grid<n>::kTilesPerChunk; ++tile) {
      bool in_grid = true;
      for (int i = 0; i < n; ++i)
        in_grid = in_grid && c[i] * 64 + ((tile >> (3 * i)) & 7) * 8 < im.frame.size[i];
      if (!in_grid) continue;
      const int what = static_cast<int>(rng() % 10);
      if (what < 3) {
        b.set_uniform(tile, values(rng));
        continue;
      }
      if (what < 4) continue;  // keeps the chunk's fill
      g.in_grid_mask(c, tile, mask);
      const bool few = what < 7;
      for (int cell = 0; cell < cells; ++cell)
        v[static_cast<std::size_t>(cell)] = few ? palette[rng() % 4] : values(rng);
      b.set_values(tile, v, mask);
    }
    g.set_chunk(c, std::move(b));
  }
  const int changes = static_cast<int>(rng() % 20);
  for (int k = 0; k < changes; ++k) {
    Index<n> p;
    for (int i = 0; i < n; ++i)
      p[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(im.frame.size[i]));
    g.set(p, values(rng));
  }
}

template <int n>
Bir<n> random_bir(std::mt19937_64& rng) {
  Bir<n> im;
  im.frame = random_frame<n>(rng);
  im.surround = static_cast<std::int32_t>(rng() % 2);
  fill_random<n>(im, 1, {0, 1}, rng);
  return im;
}

template <int n>
Tir<n> random_tir(std::mt19937_64& rng) {
  Tir<n> im;
  im.frame = random_frame<n>(rng);
  im.surround = rng() % 2 ? 1 : -1;
  fill_random<n>(im, 1, {-1, 1}, rng);
  return im;
}

/// m needs exactly `bits` bits, or (one time in four) fewer: b may exceed bits_for(m).
std::int64_t random_m(int bits, std::mt19937_64& rng) {
  const std::int64_t hi = (std::int64_t{1} << (bits - 1)) - 1;
  const std::int64_t lo = rng() % 4 == 0 ? 1 : (std::int64_t{1} << (bits - 2));
  return lo + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(hi - lo + 1));
}

template <int n>
Cdr<n> random_cdr(int bits, std::mt19937_64& rng) {
  Cdr<n> im;
  im.frame = random_frame<n>(rng);
  std::uniform_real_distribution<double> u(0.001, 3.0);
  im.quant = Quant::make(u(rng), random_m(bits, rng), bits);
  const std::int32_t m = im.quant.m;
  im.surround = rng() % 2 ? m : -m;
  fill_random<n>(im, Grid<n>::width_for(m), {-m, m}, rng);
  return im;
}

// ---- scratch directories ------------------------------------------------------------------------
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = fixtures_fs::temp_directory_path() /
            ("cedar_native_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fixtures_fs::remove_all(path_);
    fixtures_fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fixtures_fs::permissions(path_, fixtures_fs::perms::owner_all, fixtures_fs::perm_options::add,
                             ec);
    fixtures_fs::remove_all(path_, ec);
  }
  const fixtures_fs::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::set<std::string> listing() const {
    std::set<std::string> names;
    for (const auto& e : fixtures_fs::directory_iterator(path_))
      names.insert(e.path().filename().string());
    return names;
  }

 private:
  fixtures_fs::path path_;
};

Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> chars((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  Bytes b(chars.size());
  std::memcpy(b.data(), chars.data(), chars.size());
  return b;
}

void write_bytes(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

}  // namespace
}  // namespace cedar::test
