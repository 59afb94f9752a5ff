// The values an image of each kind may hold (SPEC §3, docs/format.md): BIR 0..1, TIR −1..1,
// CDR −m..m. One table for every reader and builder that validates values.
#pragma once

#include <cstdint>
#include <string>

#include "cedar/image_base.hpp"

namespace cedar::detail {

struct ValueRange {
  std::int64_t lo = 0;
  std::int64_t hi = 1;
  bool contains(std::int64_t v) const noexcept { return v >= lo && v <= hi; }
  std::string text() const { return std::to_string(lo) + ".." + std::to_string(hi); }
};

inline ValueRange range_of(ImageKind kind, std::int32_t m) noexcept {
  switch (kind) {
    case ImageKind::bir:
      return {0, 1};
    case ImageKind::tir:
      return {-1, 1};
    case ImageKind::cdr:
      return {-static_cast<std::int64_t>(m), m};
  }
  return {0, 0};
}

}  // namespace cedar::detail
