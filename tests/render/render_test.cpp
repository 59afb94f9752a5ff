// SPEC §8 "Pictures", §9: PNG writing and reading (src/io/png.cpp) and the pictures of
// src/render/render_image.cpp, checked against the layout and colour rules of
// include/cedar/render.hpp, the exact circle, an independent PNG chunk walker, matplotlib's PNG
// reader (when /usr/bin/python3 has it), the CLI and examples/figures.sh.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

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

TEST(RenderFigures, ScriptMakesEveryFigure) {
  const fs::path d = temp_dir("figures");
  const std::string script = std::string(CEDAR_SOURCE_DIR) + "/examples/figures.sh";
  ASSERT_EQ(run("bash " + script + " " + CEDAR_CLI_PATH + " " + d.string() + " >" +
                (d / "log").string() + " 2>&1"),
            0)
      << slurp(d / "log");
  for (const char* name : {"fig1_2", "fig1_3", "fig3_1_a", "fig3_1_b", "fig3_1_c", "fig3_2_a",
                           "fig3_2_b", "fig3_2_c", "fig6_1", "fig6_2", "fig6_3", "fig6_4",
                           "fig7_2_left", "fig7_2_right", "fig8_1_left", "fig8_1_right"}) {
    const fs::path p = d / (std::string(name) + ".png");
    ASSERT_TRUE(fs::exists(p)) << p;
    const RgbImage im = read_png(p.string());
    EXPECT_GT(im.width, 300) << p;
    EXPECT_GT(im.height, 300) << p;
    EXPECT_LT(fs::file_size(p), 200u * 1024) << p;
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace cedar::test
