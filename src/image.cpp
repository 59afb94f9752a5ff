// SPEC §3: image kinds and the CDR quantisation.

#include <cmath>
#include <type_traits>
#include <variant>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/image.hpp"

namespace cedar {

const char* image_kind_name(ImageKind kind) noexcept {
  switch (kind) {
    case ImageKind::bir:
      return "bir";
    case ImageKind::tir:
      return "tir";
    case ImageKind::cdr:
      return "cdr";
  }
  return "?";
}

ImageKind kind_of(const AnyImage& image) noexcept {
  return std::visit([](const auto& im) { return im.kind; }, image);
}

int dimension(const AnyImage& image) noexcept {
  return std::visit([](const auto& im) { return image_dimension<std::decay_t<decltype(im)>>; },
                    image);
}

std::string describe_kind(ImageKind kind, int dimension) {
  return std::string("a ") + image_kind_name(kind) + " of dimension " + std::to_string(dimension);
}

std::string describe(const AnyImage& image) {
  return describe_kind(kind_of(image), dimension(image));
}

int Quant::bits_for(std::int64_t m) noexcept {
  int b = 1;
  while ((std::int64_t{1} << b) < 2 * m + 1) ++b;
  return b;
}

Quant Quant::make(double gamma, std::int64_t m, int bits) {
  using detail::format_number;
  if (!std::isfinite(gamma) || !(gamma > 0.0))
    throw Error("gamma: must be a finite number > 0, got " + format_number(gamma));
  if (m < 1 || m > 2147483647)
    throw Error("m: must be from 1 to 2147483647, got " + std::to_string(m));
  if (bits < 2 || bits > 32) throw Error("bits: must be from 2 to 32, got " + std::to_string(bits));
  if (bits < bits_for(m)) {
    throw Error("bits: " + std::to_string(bits) + " bits cannot hold -m..m for m = " +
                std::to_string(m) + " (needs " + std::to_string(bits_for(m)) + ")");
  }
  if (!std::isfinite(gamma * static_cast<double>(m))) throw Error("gamma: gamma * m overflows");
  return Quant{gamma, static_cast<std::int32_t>(m), bits};
}

Quant Quant::from_delta(double delta, int bits) {
  using detail::format_number;
  if (!std::isfinite(delta) || !(delta > 0.0))
    throw Error("delta: must be a finite number > 0, got " + format_number(delta));
  if (bits < 2 || bits > 32) throw Error("bits: must be from 2 to 32, got " + std::to_string(bits));
  const std::int64_t m = (std::int64_t{1} << (bits - 1)) - 1;
  return make(delta / static_cast<double>(m), m, bits);
}

double Quant::delta() const noexcept {
  return gamma * static_cast<double>(m);
}

Interval Quant::rad(std::int32_t u) const noexcept {
  if (u == 0) return Interval(0.0);
  const double k = std::fabs(static_cast<double>(u)) - 0.5;  // exact
  return Interval(gamma) * Interval(k);
}

}  // namespace cedar
