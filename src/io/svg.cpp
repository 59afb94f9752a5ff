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

  // The drawn region: the frame's domain and every vertex.
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  const auto grow = [&](double x, double y) {
    lo[0] = std::min(lo[0], x), hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y), hi[1] = std::max(hi[1], y);
  };
  if (frame) {
    grow(frame->origin[0], frame->origin[1]);
    grow(frame->origin[0] + frame->sigma * static_cast<double>(frame->size[0]),
         frame->origin[1] + frame->sigma * static_cast<double>(frame->size[1]));
  }
  for (const Vec<2>& v : mesh.vertices) grow(v[0], v[1]);
  if (lo[0] > hi[0]) lo[0] = lo[1] = hi[0] = hi[1] = 0;  // nothing to draw
  const double s = options.scale;
  const auto px = [&](double x) { return kMargin + (x - lo[0]) * s; };
  const auto py = [&](double y) { return kMargin + (hi[1] - y) * s; };  // y up
  const double width = 2 * kMargin + (hi[0] - lo[0]) * s;
  const double height = 2 * kMargin + (hi[1] - lo[1]) * s;
  if (!std::isfinite(width) || !std::isfinite(height))
    throw Error(name + ": SVG: the drawing is too large at scale " + detail::format_number(s));

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"";
  fixed(out, width);
  out += "\" height=\"";
  fixed(out, height);
  out += "\" viewBox=\"0 0 ";
  fixed(out, width);
  out += ' ';
  fixed(out, height);
  out += "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";

  if (frame) {
    const double sigma = frame->sigma;
    const double ox = frame->origin[0], oy = frame->origin[1];
    if (image != nullptr) {
      out += "<g id=\"cells\" stroke=\"none\">\n";
      for (std::int64_t j = 0; j < frame->size[1]; ++j)
        for (std::int64_t i = 0; i < frame->size[0]; ++i) {
          const auto fill = fill_of(options, image->value(Index<2>{{i, j}}));
          if (!fill) continue;
          const double x0 = px(ox + sigma * static_cast<double>(i));
          const double x1 = px(ox + sigma * static_cast<double>(i + 1));
          const double y1 = py(oy + sigma * static_cast<double>(j));
          const double y0 = py(oy + sigma * static_cast<double>(j + 1));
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
    out += "<path id=\"grid\" fill=\"none\" stroke=\"#b0b0b0\" stroke-width=\"0.5\" d=\"";
    const double x_end = ox + sigma * static_cast<double>(frame->size[0]);
    const double y_end = oy + sigma * static_cast<double>(frame->size[1]);
    for (std::int64_t i = 0; i <= frame->size[0]; ++i) {
      out += 'M';
      fixed(out, px(ox + sigma * static_cast<double>(i)));
      out += ' ';
      fixed(out, py(oy));
      out += 'V';
      fixed(out, py(y_end));
    }
    for (std::int64_t j = 0; j <= frame->size[1]; ++j) {
      out += 'M';
      fixed(out, px(ox));
      out += ' ';
      fixed(out, py(oy + sigma * static_cast<double>(j)));
      out += 'H';
      fixed(out, px(x_end));
    }
    out += "\"/>\n";
  }

  // Chains: segments leave their first vertex and enter their second. Open chains start where a
  // vertex has more segments leaving than entering; what is left are closed loops. Each walk takes
  // the first unused segment leaving the current vertex (in mesh order: deterministic).
  const std::size_t nv = mesh.vertices.size();
  std::vector<std::uint32_t> first(nv + 1, 0);
  std::vector<std::int64_t> balance(nv, 0);
  for (const auto& seg : mesh.simplices) {
    ++first[seg[0] + 1];
    ++balance[seg[0]];
    --balance[seg[1]];
  }
  for (std::size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<std::uint32_t> leaving(mesh.simplices.size());
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
      leaving[fill[mesh.simplices[k][0]]++] = static_cast<std::uint32_t>(k);
  }
  std::vector<std::uint32_t> cursor(first.begin(), first.end() - 1);
  std::vector<bool> used(mesh.simplices.size(), false);
  out +=
      "<g id=\"mesh\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" "
      "stroke-linejoin=\"round\">\n";
  std::vector<std::uint32_t> chain;
  const auto walk = [&](std::size_t start) {
    chain.assign({mesh.simplices[start][0], mesh.simplices[start][1]});
    used[start] = true;
    for (;;) {
      const std::uint32_t at = chain.back();
      while (cursor[at] < first[at + 1] && used[leaving[cursor[at]]]) ++cursor[at];
      if (cursor[at] == first[at + 1]) break;
      const std::uint32_t k = leaving[cursor[at]++];
      used[k] = true;
      chain.push_back(mesh.simplices[k][1]);
    }
    const bool closed = chain.size() > 2 && chain.back() == chain.front();
    if (closed) chain.pop_back();
    out += "<path class=\"contour\" d=\"";
    for (std::size_t i = 0; i < chain.size(); ++i) {
      out += i == 0 ? 'M' : 'L';
      fixed(out, px(mesh.vertices[chain[i]][0]));
      out += ' ';
      fixed(out, py(mesh.vertices[chain[i]][1]));
    }
    if (closed) out += 'Z';
    out += "\"/>\n";
  };
  for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
    if (!used[k] && balance[mesh.simplices[k][0]] > 0) walk(k);
  for (std::size_t k = 0; k < mesh.simplices.size(); ++k)
    if (!used[k]) walk(k);
  out += "</g>\n</svg>\n";
  std::vector<std::byte> bytes(out.size());
  std::transform(out.begin(), out.end(), bytes.begin(),
                 [](char c) { return static_cast<std::byte>(c); });
  return bytes;
}

void write_svg(const std::string& path, const Mesh<2>& mesh, const SvgOptions& options) {
  io_detail::write_file_atomic(path, encode_svg(mesh, options, path));
}

}  // namespace cedar
