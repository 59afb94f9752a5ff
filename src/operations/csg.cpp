// Issue 15: CSG of two or more images (unite / intersect / subtract; the per-pair rules are in
// unite.cpp, intersect.cpp, subtract.cpp). CDRs on different frames or quantisations are first
// resampled (SPEC §6.4, cedar::resample) onto one frame — by default the lattice hull of all the
// inputs' domains at the first input's σ, so that no part is cut off — and quantisation; the
// resampled images are correct for every shape the inputs are correct for, so the rules apply.
// An input on the common frame's lattice, inside it and of the same quantisation is copied
// instead (embed_image: every centre keeps its claim, exactly, and it is much cheaper).

#include <cmath>
#include <span>
#include <string>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "operations/combine.hpp"

namespace cedar {

const char* csg_operation_name(CsgOperation operation) noexcept {
  switch (operation) {
    case CsgOperation::unite:
      return "union";
    case CsgOperation::intersect:
      return "intersection";
    case CsgOperation::subtract:
      return "difference";
  }
  return "?";
}

template <int n>
Frame<n> csg_frame(const std::vector<Frame<n>>& frames, double sigma) {
  if (frames.empty()) throw Error("csg: no input frames");
  const Frame<n>& first = frames.front();
  if (!(sigma > 0.0)) sigma = first.sigma;
  Vec<n> origin;
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    double lo = first.origin[i], hi = first.domain()[i].hi;
    for (const Frame<n>& f : frames) {
      lo = std::min(lo, f.origin[i]);
      hi = std::max(hi, f.domain()[i].hi);
    }
    // The cell count in closed form before any loop (issue 11, bug 2): at --sigma 1e-300 the
    // loops below added 1 to 1.6e301, which never changes it, and hung.
    const double span = (hi - lo) / sigma;
    if (!(span <= static_cast<double>(kMaxCellsPerAxis))) {
      throw Error("csg: sigma: the frame covering every input's domain would have " +
                  (std::isfinite(span) ? detail::format_number(std::ceil(span))
                                       : std::string("over 1e308")) +
                  " cells along axis " + std::to_string(i) + " at sigma " +
                  detail::format_number(sigma) + ", more than " + std::to_string(kMaxCellsPerAxis));
    }
    // The origin on the first frame's lattice (o₁ + kσ) at or below every domain's start, and
    // enough cells to reach past every domain's end; a few steps fix the rounding of floor and
    // ceil, and more than that means the coordinates are too far out for cells of size σ.
    double k = std::floor((lo - first.origin[i]) / sigma);
    for (int fix = 0; fix < 4 && first.origin[i] + k * sigma > lo; ++fix) k -= 1.0;
    origin[i] = first.origin[i] + k * sigma;
    double cells = std::ceil((hi - origin[i]) / sigma);
    for (int fix = 0; fix < 4 && origin[i] + cells * sigma < hi; ++fix) cells += 1.0;
    if (origin[i] > lo || origin[i] + cells * sigma < hi || !(cells >= 1.0) ||
        cells > static_cast<double>(kMaxCellsPerAxis)) {
      throw Error("csg: the frame covering every input's domain would have " +
                  std::to_string(cells) + " cells along axis " + std::to_string(i));
    }
    size[i] = static_cast<std::int64_t>(cells);
  }
  return Frame<n>::make(sigma, origin, size);
}

namespace {

template <class Image>
Image pair(CsgOperation operation, const Image& a, const Image& b, const Exec& exec) {
  switch (operation) {
    case CsgOperation::unite:
      return detail::unite_pair<Image>(a, b, exec);
    case CsgOperation::intersect:
      return detail::intersect_pair<Image>(a, b, exec);
    case CsgOperation::subtract:
      return detail::subtract_pair<Image>(a, b, exec);
  }
  return a;
}

// Fold: A ∪ B ∪ C = (A ∪ B) ∪ C; A ∩ B ∩ C likewise; A ∖ B ∖ C = A ∖ (B ∪ C).
template <class Image>
Image fold(CsgOperation operation, const std::vector<const Image*>& images, const Exec& exec) {
  Image acc = pair<Image>(operation, *images[0], *images[1], exec);
  for (std::size_t k = 2; k < images.size(); ++k)
    acc = pair<Image>(operation, acc, *images[k], exec);
  return acc;
}

}  // namespace

namespace detail {

template <class Image>
Operated<Image> csg_images(CsgOperation operation, std::span<const Image* const> inputs,
                           const CsgOptions& options, bool stats) {
  constexpr int n = image_dimension<Image>;
  struct Deref {  // the inputs by reference, as the code below reads them
    std::span<const Image* const> p;
    std::size_t size() const noexcept { return p.size(); }
    const Image& operator[](std::size_t k) const noexcept { return *p[k]; }
    const Image& front() const noexcept { return *p[0]; }
    auto begin() const noexcept { return Iter{p.data()}; }
    auto end() const noexcept { return Iter{p.data() + p.size()}; }
    struct Iter {
      const Image* const* at;
      const Image& operator*() const noexcept { return **at; }
      Iter& operator++() noexcept {
        ++at;
        return *this;
      }
      bool operator!=(const Iter& o) const noexcept { return at != o.at; }
    };
  } images{inputs};
  const std::string what = std::string("csg ") + csg_operation_name(operation);
  if (images.size() < 2) {
    throw Error(what + ": needs at least two images, got " + std::to_string(images.size()));
  }
  const Image& first = images.front();
  Operated<Image> r;
  if constexpr (Image::kind == ImageKind::cdr) {
    const double sigma = options.sigma > 0.0 ? options.sigma : first.frame.sigma;
    const Quant quant =
        options.bits > 0 ? Quant::from_delta(first.quant.delta(), options.bits) : first.quant;
    bool same = sigma == first.frame.sigma;
    std::vector<Frame<n>> frames;
    for (const Image& im : images) {
      if (im.surround == 0) throw Error(what + ": an input's surround value is 0");
      same = same && im.frame == first.frame;
      frames.push_back(im.frame);
    }
    const Frame<n> frame = same ? first.frame : csg_frame<n>(frames, sigma);
    // The inputs on the common frame: resampled where needed, else the inputs themselves.
    std::vector<Image> resampled(images.size());
    std::vector<const Image*> on_frame;
    ConvertOptions convert;
    convert.exec = options.exec;
    for (std::size_t k = 0; k < images.size(); ++k) {
      const Image& im = images[k];
      if (im.frame == frame && im.quant == quant) {
        on_frame.push_back(&im);
      } else if (Index<n> shift;
                 im.quant == quant && detail::same_lattice_inside<n>(im.frame, frame, shift)) {
        resampled[k] = detail::embed_image<Image>(im, frame, shift, options.exec);  // exact
        on_frame.push_back(&resampled[k]);
      } else {
        resampled[k] = resample<n>(im, frame, quant, convert);
        on_frame.push_back(&resampled[k]);
      }
    }
    r.image = fold<Image>(operation, on_frame, options.exec);
    if (stats)
      r.stats = detail::operation_stats<n>(r.image, *on_frame.front(), 0, false, options.exec);
  } else {
    for (const Image& im : images) {
      if (!(im.frame == first.frame)) {
        throw Error(what + ": the " + image_kind_name(Image::kind) +
                    "s have different frames (only CDRs are resampled onto one frame; convert "
                    "them to CDRs first)");
      }
    }
    std::vector<const Image*> all;
    for (const Image& im : images) all.push_back(&im);
    r.image = fold<Image>(operation, all, options.exec);
    if (stats)
      r.stats = detail::operation_stats<n>(r.image, first, 0, Image::kind == ImageKind::bir,
                                           options.exec);
  }
  return r;
}

}  // namespace detail

template <class Image>
Operated<Image> csg(CsgOperation operation, const std::vector<Image>& images,
                    const CsgOptions& options) {
  std::vector<const Image*> inputs;
  for (const Image& im : images) inputs.push_back(&im);
  return detail::csg_images<Image>(operation, inputs, options, true);
}

#define CEDAR_INSTANTIATE(N)                                                      \
  template Frame<N> csg_frame<N>(const std::vector<Frame<N>>&, double);           \
  template Operated<Bir<N>> csg<Bir<N>>(CsgOperation, const std::vector<Bir<N>>&, \
                                        const CsgOptions&);                       \
  template Operated<Tir<N>> csg<Tir<N>>(CsgOperation, const std::vector<Tir<N>>&, \
                                        const CsgOptions&);                       \
  template Operated<Cdr<N>> csg<Cdr<N>>(CsgOperation, const std::vector<Cdr<N>>&, \
                                        const CsgOptions&);                       \
  template Operated<Bir<N>> detail::csg_images<Bir<N>>(                           \
      CsgOperation, std::span<const Bir<N>* const>, const CsgOptions&, bool);     \
  template Operated<Tir<N>> detail::csg_images<Tir<N>>(                           \
      CsgOperation, std::span<const Tir<N>* const>, const CsgOptions&, bool);     \
  template Operated<Cdr<N>> detail::csg_images<Cdr<N>>(                           \
      CsgOperation, std::span<const Cdr<N>* const>, const CsgOptions&, bool);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar
