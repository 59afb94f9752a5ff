// SPEC §8: the OpenVDB rows when cedar is built without OpenVDB (see openvdb_ball.hpp).

#include "cedar/error.hpp"
#include "openvdb_ball.hpp"

namespace cedar::experiments {

bool openvdb_available() noexcept {
  return false;
}

std::string openvdb_version() {
  return "";
}

OpenVdbBall openvdb_ball(const Sphere&, double, double, const std::string&) {
  throw Error("the OpenVDB rows need OpenVDB (libopenvdb-dev): cedar was built without it");
}

}  // namespace cedar::experiments
