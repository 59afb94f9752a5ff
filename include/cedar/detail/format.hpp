#pragma once
// Number formatting shared by messages and printouts: shortest round-trip decimal, no locale.

#include <charconv>
#include <string>

#include "cedar/interval.hpp"

namespace cedar::detail {

/// The shortest decimal that reads back as the same double ("5", "0.1", "1e+300", "inf").
inline std::string format_number(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// A parameter as the user wrote it: "5" for a point, "[4.9, 5.1]" for a tolerance.
inline std::string format_scalar(const Interval& x) {
  if (x.is_empty()) return "[]";
  if (x.lo == x.hi) return format_number(x.lo);
  return "[" + format_number(x.lo) + ", " + format_number(x.hi) + "]";
}

}  // namespace cedar::detail
