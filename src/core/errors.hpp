#pragma once
// src/core: the one shape of every input error (DESIGN "Reliability"): "source: field: problem",
// e.g. "k.nrrd: sizes: must be positive integers, got 0".

#include <string>

#include "cedar/error.hpp"

namespace cedar::detail {

[[noreturn]] inline void fail(const std::string& source, const std::string& field,
                              const std::string& what) {
  throw Error(source + ": " + field + ": " + what);
}

/// "source: what" (what names its field itself).
[[noreturn]] inline void fail(const std::string& source, const std::string& what) {
  throw Error(source + ": " + what);
}

}  // namespace cedar::detail
