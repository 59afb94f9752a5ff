// SPEC §8 "Pictures", §9: PNG writing and reading (src/io/png.cpp) and the pictures of
// src/render/render_image.cpp, checked against the layout and colour rules of
// include/cedar/render.hpp, the exact circle, an independent PNG chunk walker, matplotlib's PNG
// reader (when /usr/bin/python3 has it), the CLI and examples/figures.sh.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/png.hpp"
#include "cedar/render.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("cedar_render_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// ---- an independent PNG chunk walker (no libpng, no zlib) -----------------------------------
std::uint32_t crc32_of(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}
std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
}
void put_be32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}

struct ChunkWalk {
  bool ok = false;
  std::string problem;
  std::uint32_t width = 0, height = 0;
  int depth = 0, colour = 0;
};

// Signature, IHDR first, every chunk's CRC, IEND last.
ChunkWalk walk_chunks(const std::vector<std::uint8_t>& b) {
  ChunkWalk w;
  static const std::uint8_t kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() < 8 || !std::equal(kSig, kSig + 8, b.begin())) {
    w.problem = "signature";
    return w;
  }
  std::size_t pos = 8;
  bool first = true, ended = false;
  while (pos + 12 <= b.size()) {
    const std::uint32_t len = be32(&b[pos]);
    if (pos + 12 + len > b.size()) {
      w.problem = "chunk overruns the file";
      return w;
    }
    const std::string type(reinterpret_cast<const char*>(&b[pos + 4]), 4);
    if (crc32_of(&b[pos + 4], 4 + len) != be32(&b[pos + 8 + len])) {
      w.problem = "bad CRC in " + type;
      return w;
    }
    if (first) {
      if (type != "IHDR" || len != 13) {
        w.problem = "IHDR is not first";
        return w;
      }
      w.width = be32(&b[pos + 8]);
      w.height = be32(&b[pos + 12]);
      w.depth = b[pos + 16];
      w.colour = b[pos + 17];
      first = false;
    }
    pos += 12 + len;
    if (type == "IEND") {
      ended = true;
      break;
    }
  }
  if (!ended || pos != b.size()) {
    w.problem = "no IEND at the end";
    return w;
  }
  w.ok = true;
  return w;
}

std::vector<std::uint8_t> as_u8(const std::vector<std::byte>& v) {
  std::vector<std::uint8_t> r(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) r[i] = static_cast<std::uint8_t>(v[i]);
  return r;
}
std::vector<std::byte> as_bytes(const std::vector<std::uint8_t>& v) {
  std::vector<std::byte> r(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) r[i] = static_cast<std::byte>(v[i]);
  return r;
}

RgbImage random_picture(std::mt19937_64& rng, int w, int h, int channels) {
  RgbImage im;
  im.width = w;
  im.height = h;
  im.channels = channels;
  im.pixels.resize(static_cast<std::size_t>(w * h * channels));
  for (auto& p : im.pixels) p = static_cast<std::uint8_t>(rng() & 0xFF);
  return im;
}

// ---- PNG ----------------------------------------------------------------------------------
TEST(Png, RoundTripsRgbAndDropsAlpha) {
  auto rng = rng_for(1);
  SCOPED_TRACE(seed_note());
  for (int k = 0; k < 20; ++k) {
    const int w = 1 + static_cast<int>(rng() % 70), h = 1 + static_cast<int>(rng() % 50);
    const int channels = k % 2 ? 4 : 3;
    const RgbImage im = random_picture(rng, w, h, channels);
    const std::vector<std::byte> png = encode_png(im);
    const ChunkWalk walk = walk_chunks(as_u8(png));
    ASSERT_TRUE(walk.ok) << walk.problem;
    EXPECT_EQ(walk.width, static_cast<std::uint32_t>(w));
    EXPECT_EQ(walk.height, static_cast<std::uint32_t>(h));
    EXPECT_EQ(walk.depth, 8);
    EXPECT_EQ(walk.colour, channels == 4 ? 6 : 2);
    const RgbImage back = decode_png(png, "mem");
    ASSERT_EQ(back.width, w);
    ASSERT_EQ(back.height, h);
    ASSERT_EQ(back.channels, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(back.at(x, y)[c], im.at(x, y)[c]) << x << "," << y << " w " << w << " h " << h;
    EXPECT_EQ(encode_png(im), png);  // deterministic
  }
}

TEST(Png, EncoderRejectsMalformedPictures) {
  RgbImage im = RgbImage::filled(4, 3, 1, 2, 3);
  im.pixels.pop_back();
  EXPECT_NE(message_of([&] { (void)encode_png(im, "p"); }).find("p: png: pixels holds 35 bytes"),
            std::string::npos);
  RgbImage zero;
  EXPECT_NE(message_of([&] { (void)encode_png(zero, "p"); }).find("size"), std::string::npos);
  RgbImage two = RgbImage::filled(2, 2, 0, 0, 0);
  two.channels = 2;
  EXPECT_NE(message_of([&] { (void)encode_png(two, "p"); }).find("channels"), std::string::npos);
}

TEST(Png, ReaderRejectsBrokenFilesWithClearErrors) {
  auto rng = rng_for(2);
  SCOPED_TRACE(seed_note());
  const RgbImage im = random_picture(rng, 40, 30, 3);
  const std::vector<std::uint8_t> good = as_u8(encode_png(im));
  // Not a PNG.
  EXPECT_NE(message_of([] { (void)decode_png({}, "x.png"); }).find("x.png: png: not a PNG"),
            std::string::npos);
  std::vector<std::uint8_t> bad = good;
  bad[1] = 'Q';
  EXPECT_NE(message_of([&] { (void)decode_png(as_bytes(bad), "x.png"); }).find("signature"),
            std::string::npos);
  // Every truncation fails (never a partial picture), with the source named.
  for (std::size_t cut = 8; cut < good.size(); cut += 1 + good.size() / 97) {
    const std::vector<std::uint8_t> t(good.begin(), good.begin() + static_cast<long>(cut));
    const std::string m = message_of([&] { (void)decode_png(as_bytes(t), "t.png"); });
    EXPECT_EQ(m.rfind("t.png: png: ", 0), 0u) << "cut " << cut << ": " << m;
  }
  // A flipped byte in the data breaks its CRC.
  bad = good;
  bad[good.size() / 2] ^= 0x40;
  EXPECT_EQ(message_of([&] { (void)decode_png(as_bytes(bad), "c.png"); }).rfind("c.png: png: ", 0),
            0u);
  // A header claiming a huge picture in a small file is refused before the pixels are allocated.
  for (const auto& [w, h] : std::vector<std::pair<std::uint32_t, std::uint32_t>>{
           {30000, 30000}, {40000, 10}, {8000, 8000}}) {
    bad = good;
    put_be32(&bad[16], w);
    put_be32(&bad[20], h);
    put_be32(&bad[29], crc32_of(&bad[12], 17));
    ASSERT_TRUE(walk_chunks(bad).ok);
    const std::string m = message_of([&] { (void)decode_png(as_bytes(bad), "h.png"); });
    EXPECT_EQ(m.rfind("h.png: png: ", 0), 0u) << m;
    EXPECT_TRUE(m.find("large") != std::string::npos || m.find("width") != std::string::npos ||
                m.find("height") != std::string::npos)
        << w << " x " << h << ": " << m;
  }
  // Files: a missing file and a directory.
  EXPECT_NE(message_of([] { (void)read_png("/nonexistent/a.png"); }).find("/nonexistent/a.png"),
            std::string::npos);
  EXPECT_NE(message_of([] { (void)read_png("/tmp"); }).find("not a regular file"),
            std::string::npos);
}

TEST(Png, WriterIsAtomicAndNamesThePath) {
  const fs::path d = temp_dir("atomic");
  const RgbImage im = RgbImage::filled(5, 5, 9, 8, 7);
  write_png((d / "a.png").string(), im);
  const RgbImage back = read_png((d / "a.png").string());
  EXPECT_EQ(back.pixels, im.pixels);
  const std::string m = message_of([&] { write_png((d / "no" / "b.png").string(), im); });
  EXPECT_NE(m.find((d / "no" / "b.png").string()), std::string::npos) << m;
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(d)) entries += e.is_regular_file();
  EXPECT_EQ(entries, 1u);  // no temporary left behind
  fs::remove_all(d);
}

// ---- images built by hand -----------------------------------------------------------------
Cdr<2> hand_cdr(std::int64_t nx, std::int64_t ny, std::int32_t m) {
  Cdr<2> k;
  k.frame = Frame<2>::make(0.5, Vec<2>{{1.0, -2.0}}, Index<2>{{nx, ny}});
  k.quant = Quant::make(0.01, m, Quant::bits_for(m));
  k.grid = Grid<2>(k.frame.size, Grid<2>::width_for(m), m);
  k.surround = m;
  return k;
}

// The centre pixel of cell (i, j) by the layout of render.hpp (y axis up).
std::array<int, 2> cell_centre_pixel(std::int64_t i, std::int64_t j, std::int64_t ny, int px) {
  return {kMarginLeft + static_cast<int>(i) * px + px / 2,
          kMarginTop + static_cast<int>(ny - 1 - j) * px + px / 2};
}
Rgb pixel(const RgbImage& im, std::array<int, 2> xy) {
  const std::uint8_t* p = im.at(xy[0], xy[1]);
  return {p[0], p[1], p[2]};
}
int brightness(Rgb c) {
  return c.r + c.g + c.b;
}

TEST(Render, SizeFollowsTheLayout) {
  for (const auto& [nx, ny, px] : std::vector<std::array<int, 3>>{
           {16, 16, 50}, {7, 3, 10}, {3, 40, 4}, {64, 64, 12}, {1, 1, 8}}) {
    const Cdr<2> k = hand_cdr(nx, ny, 5);
    RenderOptions o;
    o.cell_px = px;
    const RgbImage im = render<2>(k, o);
    EXPECT_EQ(im.width, kMarginLeft + nx * px + 1 + kBarGap + kBarWidth + kBarLabels);
    EXPECT_EQ(im.height, std::max(kMarginTop + ny * px + 1 + kMarginBottom, kMinHeight));
    EXPECT_EQ(im.channels, 3);
  }
  // Default P: about 800 pixels across, at least 4.
  EXPECT_EQ(default_cell_px(16, 16), 50);
  EXPECT_EQ(default_cell_px(64, 64), 13);
  EXPECT_EQ(default_cell_px(1000, 10), 4);
  const RgbImage im = render<2>(hand_cdr(32, 32, 5));
  EXPECT_EQ(im.width, kMarginLeft + 32 * 25 + 1 + kBarGap + kBarWidth + kBarLabels);
}

TEST(Render, CdrColoursAtKnownCells) {
  const std::int32_t m = 127;
  Cdr<2> k = hand_cdr(6, 4, m);
  // Known cells: (0,0) = 0, (1,0) = −m, (2,0) = +m, (3,0) = −60, (4,0) = +60, (5,0) = −1,
  // (0,3) = +1, (5,3) = −126; the rest +m.
  const std::vector<std::pair<Index<2>, std::int32_t>> cells = {
      {{{0, 0}}, 0},  {{{1, 0}}, -m}, {{{2, 0}}, m}, {{{3, 0}}, -60},
      {{{4, 0}}, 60}, {{{5, 0}}, -1}, {{{0, 3}}, 1}, {{{5, 3}}, -126}};
  for (const auto& [p, u] : cells) k.grid.set(p, u);
  RenderOptions o;
  o.cell_px = 12;
  const RgbImage im = render<2>(k, o);
  const auto at = [&](std::int64_t i, std::int64_t j) {
    return pixel(im, cell_centre_pixel(i, j, 4, 12));
  };
  EXPECT_EQ(at(0, 0), (Rgb{255, 255, 255}));  // u = 0: white (the 0-colour)
  EXPECT_EQ(at(0, 0), kCdrZero);
  EXPECT_EQ(at(1, 0), kCdrSaturatedInside);
  EXPECT_EQ(at(2, 0), kCdrSaturatedOutside);
  EXPECT_EQ(at(1, 1), kCdrSaturatedOutside);  // untouched cells hold +m
  // Sides: inside blue-dominant, outside red-dominant, deeper with |u|.
  for (const auto& [i, j] : std::vector<std::array<int, 2>>{{3, 0}, {5, 0}, {5, 3}}) {
    const Rgb c = at(i, j);
    EXPECT_GT(c.b, c.r) << i << "," << j;
  }
  for (const auto& [i, j] : std::vector<std::array<int, 2>>{{4, 0}, {0, 3}}) {
    const Rgb c = at(i, j);
    EXPECT_GT(c.r, c.b) << i << "," << j;
  }
  EXPECT_LT(brightness(at(3, 0)), brightness(at(5, 0)));
  EXPECT_LT(brightness(at(4, 0)), brightness(at(0, 3)));
  // y axis up: cell row 0 is at the bottom; the picture's top row of cells is row 3.
  EXPECT_EQ(pixel(im, {kMarginLeft + 6, kMarginTop + 6}), at(0, 3));
  EXPECT_EQ(pixel(im, {kMarginLeft + 6, kMarginTop + 3 * 12 + 6}), at(0, 0));
  // The saturated marks are reached by no unsaturated value: every |u| < m is at least 40
  // (sum of channel differences) away from both.
  const auto l1 = [](Rgb a, Rgb b) {
    return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b);
  };
  for (std::int32_t u = -m + 1; u < m; ++u) {
    EXPECT_GE(l1(cdr_colour(u, m), kCdrSaturatedInside), 40) << u;
    EXPECT_GE(l1(cdr_colour(u, m), kCdrSaturatedOutside), 40) << u;
  }
  EXPECT_EQ(cdr_colour(m, m), kCdrSaturatedOutside);
  EXPECT_EQ(cdr_colour(-m, m), kCdrSaturatedInside);
  // Deterministic.
  EXPECT_EQ(render<2>(k, o).pixels, im.pixels);
}

TEST(Render, TirAndBirColours) {
  Tir<2> t;
  t.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{3, 2}});
  t.grid = Grid<2>(t.frame.size, 1, 1);
  t.surround = 1;
  t.grid.set(Index<2>{{0, 0}}, -1);
  t.grid.set(Index<2>{{1, 0}}, 0);
  RenderOptions o;
  o.cell_px = 9;
  const RgbImage ti = render<2>(t, o);
  EXPECT_EQ(pixel(ti, cell_centre_pixel(0, 0, 2, 9)), kTirInside);
  EXPECT_EQ(pixel(ti, cell_centre_pixel(1, 0, 2, 9)), kTirBoundary);
  EXPECT_EQ(pixel(ti, cell_centre_pixel(2, 0, 2, 9)), kTirOutside);
  EXPECT_EQ(pixel(ti, cell_centre_pixel(0, 1, 2, 9)), kTirOutside);
  EXPECT_NE(kTirInside, kTirBoundary);
  EXPECT_NE(kTirBoundary, kTirOutside);
  EXPECT_NE(kTirInside, kTirOutside);

  Bir<2> b;
  b.frame = t.frame;
  b.grid = Grid<2>(b.frame.size, 1, 0);
  b.grid.set(Index<2>{{2, 1}}, 1);
  const RgbImage bi = render<2>(b, o);
  EXPECT_EQ(pixel(bi, cell_centre_pixel(2, 1, 2, 9)), kBirInterior);
  EXPECT_EQ(pixel(bi, cell_centre_pixel(0, 0, 2, 9)), kBirExterior);
  EXPECT_EQ(pixel(bi, cell_centre_pixel(2, 0, 2, 9)), kBirExterior);
  // Grid lines: the plot's left border column is drawn, a cell's centre is not.
  EXPECT_EQ(pixel(bi, {kMarginLeft, kMarginTop + 4}), kGridLine);
}

// ---- the boundary -------------------------------------------------------------------------
bool greenish(Rgb c) {
  return c.g > c.r + 40 && c.g > c.b + 40;
}

struct GreenCount {
  std::size_t near_lit = 0, near_total = 0, far_lit = 0, lit = 0;
};

// Pixels of the plot by their world centre (render.hpp's layout) against the exact circle of
// centre (cx, cy) and radius r: near = within 0.3 pixel of it, far = more than 2.5 pixels.
GreenCount count_green(const RgbImage& im, std::int64_t nx, std::int64_t ny, int px, double sigma,
                       double x0, double y0, double cx, double cy, double r) {
  GreenCount g;
  const double s = sigma / px;
  for (int y = kMarginTop; y < kMarginTop + static_cast<int>(ny) * px + 1; ++y) {
    for (int x = kMarginLeft; x < kMarginLeft + static_cast<int>(nx) * px + 1; ++x) {
      const double wx = x0 + (x + 0.5 - kMarginLeft) * s;
      const double wy = y0 + (kMarginTop + static_cast<double>(ny) * px - (y + 0.5)) * s;
      const double d = std::abs(std::hypot(wx - cx, wy - cy) - r) / s;  // in pixels
      const bool lit = greenish(pixel(im, {x, y}));
      g.lit += lit;
      if (d < 0.3) {
        ++g.near_total;
        g.near_lit += lit;
      }
      if (d > 2.5) g.far_lit += lit;
    }
  }
  return g;
}

TEST(Render, BoundaryIsTracedNearTheTrueCircleOnly) {
  const Shape<2> disk = ball<2>(IBox<2>{{Interval(8.0), Interval(8.0)}}, Interval(5.0));
  const Frame<2> frame = Frame<2>::make(0.5, Vec<2>{}, Index<2>{{32, 32}});
  const Cdr<2> k = to_cdr<2>(disk, frame, Quant::from_delta(0.5, 8));
  RenderOptions o;
  o.cell_px = 20;
  const RgbImage im = render<2>(k, o, &disk);
  const GreenCount g = count_green(im, 32, 32, 20, 0.5, 0, 0, 8, 8, 5);
  EXPECT_GT(g.near_total, 500u);
  EXPECT_EQ(g.near_lit, g.near_total);
  EXPECT_EQ(g.far_lit, 0u);
  // The same check bites: against a circle of another radius, or without the outline.
  const GreenCount wrong = count_green(im, 32, 32, 20, 0.5, 0, 0, 8, 8, 4.5);
  EXPECT_GT(wrong.far_lit, 100u);
  const RgbImage plain = render<2>(k, o);
  EXPECT_EQ(count_green(plain, 32, 32, 20, 0.5, 0, 0, 8, 8, 5).lit, 0u);
  // Only the boundary: the disk's inside keeps the cell colours.
  EXPECT_EQ(pixel(im, cell_centre_pixel(16, 16, 32, 20)), kCdrSaturatedInside);
}

// ---- slices of 3-D images -----------------------------------------------------------------
TEST(Render, SlicePicksTheRightCells) {
  Bir<3> b;
  b.frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{5, 6, 7}});
  b.grid = Grid<3>(b.frame.size, 1, 0);
  b.grid.set(Index<3>{{2, 3, 4}}, 1);
  const int px = 8;
  struct Case {
    int axis;
    std::int64_t slice;
    std::int64_t nx, ny, i, j;  // the plane's size and where the 1-cell appears (or i = -1)
  };
  for (const Case c : {Case{2, 4, 5, 6, 2, 3}, Case{2, 3, 5, 6, -1, 0}, Case{0, 2, 6, 7, 3, 4},
                       Case{1, 3, 5, 7, 2, 4}, Case{0, 1, 6, 7, -1, 0}}) {
    SCOPED_TRACE("axis " + std::to_string(c.axis) + " slice " + std::to_string(c.slice));
    RenderOptions o;
    o.cell_px = px;
    o.axis = c.axis;
    o.slice = c.slice;
    const RgbImage im = render<3>(b, o);
    EXPECT_EQ(im.width, kMarginLeft + c.nx * px + 1 + kBarGap + kBarWidth + kBarLabels);
    std::size_t interior = 0;
    for (std::int64_t j = 0; j < c.ny; ++j) {
      for (std::int64_t i = 0; i < c.nx; ++i) {
        const bool in = pixel(im, cell_centre_pixel(i, j, c.ny, px)) == kBirInterior;
        interior += in;
        if (in) {
          EXPECT_EQ(i, c.i);
          EXPECT_EQ(j, c.j);
        }
      }
    }
    EXPECT_EQ(interior, c.i < 0 ? 0u : 1u);
  }
  // The default slice is the middle one (axis 2, N/2 = 3): the 1-cell at z = 4 is not in it.
  RenderOptions o;
  o.cell_px = px;
  const RgbImage mid = render<3>(b, o);
  o.slice = 3;
  EXPECT_EQ(render<3>(b, o).pixels, mid.pixels);
}

TEST(Render, SliceOfABallTracesItsCircle) {
  const Shape<3> ball3 =
      ball<3>(IBox<3>{{Interval(4.0), Interval(4.0), Interval(4.0)}}, Interval(3.0));
  const Frame<3> frame = Frame<3>::make(0.5, Vec<3>{}, Index<3>{{16, 16, 16}});
  const Tir<3> t = to_tir<3>(ball3, frame);
  RenderOptions o;
  o.cell_px = 24;
  o.axis = 1;
  o.slice = 11;  // plane y = 5.75: circle radius √(9 − 1.75²) in the (x, z) plane
  const RgbImage im = render<3>(t, o, &ball3);
  const double r = std::sqrt(9 - 1.75 * 1.75);
  const GreenCount g = count_green(im, 16, 16, 24, 0.5, 0, 0, 4, 4, r);
  EXPECT_GT(g.near_total, 200u);
  EXPECT_EQ(g.near_lit, g.near_total);
  EXPECT_EQ(g.far_lit, 0u);
  EXPECT_GT(count_green(im, 16, 16, 24, 0.5, 0, 0, 4, 4, 3.0).far_lit, 50u);  // the great circle
}

TEST(Render, BadArgumentsGiveClearErrors) {
  Cdr<3> k;
  k.frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{4, 5, 6}});
  k.quant = Quant::make(0.5, 3, 3);
  k.grid = Grid<3>(k.frame.size, 1, 3);
  k.surround = 3;
  RenderOptions o;
  o.axis = 3;
  EXPECT_NE(message_of([&] { (void)render<3>(k, o); }).find("render: axis: must be 0, 1 or 2"),
            std::string::npos);
  o.axis = -1;
  EXPECT_NE(message_of([&] { (void)render<3>(k, o); }).find("axis"), std::string::npos);
  o.axis = 1;
  o.slice = 5;
  EXPECT_NE(message_of([&] {
              (void)render<3>(k, o);
            }).find("render: slice: must be 0..4 along axis 1, got 5"),
            std::string::npos);
  o.slice = -1;
  EXPECT_NE(message_of([&] { (void)render<3>(k, o); }).find("slice"), std::string::npos);
  o.slice = 4;
  EXPECT_NO_THROW((void)render<3>(k, o));
  o.cell_px = 257;
  EXPECT_NE(message_of([&] { (void)render<3>(k, o); }).find("cell_px"), std::string::npos);
  Cdr<1> line;
  line.frame = Frame<1>::make(1.0, Vec<1>{}, Index<1>{{4}});
  line.quant = k.quant;
  line.grid = Grid<1>(line.frame.size, 1, 3);
  line.surround = 3;
  EXPECT_NE(message_of([&] { (void)render<1>(line); }).find("render: dimension"),
            std::string::npos);
  // A picture too large for a PNG is refused before anything is drawn.
  Bir<2> wide;
  wide.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{20000, 2}});
  wide.grid = Grid<2>(wide.frame.size, 1, 0);
  RenderOptions big;
  big.cell_px = 4;
  EXPECT_NE(message_of([&] { (void)render<2>(wide, big); }).find("cell_px"), std::string::npos);
  // ... also with the default P, and before the cells are copied out (1.6e9 cells, uniform).
  Bir<2> huge;
  huge.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{40000, 40000}});
  huge.grid = Grid<2>(huge.frame.size, 1, 0);
  EXPECT_NE(message_of([&] { (void)render<2>(huge); }).find("more than a PNG picture may have"),
            std::string::npos);
}

// ---- through the CLI, matplotlib, and figures.sh ------------------------------------------
int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(RenderCli, DrawsAndRefusesBadArguments) {
  const fs::path d = temp_dir("cli");
  const std::string cedar = CEDAR_CLI_PATH;
  const std::string disk = std::string(CEDAR_SOURCE_DIR) + "/examples/disk.json";
  const std::string ball = std::string(CEDAR_SOURCE_DIR) + "/examples/ball.json";
  const std::string quiet = " >" + (d / "out").string() + " 2>" + (d / "err").string();
  ASSERT_EQ(run(cedar + " make " + disk + " -o " + (d / "k.cedar").string() +
                " --sigma 0.5 --delta 0.5" + quiet),
            0);
  ASSERT_EQ(run(cedar + " render " + (d / "k.cedar").string() + " -o " + (d / "k.png").string() +
                " --shape " + disk + " --cell-px 10" + quiet),
            0)
      << slurp(d / "err");
  const RgbImage im = read_png((d / "k.png").string());
  EXPECT_EQ(im.width, kMarginLeft + 32 * 10 + 1 + kBarGap + kBarWidth + kBarLabels);
  // --axis on a 2-D image, a 3-D scene on a 2-D image, a bad --cell-px: errors, nothing written.
  EXPECT_EQ(run(cedar + " render " + (d / "k.cedar").string() + " -o " + (d / "bad.png").string() +
                " --axis 1" + quiet),
            1);
  EXPECT_NE(slurp(d / "err").find("--axis and --slice apply to 3-D images"), std::string::npos);
  EXPECT_EQ(run(cedar + " render " + (d / "k.cedar").string() + " -o " + (d / "bad.png").string() +
                " --shape " + ball + quiet),
            1);
  EXPECT_NE(slurp(d / "err").find("dimension"), std::string::npos) << slurp(d / "err");
  EXPECT_EQ(run(cedar + " render " + (d / "k.cedar").string() + " -o " + (d / "bad.png").string() +
                " --cell-px 0" + quiet),
            2);
  EXPECT_FALSE(fs::exists(d / "bad.png"));
  // 3-D: slice out of range.
  ASSERT_EQ(run(cedar + " make " + ball + " -o " + (d / "b.cedar").string() +
                " --kind tir --res 2" + quiet),
            0);
  EXPECT_EQ(run(cedar + " render " + (d / "b.cedar").string() + " -o " + (d / "bad.png").string() +
                " --slice 100000" + quiet),
            1);
  EXPECT_NE(slurp(d / "err").find("slice: must be 0.."), std::string::npos) << slurp(d / "err");
  EXPECT_EQ(run(cedar + " render " + (d / "b.cedar").string() + " -o " + (d / "b.png").string() +
                " --axis 0 --shape " + ball + quiet),
            0)
      << slurp(d / "err");
  EXPECT_FALSE(fs::exists(d / "bad.png"));

  // matplotlib's own PNG reader agrees on the size and on pixels (when it is installed).
  const std::string py = "/usr/bin/python3";
  if (run(py + " -c 'import matplotlib.image' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "matplotlib not available under /usr/bin/python3: independent decode skipped";
  }
  const std::string script =
      "import matplotlib.image as m, sys; a = m.imread(sys.argv[1]); "
      "print(a.shape[1], a.shape[0], *[round(float(v) * 255) for v in a[int(sys.argv[3])][int("
      "sys.argv[2])][:3]])";
  const auto [cx, cy] = cell_centre_pixel(16, 16, 32, 10);  // inside the disk: saturated inside
  ASSERT_EQ(run(py + " -c '" + script + "' " + (d / "k.png").string() + " " + std::to_string(cx) +
                " " + std::to_string(cy) + " >" + (d / "py").string()),
            0);
  const Rgb c = kCdrSaturatedInside;
  EXPECT_EQ(slurp(d / "py"), std::to_string(im.width) + " " + std::to_string(im.height) + " " +
                                 std::to_string(c.r) + " " + std::to_string(c.g) + " " +
                                 std::to_string(c.b) + "\n");
  fs::remove_all(d);
}

// ---- the seed's figures, computed independently (issue 18, item 6) ---------------------------
// Each figure of examples/figures.sh shows an image of the disk r = 5 at (8, 8) in [0, 16]²
// (examples/disk.json). Its values are computed here from the exact circle alone — BIR: centre
// inside; TIR: the closed cell inside / outside; CDR: the quantised exact distance; Alg 14's CDR
// from the exact TIR by brute-force distance to cell sets; Alg 15's TIR from the exact CDR by
// brute force over its balls — and the colour at every cell's centre pixel must be the colour
// rule's for that value (render.hpp). Cells within a quarter cell of the circle are skipped in
// outlined figures (the outline is drawn over them), and values within 1e-6 of a decision
// threshold (where the rounding of the library may decide either way) are skipped everywhere.
enum class FigureKind { bir, tir, cdr, tir_to_cdr, cdr_to_tir };
struct DiskFigure {
  const char* name;
  FigureKind kind;
  double sigma;  // of the image drawn
  double delta;  // CDR kinds (cdr_to_tir: the source CDR's, σ = 4·sigma)
  bool outline;
};

long double disk_distance(long double x, long double y) {
  return std::hypot(x - 8.0L, y - 8.0L) - 5.0L;
}
// The nearest and farthest distance from the disk's centre to the closed box [x0, x1] × [y0, y1].
std::array<long double, 2> box_reach(long double x0, long double x1, long double y0,
                                     long double y1) {
  const auto gap = [](long double lo, long double hi) {
    return std::max({lo - 8.0L, 8.0L - hi, 0.0L});
  };
  const auto far = [](long double lo, long double hi) {
    return std::max(std::abs(lo - 8.0L), std::abs(hi - 8.0L));
  };
  return {std::hypot(gap(x0, x1), gap(y0, y1)), std::hypot(far(x0, x1), far(y0, y1))};
}
bool near_integer(long double x) {
  return std::abs(x - std::round(x)) < 1e-6L;
}

// The exact TIR of the disk at σ: −1 inside, +1 outside, 0 on the boundary; 2 where undecidable.
std::vector<int> exact_tir(double sigma, std::int64_t n) {
  std::vector<int> t(static_cast<std::size_t>(n * n));
  for (std::int64_t j = 0; j < n; ++j)
    for (std::int64_t i = 0; i < n; ++i) {
      const auto [lo, hi] = box_reach(i * sigma, (i + 1) * sigma, j * sigma, (j + 1) * sigma);
      int v = hi < 5 ? -1 : lo > 5 ? 1 : 0;
      if (std::abs(hi - 5) < 1e-9L || std::abs(lo - 5) < 1e-9L) v = 2;
      t[static_cast<std::size_t>(j * n + i)] = v;
    }
  return t;
}

// The exact CDR of the disk at σ, δ, m = 127 (u = ±min(m, ⌊|d|/γ + ½⌋)), n × n cells and a ring
// of `ring` surround cells (+m) around them, indexed (j + ring)·(n + 2·ring) + i + ring. Where
// |d|/γ + ½ lies within 1e-6 of an integer N the value may be N − 1 or N: `ambiguous` is set and
// `value` holds the larger magnitude.
struct ExactCdr {
  std::int64_t n = 0, ring = 0;
  std::vector<int> value;
  std::vector<char> ambiguous;
  int at(std::int64_t i, std::int64_t j) const {
    return value[static_cast<std::size_t>((j + ring) * (n + 2 * ring) + i + ring)];
  }
  bool unsure(std::int64_t i, std::int64_t j) const {
    return ambiguous[static_cast<std::size_t>((j + ring) * (n + 2 * ring) + i + ring)] != 0;
  }
};
ExactCdr exact_cdr(double sigma, double delta, std::int64_t n, std::int64_t ring) {
  const long double gamma = static_cast<long double>(delta) / 127;
  ExactCdr k{n, ring, {}, {}};
  for (std::int64_t j = -ring; j < n + ring; ++j)
    for (std::int64_t i = -ring; i < n + ring; ++i) {
      if (i < 0 || j < 0 || i >= n || j >= n) {
        k.value.push_back(127);
        k.ambiguous.push_back(0);
        continue;
      }
      const long double d = disk_distance((i + 0.5L) * sigma, (j + 0.5L) * sigma);
      const long double q = std::abs(d) / gamma + 0.5L;
      const bool unsure = near_integer(q) || d == 0;
      const int u = static_cast<int>(std::min(127.0L, std::floor(unsure ? std::round(q) : q)));
      k.value.push_back(d < 0 ? -u : u);
      k.ambiguous.push_back(unsure ? 1 : 0);
    }
  return k;
}

// The cells whose centre pixel differs from the figure's expected picture (−1: the picture's
// size is not the layout's); `checked` counts the cells compared, `first` names the first miss.
std::int64_t disk_figure_misses(const RgbImage& im, const DiskFigure& f, std::int64_t& checked,
                                std::string& first) {
  const auto n = static_cast<std::int64_t>(std::lround(16 / f.sigma));
  const int px = default_cell_px(n, n);
  if (im.width != kMarginLeft + n * px + 1 + kBarGap + kBarWidth + kBarLabels ||
      im.height != std::max<std::int64_t>(kMarginTop + n * px + 1 + kMarginBottom, kMinHeight)) {
    first = "size " + std::to_string(im.width) + " x " + std::to_string(im.height);
    return -1;
  }
  std::vector<int> value;  // expected per cell (index j·n + i), or a marker to skip
  bool skip_marker_tir = true;
  switch (f.kind) {
    case FigureKind::bir:
      for (std::int64_t j = 0; j < n; ++j)
        for (std::int64_t i = 0; i < n; ++i)
          value.push_back(disk_distance((i + 0.5L) * f.sigma, (j + 0.5L) * f.sigma) < 0 ? 1 : 0);
      break;
    case FigureKind::tir:
      value = exact_tir(f.sigma, n);
      break;
    case FigureKind::cdr: {
      const ExactCdr k = exact_cdr(f.sigma, f.delta, n, 0);
      for (std::int64_t j = 0; j < n; ++j)
        for (std::int64_t i = 0; i < n; ++i) value.push_back(k.unsure(i, j) ? 1000 : k.at(i, j));
      skip_marker_tir = false;
      break;
    }
    case FigureKind::tir_to_cdr: {
      // SPEC §6.3 from the exact TIR at σ/4: a centre inside the open union of −1 cells (for k =
      // 4 the centre is a fine vertex: the four cells around it) gets the distance to the 0 and
      // +1 cells; symmetrically outside.
      const double fine = f.sigma / 4;
      const std::int64_t nf = 4 * n;
      const std::vector<int> t = exact_tir(fine, nf);
      const long double gamma = static_cast<long double>(f.delta) / 127;
      const auto tv = [&](std::int64_t a, std::int64_t b) {
        return a < 0 || b < 0 || a >= nf || b >= nf ? 1 : t[static_cast<std::size_t>(b * nf + a)];
      };
      for (std::int64_t j = 0; j < n; ++j)
        for (std::int64_t i = 0; i < n; ++i) {
          const std::int64_t a = 4 * i + 2, b = 4 * j + 2;  // the fine vertex at the centre
          const int around[] = {tv(a - 1, b - 1), tv(a, b - 1), tv(a - 1, b), tv(a, b)};
          if (std::find(std::begin(around), std::end(around), 2) != std::end(around)) {
            value.push_back(1000);  // a cell around the centre is undecidable
            continue;
          }
          const int s = around[0];
          if (s == 0 || std::count(std::begin(around), std::end(around), s) != 4) {
            value.push_back(0);
            continue;
          }
          // D: to the cells of the other classes; D₂: to the undecidable cells (either class).
          const long double cx = (i + 0.5L) * f.sigma, cy = (j + 0.5L) * f.sigma;
          long double d2 = 1e30L, amb2 = 1e30L;
          for (std::int64_t bb = -1; bb <= nf; ++bb)
            for (std::int64_t aa = -1; aa <= nf; ++aa) {
              const int v = tv(aa, bb);
              if (v == s) continue;
              const long double gx = std::max({aa * fine - cx, cx - (aa + 1) * fine, 0.0L});
              const long double gy = std::max({bb * fine - cy, cy - (bb + 1) * fine, 0.0L});
              (v == 2 ? amb2 : d2) = std::min(v == 2 ? amb2 : d2, gx * gx + gy * gy);
            }
          const auto quantise = [&](long double dd) {
            return static_cast<int>(std::min(127.0L, std::floor(std::sqrt(dd) / gamma + 0.5L)));
          };
          const long double q = std::sqrt(d2) / gamma + 0.5L;
          const bool unsure = near_integer(q) || quantise(std::min(d2, amb2)) != quantise(d2);
          value.push_back(unsure ? 1000 : s * quantise(d2));
        }
      skip_marker_tir = false;
      break;
    }
    case FigureKind::cdr_to_tir: {
      // SPEC §6.5 from the exact CDR at 4σ: a fine cell is −1 (+1) when its closed box lies in a
      // single interior (exterior) ball B°(ċ(q), rad(K[q])): its farthest corner is closer.
      const double coarse = 4 * f.sigma;
      const std::int64_t nc = n / 4;
      const auto ring = static_cast<std::int64_t>(std::ceil(f.delta / coarse)) + 1;
      const ExactCdr k = exact_cdr(coarse, f.delta, nc, ring);
      const long double gamma = static_cast<long double>(f.delta) / 127;
      for (std::int64_t j = 0; j < n; ++j)
        for (std::int64_t i = 0; i < n; ++i) {
          int v = 0;
          bool unsure = false;
          for (std::int64_t qj = -ring; qj < nc + ring; ++qj)
            for (std::int64_t qi = -ring; qi < nc + ring; ++qi) {
              const int u = k.at(qi, qj);
              if (u == 0) continue;
              const long double cx = (qi + 0.5L) * coarse, cy = (qj + 0.5L) * coarse;
              const long double fx =
                  std::max(std::abs(i * f.sigma - cx), std::abs((i + 1) * f.sigma - cx));
              const long double fy =
                  std::max(std::abs(j * f.sigma - cy), std::abs((j + 1) * f.sigma - cy));
              const long double far = std::hypot(fx, fy);
              const long double rad = gamma * (std::abs(u) - 0.5L);
              // An ambiguous value may be one step smaller: its ball decides only when both do.
              const long double rad_small = k.unsure(qi, qj) ? rad - gamma : rad;
              if (std::abs(far - rad) < 1e-9L || (far < rad && !(far < rad_small))) {
                unsure = true;
              } else if (far < rad) {
                v = u < 0 ? -1 : 1;
              }
            }
          value.push_back(v != 0 ? v : unsure ? 2 : 0);
        }
      break;
    }
  }
  const auto colour = [&](int v) -> Rgb {
    switch (f.kind) {
      case FigureKind::bir:
        return v == 1 ? kBirInterior : kBirExterior;
      case FigureKind::tir:
      case FigureKind::cdr_to_tir:
        return v < 0 ? kTirInside : v > 0 ? kTirOutside : kTirBoundary;
      default:
        return cdr_colour(v, 127);
    }
  };
  std::int64_t misses = 0;
  for (std::int64_t j = 0; j < n; ++j)
    for (std::int64_t i = 0; i < n; ++i) {
      const int v = value[static_cast<std::size_t>(j * n + i)];
      if ((skip_marker_tir && v == 2) || (!skip_marker_tir && v == 1000)) continue;
      const long double d = disk_distance((i + 0.5L) * f.sigma, (j + 0.5L) * f.sigma);
      if (f.outline && std::abs(d) < 0.25L * f.sigma) continue;
      ++checked;
      if (pixel(im, cell_centre_pixel(i, j, n, px)) == colour(v)) continue;
      if (misses++ == 0)
        first = "cell (" + std::to_string(i) + ", " + std::to_string(j) + "), expected value " +
                std::to_string(v);
    }
  return misses;
}

TEST(RenderFigures, ScriptMakesEveryFigure) {
  const fs::path d = temp_dir("figures");
  const std::string script = std::string(CEDAR_SOURCE_DIR) + "/examples/figures.sh";
  ASSERT_EQ(run("bash " + script + " " + CEDAR_CLI_PATH + " " + d.string() + " >" +
                (d / "log").string() + " 2>&1"),
            0)
      << slurp(d / "log");
  using K = FigureKind;
  const DiskFigure figures[] = {
      {"fig1_2", K::bir, 1, 0, true},         {"fig1_3", K::cdr, 1, 2, true},
      {"fig3_1_a", K::bir, 1, 0, true},       {"fig3_1_b", K::bir, 0.5, 0, true},
      {"fig3_1_c", K::bir, 0.25, 0, true},    {"fig3_2_a", K::tir, 1, 0, false},
      {"fig3_2_b", K::tir, 0.5, 0, false},    {"fig3_2_c", K::tir, 0.25, 0, false},
      {"fig6_1", K::cdr, 1, 1, true},         {"fig6_2", K::cdr, 0.5, 0.5, true},
      {"fig6_3", K::cdr, 0.25, 0.25, true},   {"fig6_4", K::cdr, 1, 2, true},
      {"fig7_2_left", K::tir, 0.25, 0, true}, {"fig7_2_right", K::tir_to_cdr, 1, 2, true},
      {"fig8_1_left", K::cdr, 1, 2, true},    {"fig8_1_right", K::cdr_to_tir, 0.25, 2, true},
  };
  for (const DiskFigure& f : figures) {
    const fs::path p = d / (std::string(f.name) + ".png");
    ASSERT_TRUE(fs::exists(p)) << p;
    const RgbImage im = read_png(p.string());
    EXPECT_LT(fs::file_size(p), 200u * 1024) << p;
    const auto n = static_cast<std::int64_t>(std::lround(16 / f.sigma));
    std::int64_t checked = 0;
    std::string first;
    EXPECT_EQ(disk_figure_misses(im, f, checked, first), 0) << f.name << ": " << first;
    // Most cells are checked (only those on the outline or at a threshold are left out).
    EXPECT_GT(checked, n * n * 3 / 4) << f.name;
  }
  // The comparison sees a wrong figure: fig 6.1 (δ = 1) read as δ = 2, the TIR of fig 3.2c read
  // as a BIR, fig 8.1's refined TIR read as the TIR made from the disk directly.
  const auto misses_of = [&](const char* file, const DiskFigure& as) {
    std::int64_t checked = 0;
    std::string first;
    return disk_figure_misses(read_png((d / file).string()), as, checked, first);
  };
  EXPECT_GT(misses_of("fig6_1.png", {"fig6_1 as delta 2", K::cdr, 1, 2, true}), 0);
  EXPECT_GT(misses_of("fig3_2_c.png", {"fig3_2_c as a BIR", K::bir, 0.25, 0, false}), 0);
  EXPECT_GT(misses_of("fig8_1_right.png", {"fig8_1_right as to_tir", K::tir, 0.25, 0, true}), 0);
  fs::remove_all(d);
}

}  // namespace
}  // namespace cedar::test
