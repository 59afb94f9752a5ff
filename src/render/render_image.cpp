// SPEC §3, §8 "Pictures": pictures of BIR, TIR and CDR images like the seed's 2-D figures
// (Fig 1.2, 1.3, 3.1, 3.2, 6.1–6.4, 7.2, 8.1). The layout and colours are specified in
// include/cedar/render.hpp; this file draws them. Everything is computed in one thread in a
// fixed order, so the same image gives the same pixels.

#include "cedar/io/png.hpp"
#include "cedar/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "cedar/error.hpp"

namespace cedar {
namespace {

// ---- a tiny bitmap font (5 × 7, drawn at scale 2) -----------------------------------------
struct Glyph {
  char c;
  std::array<const char*, 7> rows;
};

// clang-format off
constexpr Glyph kGlyphs[] = {
  {'0', {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
  {'1', {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
  {'2', {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
  {'3', {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
  {'4', {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
  {'5', {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
  {'6', {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
  {'7', {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
  {'8', {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
  {'9', {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
  {'-', {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
  {'+', {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
  {'.', {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
  {'a', {".....", ".....", ".###.", "....#", ".####", "#...#", ".####"}},
  {'b', {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "####."}},
  {'c', {".....", ".....", ".###.", "#....", "#....", "#...#", ".###."}},
  {'d', {"....#", "....#", ".##.#", "#..##", "#...#", "#...#", ".####"}},
  {'e', {".....", ".....", ".###.", "#...#", "#####", "#....", ".###."}},
  {'i', {"..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."}},
  {'n', {".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
  {'o', {".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."}},
  {'r', {".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."}},
  {'s', {".....", ".....", ".####", "#....", ".###.", "....#", "####."}},
  {'t', {".#...", ".#...", "####.", ".#...", ".#...", ".#..#", "..##."}},
  {'u', {".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"}},
  {'x', {".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"}},
  {'y', {".....", ".....", "#...#", "#...#", ".####", "....#", ".###."}},
};
// clang-format on

constexpr int kFontScale = 2;
constexpr int kGlyphAdvance = 6 * kFontScale;
constexpr int kGlyphHeight = 7 * kFontScale;
constexpr Rgb kText{0, 0, 0};

const Glyph* glyph(char c) noexcept {
  for (const Glyph& g : kGlyphs)
    if (g.c == c) return &g;
  return nullptr;  // a space, or a character the font lacks: drawn as a gap
}

int text_width(std::string_view s) noexcept {
  return s.empty() ? 0 : static_cast<int>(s.size()) * kGlyphAdvance - kFontScale;
}

void set_pixel(RgbImage& im, int x, int y, Rgb c) noexcept {
  if (x < 0 || y < 0 || x >= im.width || y >= im.height) return;
  std::uint8_t* p = im.at(x, y);
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

// Blends colour c over pixel (x, y) with opacity a ∈ [0, 1].
void blend_pixel(RgbImage& im, int x, int y, Rgb c, double a) noexcept {
  if (x < 0 || y < 0 || x >= im.width || y >= im.height || a <= 0) return;
  std::uint8_t* p = im.at(x, y);
  const auto mix = [a](std::uint8_t under, std::uint8_t over) {
    return static_cast<std::uint8_t>(std::lround((1 - a) * under + a * over));
  };
  p[0] = mix(p[0], c.r);
  p[1] = mix(p[1], c.g);
  p[2] = mix(p[2], c.b);
}

void fill_rect(RgbImage& im, int x0, int y0, int x1, int y1, Rgb c) noexcept {  // inclusive
  for (int y = std::max(y0, 0); y <= std::min(y1, im.height - 1); ++y)
    for (int x = std::max(x0, 0); x <= std::min(x1, im.width - 1); ++x) set_pixel(im, x, y, c);
}

// Text with its top-left corner at (x, y).
void draw_text(RgbImage& im, int x, int y, std::string_view s) noexcept {
  for (const char ch : s) {
    if (const Glyph* g = glyph(ch)) {
      for (int r = 0; r < 7; ++r)
        for (int col = 0; col < 5; ++col)
          if (g->rows[static_cast<std::size_t>(r)][col] == '#')
            fill_rect(im, x + col * kFontScale, y + r * kFontScale, x + col * kFontScale + 1,
                      y + r * kFontScale + 1, kText);
    }
    x += kGlyphAdvance;
  }
}

// A tick label: up to 4 significant digits, no "-0", no exponent for the ranges drawn here.
std::string label(double v) {
  if (std::abs(v) < 1e-12) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// ---- colours ------------------------------------------------------------------------------
Rgb lerp(Rgb a, Rgb b, double t) noexcept {
  const auto l = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround(x + (y - x) * t));
  };
  return {l(a.r, b.r), l(a.g, b.g), l(a.b, b.b)};
}

// The unsaturated map: t ∈ [−1, 1], white at 0 (ColorBrewer Blues / Reds stops).
Rgb diverging(double t) noexcept {
  static constexpr std::array<Rgb, 4> kInside = {Rgb{255, 255, 255}, Rgb{198, 219, 239},
                                                 Rgb{107, 174, 214}, Rgb{33, 113, 181}};
  static constexpr std::array<Rgb, 4> kOutside = {Rgb{255, 255, 255}, Rgb{252, 187, 161},
                                                  Rgb{251, 106, 74}, Rgb{203, 24, 29}};
  const auto& stops = t < 0 ? kInside : kOutside;
  const double s = std::min(std::abs(t), 1.0) * 3;
  const int k = std::min(static_cast<int>(s), 2);
  return lerp(stops[static_cast<std::size_t>(k)], stops[static_cast<std::size_t>(k + 1)], s - k);
}

// ---- the plane to draw --------------------------------------------------------------------
struct Plane {
  std::int64_t nx = 0, ny = 0;
  std::vector<std::int32_t> values;  // j · nx + i
  double sigma = 1;
  double x0 = 0, y0 = 0;  // world coordinates of the plane's corner
  int axis_x = 0, axis_y = 1;
  std::function<double(double, double)> distance;              // empty: no shape
  std::function<Interval(Interval, Interval)> distance_range;  // the interval tape
};

// ---- drawing ------------------------------------------------------------------------------
struct Layout {
  int cell_px = 0;
  int plot_w = 0, plot_h = 0;  // nx·P + 1, ny·P + 1
  int bar_x = 0, bar_h = 0;
  int width = 0, height = 0;
};

Layout layout_for(const Plane& p, const RenderOptions& o) {
  const int px = o.cell_px == 0 ? default_cell_px(p.nx, p.ny) : o.cell_px;
  if (px < 1 || px > 256) throw Error("render: cell_px: must be 1..256, got " + std::to_string(px));
  const auto side = [px](std::int64_t cells) { return cells * px + 1; };
  Layout l;
  l.cell_px = px;
  const std::int64_t w = kMarginLeft + side(p.nx) + kBarGap + kBarWidth + kBarLabels;
  const std::int64_t h =
      std::max<std::int64_t>(kMarginTop + side(p.ny) + kMarginBottom, kMinHeight);
  if (w > kPngMaxSide || h > kPngMaxSide || w * h > kPngMaxPixels) {
    throw Error("render: cell_px: a picture of " + std::to_string(p.nx) + " x " +
                std::to_string(p.ny) + " cells at " + std::to_string(px) + " pixels a cell is " +
                std::to_string(w) + " x " + std::to_string(h) +
                " pixels, more than a PNG picture may have here (" + std::to_string(kPngMaxSide) +
                " a side, 2^26 pixels); use a smaller --cell-px or a smaller image");
  }
  l.plot_w = static_cast<int>(side(p.nx));
  l.plot_h = static_cast<int>(side(p.ny));
  l.width = static_cast<int>(w);
  l.height = static_cast<int>(h);
  l.bar_x = kMarginLeft + l.plot_w + kBarGap;
  l.bar_h = std::max(l.plot_h, kMinHeight - kMarginTop - kMarginBottom);
  return l;
}

template <int n>
Plane plane_of(const ImageBase<n>& image, const RenderOptions& o, const Shape<n>* shape) {
  Plane p;
  const Frame<n>& f = image.frame;
  p.sigma = f.sigma;
  if constexpr (n == 2) {
    p.nx = f.size[0];
    p.ny = f.size[1];
    p.x0 = f.origin[0];
    p.y0 = f.origin[1];
    (void)layout_for(p, o);  // refuses an undrawable size before the values are allocated
    p.values.resize(static_cast<std::size_t>(p.nx * p.ny));
    for (std::int64_t j = 0; j < p.ny; ++j)
      for (std::int64_t i = 0; i < p.nx; ++i)
        p.values[static_cast<std::size_t>(j * p.nx + i)] = image.grid.get(Index<2>{{i, j}});
    if (shape != nullptr) {
      p.distance = [shape](double x, double y) { return shape->eval(Vec<2>{{x, y}}); };
      p.distance_range = [shape](Interval x, Interval y) { return shape->eval(IBox<2>{{x, y}}); };
    }
  } else if constexpr (n == 3) {
    if (o.axis < 0 || o.axis > 2) {
      throw Error("render: axis: must be 0, 1 or 2 for a 3-D image, got " + std::to_string(o.axis));
    }
    const int a = o.axis, u = a == 0 ? 1 : 0, v = a == 2 ? 1 : 2;
    const std::int64_t slice = o.slice ? *o.slice : f.size[a] / 2;
    if (slice < 0 || slice >= f.size[a]) {
      throw Error("render: slice: must be 0.." + std::to_string(f.size[a] - 1) + " along axis " +
                  std::to_string(a) + ", got " + std::to_string(slice));
    }
    p.axis_x = u;
    p.axis_y = v;
    p.nx = f.size[u];
    p.ny = f.size[v];
    p.x0 = f.origin[u];
    p.y0 = f.origin[v];
    (void)layout_for(p, o);  // refuses an undrawable size before the values are allocated
    p.values.resize(static_cast<std::size_t>(p.nx * p.ny));
    Index<3> q{};
    q[a] = slice;
    for (std::int64_t j = 0; j < p.ny; ++j) {
      for (std::int64_t i = 0; i < p.nx; ++i) {
        q[u] = i;
        q[v] = j;
        p.values[static_cast<std::size_t>(j * p.nx + i)] = image.grid.get(q);
      }
    }
    if (shape != nullptr) {
      // The plane through the slice's cell centres (SPEC §0: ċ = o + σ(p + ½)).
      const double c = f.centre_point(q)[a];
      const IBox<3> plane = f.centre(q);
      p.distance = [shape, a, u, v, c](double x, double y) {
        Vec<3> pt{};
        pt[a] = c;
        pt[u] = x;
        pt[v] = y;
        return shape->eval(pt);
      };
      p.distance_range = [shape, a, u, v, plane](Interval x, Interval y) {
        IBox<3> box{};
        box[a] = plane[a];
        box[u] = x;
        box[v] = y;
        return shape->eval(box);
      };
    }
  } else {
    (void)o;
    (void)shape;
    throw Error("render: dimension: only 2-D images and slices of 3-D images are drawn, got a " +
                std::to_string(n) + "-D image");
  }
  return p;
}

// A step of 1, 2 or 5 × 10^k world units whose ticks lie at least `min_px` pixels apart.
double tick_step(double px_per_unit, double min_px) {
  const double raw = min_px / px_per_unit;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double f : {1.0, 2.0, 5.0, 10.0})
    if (f * decade >= raw) return f * decade;
  return 10 * decade;
}

// The largest step of 1, 2 or 5 × 10^k that is at most x > 0.
double nice_below(double x) {
  const double decade = std::pow(10.0, std::floor(std::log10(x)));
  for (const double f : {5.0, 2.0, 1.0})
    if (f * decade <= x) return f * decade;
  return decade;
}

void draw_axes(RgbImage& im, const Plane& p, const Layout& l) {
  const double px_per_unit = l.cell_px / p.sigma;
  // Ticks at least 48 pixels apart, but at least two along the shorter side when they can be
  // 24 pixels apart (small pictures).
  const double extent = static_cast<double>(std::min(p.nx, p.ny)) * p.sigma;
  double step = tick_step(px_per_unit, 48);
  if (extent / step < 2) step = std::max(tick_step(px_per_unit, 24), nice_below(extent / 2));
  const int bottom = kMarginTop + l.plot_h - 1;
  // x ticks below the plot, at multiples of the step inside [x0, x0 + nx σ].
  const double x_end = p.x0 + static_cast<double>(p.nx) * p.sigma;
  for (double v = std::ceil(p.x0 / step - 1e-9) * step; v <= x_end + 1e-9 * step; v += step) {
    const int x = kMarginLeft + static_cast<int>(std::lround((v - p.x0) * px_per_unit));
    fill_rect(im, x, bottom + 1, x, bottom + 5, kText);
    const std::string s = label(v);
    draw_text(im, x - text_width(s) / 2, bottom + 9, s);
  }
  const double y_end = p.y0 + static_cast<double>(p.ny) * p.sigma;
  for (double v = std::ceil(p.y0 / step - 1e-9) * step; v <= y_end + 1e-9 * step; v += step) {
    const int y = bottom - static_cast<int>(std::lround((v - p.y0) * px_per_unit));
    fill_rect(im, kMarginLeft - 5, y, kMarginLeft - 1, y, kText);
    const std::string s = label(v);
    draw_text(im, kMarginLeft - 9 - text_width(s), y - kGlyphHeight / 2, s);
  }
}

template <class ColourOf>
void draw_cells(RgbImage& im, const Plane& p, const Layout& l, ColourOf colour_of) {
  const int px = l.cell_px;
  for (std::int64_t j = 0; j < p.ny; ++j) {
    const int y0 = kMarginTop + static_cast<int>(p.ny - 1 - j) * px;
    for (std::int64_t i = 0; i < p.nx; ++i) {
      const int x0 = kMarginLeft + static_cast<int>(i) * px;
      fill_rect(im, x0, y0, x0 + px, y0 + px,
                colour_of(p.values[static_cast<std::size_t>(j * p.nx + i)]));
    }
  }
  // Grid lines on every cell border: half-transparent inside, solid around the plot.
  for (std::int64_t i = 0; i <= p.nx; ++i) {
    const int x = kMarginLeft + static_cast<int>(i) * px;
    const double a = (i == 0 || i == p.nx) ? 1.0 : 0.45;
    for (int y = kMarginTop; y < kMarginTop + l.plot_h; ++y) blend_pixel(im, x, y, kGridLine, a);
  }
  for (std::int64_t j = 0; j <= p.ny; ++j) {
    const int y = kMarginTop + static_cast<int>(j) * px;
    const double a = (j == 0 || j == p.ny) ? 1.0 : 0.45;
    for (int x = kMarginLeft + 1; x < kMarginLeft + l.plot_w - 1; ++x)
      blend_pixel(im, x, y, kGridLine, a);
  }
}

// The true boundary: coverage clamp(1 − |d| / (w·s), 0, 1) per pixel (render.hpp).
void draw_boundary(RgbImage& im, const Plane& p, const Layout& l) {
  if (!p.distance) return;
  constexpr double kHalfWidthPx = 1.5;
  constexpr int kBlock = 16;
  const double s = p.sigma / l.cell_px;  // world size of one pixel
  const double reach = kHalfWidthPx * s;
  const int bottom_edge = kMarginTop + static_cast<int>(p.ny) * l.cell_px;  // world y = y0
  const auto world_x = [&](double x) { return p.x0 + (x - kMarginLeft) * s; };
  const auto world_y = [&](double y) { return p.y0 + (bottom_edge - y) * s; };
  const int x_begin = kMarginLeft, x_end = kMarginLeft + l.plot_w;
  const int y_begin = kMarginTop, y_end = kMarginTop + l.plot_h;
  for (int by = y_begin; by < y_end; by += kBlock) {
    for (int bx = x_begin; bx < x_end; bx += kBlock) {
      const int ex = std::min(bx + kBlock, x_end), ey = std::min(by + kBlock, y_end);
      // The interval tape on the block's pixel centres, grown by the line's reach: when it
      // certifies |d| > reach everywhere (SPEC §2's weak contract) no pixel of the block is lit.
      const Interval xr(world_x(bx + 0.5) - reach, world_x(ex - 0.5) + reach);
      const Interval yr(world_y(ey - 0.5) - reach, world_y(by + 0.5) + reach);
      const Interval d = p.distance_range(xr, yr);
      if (d.lo > reach || d.hi < -reach) continue;
      for (int y = by; y < ey; ++y) {
        for (int x = bx; x < ex; ++x) {
          const double dist = p.distance(world_x(x + 0.5), world_y(y + 0.5));
          const double cover = std::clamp(1 - std::abs(dist) / reach, 0.0, 1.0);
          if (cover > 0) blend_pixel(im, x, y, kBoundaryGreen, cover);
        }
      }
    }
  }
}

// The colour bar of a CDR: saturated caps, the unsaturated map from −δ to +δ, ticks at
// −δ, −δ/2, 0, δ/2, δ in world units (distance γ·u, SPEC §3).
void draw_cdr_bar(RgbImage& im, const Layout& l, const Quant& q) {
  const int x0 = l.bar_x, x1 = l.bar_x + kBarWidth - 1;
  const int top = kMarginTop, bottom = kMarginTop + l.bar_h - 1;
  const int cap = std::max(10, l.bar_h / 12);
  const int g_top = top + cap, g_bottom = bottom - cap;  // the gradient's rows
  fill_rect(im, x0, top, x1, g_top - 1, kCdrSaturatedOutside);
  fill_rect(im, x0, g_bottom + 1, x1, bottom, kCdrSaturatedInside);
  for (int y = g_top; y <= g_bottom; ++y) {
    const double t = 1 - 2.0 * (y - g_top) / std::max(1, g_bottom - g_top);
    fill_rect(im, x0, y, x1, y, diverging(t));
  }
  // Frame.
  for (int y = top; y <= bottom; ++y) {
    set_pixel(im, x0 - 1, y, kText);
    set_pixel(im, x1 + 1, y, kText);
  }
  fill_rect(im, x0 - 1, top - 1, x1 + 1, top - 1, kText);
  fill_rect(im, x0 - 1, bottom + 1, x1 + 1, bottom + 1, kText);
  const double delta = q.delta();
  for (int k = -2; k <= 2; ++k) {
    const double t = k / 2.0;
    const int y = g_top + static_cast<int>(std::lround((1 - t) / 2 * (g_bottom - g_top)));
    fill_rect(im, x1 + 2, y, x1 + 6, y, kText);
    std::string s = label(t * delta);
    if (k > 0) s = "+" + s;
    draw_text(im, x1 + 10, y - kGlyphHeight / 2, s);
  }
  // Caps: "sat" (saturated, |u| = m) beside each.
  draw_text(im, x1 + 10 + 7 * kGlyphAdvance, top + cap / 2 - kGlyphHeight / 2, "sat");
  draw_text(im, x1 + 10 + 7 * kGlyphAdvance, bottom - cap / 2 - kGlyphHeight / 2, "sat");
  draw_text(im, x0, top - kGlyphHeight - 6, "distance");
}

void draw_legend(RgbImage& im, const Layout& l,
                 const std::vector<std::pair<Rgb, std::string>>& entries) {
  int y = kMarginTop;
  for (const auto& [c, text] : entries) {
    fill_rect(im, l.bar_x - 1, y - 1, l.bar_x + kBarWidth, y + kBarWidth, kText);
    fill_rect(im, l.bar_x, y, l.bar_x + kBarWidth - 1, y + kBarWidth - 1, c);
    draw_text(im, l.bar_x + kBarWidth + 8, y + (kBarWidth - kGlyphHeight) / 2, text);
    y += kBarWidth + 12;
  }
}

template <class ColourOf, class Bar>
RgbImage draw(const Plane& p, const RenderOptions& o, ColourOf colour_of, Bar bar) {
  const Layout l = layout_for(p, o);
  RgbImage im = RgbImage::filled(l.width, l.height, 255, 255, 255);
  draw_cells(im, p, l, colour_of);
  draw_boundary(im, p, l);
  draw_axes(im, p, l);
  bar(im, l);
  return im;
}

}  // namespace

Rgb cdr_colour(std::int32_t u, std::int32_t m) noexcept {
  if (u >= m) return kCdrSaturatedOutside;
  if (u <= -m) return kCdrSaturatedInside;
  return diverging(static_cast<double>(u) / m);
}

int default_cell_px(std::int64_t nx, std::int64_t ny) noexcept {
  const std::int64_t cells = std::max<std::int64_t>({nx, ny, 1});
  std::int64_t px = std::clamp<std::int64_t>((800 + cells / 2) / cells, 4, 64);
  const auto fits = [&](std::int64_t q) {
    const std::int64_t w = kMarginLeft + nx * q + 1 + kBarGap + kBarWidth + kBarLabels;
    const std::int64_t h =
        std::max<std::int64_t>(kMarginTop + ny * q + 1 + kMarginBottom, kMinHeight);
    return w <= kPngMaxSide && h <= kPngMaxSide && w * h <= kPngMaxPixels;
  };
  while (px > 1 && !fits(px)) --px;
  return static_cast<int>(px);
}

template <int n>
RgbImage render(const Bir<n>& image, const RenderOptions& options, const Shape<n>* shape) {
  const Plane p = plane_of<n>(image, options, shape);
  return draw(
      p, options, [](std::int32_t v) { return v != 0 ? kBirInterior : kBirExterior; },
      [](RgbImage& im, const Layout& l) {
        draw_legend(im, l, {{kBirInterior, "1 interior"}, {kBirExterior, "0 exterior"}});
      });
}

template <int n>
RgbImage render(const Tir<n>& image, const RenderOptions& options, const Shape<n>* shape) {
  const Plane p = plane_of<n>(image, options, shape);
  return draw(
      p, options,
      [](std::int32_t v) { return v < 0   ? kTirInside
                                  : v > 0 ? kTirOutside
                                          : kTirBoundary; },
      [](RgbImage& im, const Layout& l) {
        draw_legend(
            im, l,
            {{kTirInside, "-1 inside"}, {kTirBoundary, "0 boundary"}, {kTirOutside, "+1 outside"}});
      });
}

template <int n>
RgbImage render(const Cdr<n>& image, const RenderOptions& options, const Shape<n>* shape) {
  const Plane p = plane_of<n>(image, options, shape);
  const Quant q = image.quant;
  return draw(
      p, options, [m = q.m](std::int32_t v) { return cdr_colour(v, m); },
      [q](RgbImage& im, const Layout& l) { draw_cdr_bar(im, l, q); });
}

#define CEDAR_RENDER_INSTANTIATE(n)                                                  \
  template RgbImage render<n>(const Bir<n>&, const RenderOptions&, const Shape<n>*); \
  template RgbImage render<n>(const Tir<n>&, const RenderOptions&, const Shape<n>*); \
  template RgbImage render<n>(const Cdr<n>&, const RenderOptions&, const Shape<n>*);
CEDAR_RENDER_INSTANTIATE(1)
CEDAR_RENDER_INSTANTIATE(2)
CEDAR_RENDER_INSTANTIATE(3)
CEDAR_RENDER_INSTANTIATE(4)
#undef CEDAR_RENDER_INSTANTIATE

}  // namespace cedar
