// SPEC §0: frames (cell lattices) — validation and the safe, scope-opening enclosures.

#include "cedar/frame.hpp"

#include <cmath>

#include "cedar/detail/format.hpp"
#include "cedar/detail/frame_upward.hpp"
#include "cedar/error.hpp"
#include "cedar/grid.hpp"

namespace cedar {

template <int n>
Frame<n> Frame<n>::make(double sigma, const Vec<n>& origin, const Index<n>& size) {
  using detail::format_number;
  if (!std::isfinite(sigma) || !(sigma > 0.0))
    throw Error("sigma: must be a finite number > 0, got " + format_number(sigma));
  std::int64_t cells = 1, chunks = 1;
  for (int i = 0; i < n; ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    if (!std::isfinite(origin[i]))
      throw Error("origin" + at + ": must be finite, got " + format_number(origin[i]));
    if (size[i] < 1 || size[i] > kMaxCellsPerAxis) {
      throw Error("size" + at + ": must be from 1 to " + std::to_string(kMaxCellsPerAxis) +
                  ", got " + std::to_string(size[i]));
    }
    if (cells > kMaxCells / size[i]) {
      throw Error("size: more than " + std::to_string(kMaxCells) +
                  " cells in all (the limit of an image)");
    }
    cells *= size[i];
    // The far corner must stay finite.
    if (!std::isfinite(origin[i] + sigma * static_cast<double>(size[i]))) {
      throw Error("size" + at + ": the domain's far corner overflows");
    }
  }
  for (int i = 0; i < n; ++i) {
    const std::int64_t per_axis = (size[i] + kChunkSide - 1) / kChunkSide;
    if (chunks > kMaxChunks / per_axis) {
      throw Error("size: more than " + std::to_string(kMaxChunks) + " chunks of " +
                  std::to_string(kChunkSide) +
                  "^n cells (the limit of an image: its bookkeeping alone would exceed 64 MiB)");
    }
    chunks *= per_axis;
  }
  return Frame{sigma, origin, size};
}

template <int n>
std::int64_t Frame<n>::cell_count() const noexcept {
  std::int64_t c = 1;
  for (int i = 0; i < n; ++i) c *= size[i];
  return c;
}

template <int n>
bool Frame<n>::contains(const Index<n>& p) const noexcept {
  for (int i = 0; i < n; ++i) {
    if (p[i] < 0 || p[i] >= size[i]) return false;
  }
  return true;
}

template <int n>
IBox<n> Frame<n>::cell_box(const Index<n>& p) const noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return upward::cell_box<n>(*this, p);
}

template <int n>
IBox<n> Frame<n>::centre(const Index<n>& p) const noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return upward::centre<n>(*this, p);
}

template <int n>
IBox<n> Frame<n>::centres_hull(const Index<n>& lo, const Index<n>& hi) const noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return upward::centres_hull<n>(*this, lo, hi);
}

template <int n>
Vec<n> Frame<n>::centre_point(const Index<n>& p) const noexcept {
  const RoundingScope scope(RoundingScope::Mode::nearest);
  Vec<n> c;
  for (int i = 0; i < n; ++i)
    c[i] = upward::fence(origin[i] + sigma * (static_cast<double>(p[i]) + 0.5));
  return c;
}

template <int n>
IBox<n> Frame<n>::domain() const noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  IBox<n> d;
  for (int i = 0; i < n; ++i) {
    const Interval far = upward::affine(origin[i], sigma, static_cast<double>(size[i]));
    d[i] = Interval::raw(origin[i], far.hi);
  }
  return d;
}

template struct Frame<1>;
template struct Frame<2>;
template struct Frame<3>;
template struct Frame<4>;

}  // namespace cedar
