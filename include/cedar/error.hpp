#pragma once
// The one exception type of the library (DESIGN "Reliability"): its message names the input and
// the problem, e.g. "scene.json: shape.union[2].ball.radius: must be > 0, got -1".

#include <stdexcept>
#include <string>

namespace cedar {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace cedar
