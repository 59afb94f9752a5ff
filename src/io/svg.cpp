// SPEC §9 (interchange), §8 (the 2-D figures: pixel grids with the outline drawn over them): a
// 2-D mesh as SVG. The segments are chained head to tail into polylines (closed ones end in Z),
// drawn in world coordinates with the y axis pointing up, as the seed's figures are; optionally
// over the cell grid of a frame, the cells filled by the values of a BIR, TIR or CDR.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "cedar/io/mesh_io.hpp"
#include "core/atomic_file.hpp"
#include "mesh_common.hpp"

namespace cedar {
namespace {

/// A cell count beyond which a drawing is useless and only costs memory.
constexpr std::int64_t kMaxDrawnCells = std::int64_t{1} << 22;
constexpr double kMargin = 10.0;  // pixels around the drawing

void fixed(std::string& out, double x) {
  char buf[48];
  if (x == 0) x = 0;  // no "-0.000"
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, 3);
  out.append(buf, r.ptr);
}

struct Rgb {
  int r, g, b;
};

Rgb mix_white(Rgb c, double t) {
  const auto m = [&](int v) { return static_cast<int>(std::lround(v + (255 - v) * t)); };
  return {m(c.r), m(c.g), m(c.b)};
}

/// The fill of a cell value, or nothing (the exterior is left white).
std::optional<Rgb> fill_of(const SvgOptions& o, std::int32_t u) {
  if (o.bir != nullptr) return u == 1 ? std::optional<Rgb>(Rgb{170, 170, 170}) : std::nullopt;
  if (o.tir != nullptr) {
    if (u < 0) return Rgb{60, 170, 60};
    if (u == 0) return Rgb{250, 210, 40};
    return std::nullopt;
  }
  const std::int32_t m = o.cdr->quant.m;
  if (u == 0) return Rgb{250, 210, 40};
  if (u >= m) return std::nullopt;
  const double t = static_cast<double>(std::abs(static_cast<std::int64_t>(u))) / m;
  return u < 0 ? mix_white({0, 150, 0}, 0.85 * t) : mix_white({200, 0, 200}, t);
}

/// World → picture coordinates: the drawn region (the frame's domain and every vertex) scaled by
/// options.scale, with a margin, the y axis pointing up.
struct Drawing {
  double lo[2], hi[2], scale, width, height;
  double px(double x) const { return kMargin + (x - lo[0]) * scale; }
  double py(double y) const { return kMargin + (hi[1] - y) * scale; }
};

Drawing drawing_of(const Mesh<2>& mesh, const std::optional<Frame<2>>& frame, double scale,
                   const std::string& name) {
  Drawing d{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()},
            {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()},
            scale,
            0,
            0};
  const auto grow = [&](double x, double y) {
    d.lo[0] = std::min(d.lo[0], x), d.hi[0] = std::max(d.hi[0], x);
    d.lo[1] = std::min(d.lo[1], y), d.hi[1] = std::max(d.hi[1], y);
  };
  if (frame) {
    grow(frame->origin[0], frame->origin[1]);
    grow(frame->origin[0] + frame->sigma * static_cast<double>(frame->size[0]),
         frame->origin[1] + frame->sigma * static_cast<double>(frame->size[1]));
  }
  for (const Vec<2>& v : mesh.vertices) grow(v[0], v[1]);
  if (d.lo[0] > d.hi[0]) d.lo[0] = d.lo[1] = d.hi[0] = d.hi[1] = 0;  // nothing to draw
  d.width = 2 * kMargin + (d.hi[0] - d.lo[0]) * scale;
  d.height = 2 * kMargin + (d.hi[1] - d.lo[1]) * scale;
  if (!std::isfinite(d.width) || !std::isfinite(d.height))
    throw Error(name + ": SVG: the drawing is too large at scale " + detail::format_number(scale));
  return d;
}

/// The cells of the image, filled by value (the exterior left white).
void draw_cells(std::string& out, const Drawing& d, const Frame<2>& frame,
                const ImageBase<2>& image, const SvgOptions& options) {
  const double sigma = frame.sigma, ox = frame.origin[0], oy = frame.origin[1];
  out += "<g id=\"cells\" stroke=\"none\">\n";
  for (std::int64_t j = 0; j < frame.size[1]; ++j)
    for (std::int64_t i = 0; i < frame.size[0]; ++i) {
      const auto fill = fill_of(options, image.value(Index<2>{{i, j}}));
      if (!fill) continue;
      const double x0 = d.px(ox + sigma * static_cast<double>(i));
      const double x1 = d.px(ox + sigma * static_cast<double>(i + 1));
      const double y1 = d.py(oy + sigma * static_cast<double>(j));
      const double y0 = d.py(oy + sigma * static_cast<double>(j + 1));
      char colour[16];
      std::snprintf(colour, sizeof colour, "#%02x%02x%02x", fill->r, fill->g, fill->b);
      out += "<rect x=\"";
      fixed(out, x0);
      out += "\" y=\"";
      fixed(out, y0);
      out += "\" width=\"";
      fixed(out, x1 - x0);
      out += "\" height=\"";
      fixed(out, y1 - y0);
      out += "\" fill=\"";
      out += colour;
      out += "\"/>\n";
    }
  out += "</g>\n";
}

/// The lines of the cell grid.
void draw_grid(std::string& out, const Drawing& d, const Frame<2>& frame) {
  const double sigma = frame.sigma, ox = frame.origin[0], oy = frame.origin[1];
  out += "<path id=\"grid\" fill=\"none\" stroke=\"#b0b0b0\" stroke-width=\"0.5\" d=\"";
  const double x_end = ox + sigma * static_cast<double>(frame.size[0]);
  const double y_end = oy + sigma * static_cast<double>(frame.size[1]);
  for (std::int64_t i = 0; i <= frame.size[0]; ++i) {
    out += 'M';
    fixed(out, d.px(ox + sigma * static_cast<double>(i)));
    out += ' ';
    fixed(out, d.py(oy));
    out += 'V';
    fixed(out, d.py(y_end));
  }
  for (std::int64_t j = 0; j <= frame.size[1]; ++j) {
    out += 'M';
    fixed(out, d.px(ox));
    out += ' ';
    fixed(out, d.py(oy + sigma * static_cast<double>(j)));
    out += 'H';
    fixed(out, d.px(x_end));
  }
  out += "\"/>\n";
}

/// The segments chained into polylines (polylines(), include/cedar/mesh.hpp), closed ones
/// ending in Z.
void draw_chains(std::string& out, const Drawing& d, const Mesh<2>& mesh) {
  out +=
      "<g id=\"mesh\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" "
      "stroke-linejoin=\"round\">\n";
  for (const Polyline& chain : polylines(mesh)) {
    out += "<path class=\"contour\" d=\"";
    for (std::size_t i = 0; i < chain.vertices.size(); ++i) {
      out += i == 0 ? 'M' : 'L';
      fixed(out, d.px(mesh.vertices[chain.vertices[i]][0]));
      out += ' ';
      fixed(out, d.py(mesh.vertices[chain.vertices[i]][1]));
    }
    if (chain.closed) out += 'Z';
    out += "\"/>\n";
  }
  out += "</g>\n";
}

}  // namespace

std::vector<std::byte> encode_svg(const Mesh<2>& mesh, const SvgOptions& options,
                                  const std::string& name) {
  io_detail::check_writable(mesh, name);
  const int images = (options.bir != nullptr) + (options.tir != nullptr) + (options.cdr != nullptr);
  if (images > 1) throw Error(name + ": SVG: at most one image may fill the cells");
  if (!(options.scale > 0 && std::isfinite(options.scale)))
    throw Error(name + ": SVG: scale must be a finite number > 0, got " +
                detail::format_number(options.scale));
  std::optional<Frame<2>> frame = options.grid;
  const ImageBase<2>* image = options.bir != nullptr ? static_cast<const ImageBase<2>*>(options.bir)
                              : options.tir != nullptr
                                  ? static_cast<const ImageBase<2>*>(options.tir)
                                  : options.cdr;
  if (!frame && image != nullptr) frame = image->frame;
  if (frame && frame->cell_count() > kMaxDrawnCells)
    throw Error(name + ": SVG: " + std::to_string(frame->cell_count()) + " cells, more than the " +
                std::to_string(kMaxDrawnCells) + " a drawing may show");
  const Drawing d = drawing_of(mesh, frame, options.scale, name);

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"";
  fixed(out, d.width);
  out += "\" height=\"";
  fixed(out, d.height);
  out += "\" viewBox=\"0 0 ";
  fixed(out, d.width);
  out += ' ';
  fixed(out, d.height);
  out += "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (frame) {
    if (image != nullptr) draw_cells(out, d, *frame, *image, options);
    draw_grid(out, d, *frame);
  }
  draw_chains(out, d, mesh);
  out += "</svg>\n";
  std::vector<std::byte> bytes(out.size());
  std::transform(out.begin(), out.end(), bytes.begin(),
                 [](char c) { return static_cast<std::byte>(c); });
  return bytes;
}

void write_svg(const std::string& path, const Mesh<2>& mesh, const SvgOptions& options) {
  io_detail::write_file_atomic(path, encode_svg(mesh, options, path));
}

}  // namespace cedar
