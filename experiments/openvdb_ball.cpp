// SPEC §8: the OpenVDB rows of the accuracy study (see openvdb_ball.hpp). OpenVDB itself runs in
// the plugin libcedar_vdb.so (experiments/openvdb_ball_plugin.cpp, built without cedar's
// floating-point flags: OpenVDB is measured as its users build it); this side turns its buffers
// into a cedar mesh.

#include "openvdb_ball.hpp"

#include <unistd.h>

#include <array>
#include <filesystem>

#include "cedar/error.hpp"
#include "io/vdb_plugin_abi.h"

namespace cedar::experiments {

namespace {
constexpr const char* kSubject = "cedar experiment accuracy";
constexpr const char* kNeeds = "the OpenVDB rows need cedar's OpenVDB plugin";
}  // namespace

bool openvdb_available() noexcept {
  return true;
}

std::string openvdb_version() {
  return io_detail::vdb_plugin(kSubject, kNeeds).version();
}

OpenVdbBall openvdb_ball(const Sphere& sphere, double sigma, double half_width,
                         const std::string& scratch) {
  const cedar_vdb_plugin_api& api = io_detail::vdb_plugin(kSubject, kNeeds);
  // The half-float file size: what OpenVDB users store.
  const std::filesystem::path file =
      std::filesystem::path(scratch) / (".openvdb-ball-" + std::to_string(::getpid()) + ".vdb");
  cedar_vdb_ball ball{};
  std::array<char, 4096> error{};
  const double centre[3] = {sphere.centre[0], sphere.centre[1], sphere.centre[2]};
  if (api.ball(sphere.radius, centre, sigma, half_width, file.c_str(), &ball, error.data(),
               error.size()) != 0) {
    std::error_code ec;
    std::filesystem::remove(file, ec);
    throw Error(std::string(kSubject) + ": " + error.data());
  }
  OpenVdbBall r;
  r.image_seconds = ball.image_seconds;
  r.mesh_seconds = ball.mesh_seconds;
  r.active_voxels = ball.active_voxels;
  r.memory_bytes = ball.memory_bytes;
  r.mesh.vertices.reserve(ball.point_count);
  for (std::size_t i = 0; i < ball.point_count; ++i) {
    const float* p = ball.points + 3 * i;
    r.mesh.vertices.push_back(Vec<3>{{p[0], p[1], p[2]}});
  }
  // volumeToMesh winds its polygons inward: reverse each, and split each quad along a diagonal.
  for (std::size_t i = 0; i < ball.triangle_count; ++i) {
    const std::uint32_t* t = ball.triangles + 3 * i;
    r.mesh.simplices.push_back({t[0], t[2], t[1]});
  }
  for (std::size_t i = 0; i < ball.quad_count; ++i) {
    const std::uint32_t* q = ball.quads + 4 * i;
    r.mesh.simplices.push_back({q[0], q[2], q[1]});
    r.mesh.simplices.push_back({q[0], q[3], q[2]});
  }
  api.ball_free(&ball);

  std::error_code ec;
  r.file_bytes = static_cast<std::int64_t>(std::filesystem::file_size(file, ec));
  std::filesystem::remove(file, ec);
  if (r.file_bytes <= 0) throw Error(file.string() + ": OpenVDB wrote no file");
  return r;
}

}  // namespace cedar::experiments
