// README "The library": a scene → a CDR → its checks → a mesh → a file. Built and run by the test
// suite (examples.readme_pipeline), and the README's snippet must equal the lines between the
// markers below (examples.readme_snippet), so the README shows a program that compiles and works.
// Usage: readme_pipeline SCENE.json OUT.stl

#include <cstdio>
#include <exception>
#include <variant>

#include <cedar/convert.hpp>
#include <cedar/io/mesh_io.hpp>
#include <cedar/mesh_extract.hpp>
#include <cedar/properties.hpp>
#include <cedar/scene.hpp>

int main(int argc, char** argv) try {
  if (argc != 3) return std::fprintf(stderr, "usage: readme_pipeline SCENE.json OUT.stl\n"), 2;
  const char* scene_path = argv[1];
  const char* stl_path = argv[2];
  // README begin
  using namespace cedar;
  const Scene<3> scene = std::get<Scene<3>>(load_scene(scene_path));
  const double sigma = 0.5;                             // cell size, mm
  const Quant quant = Quant::from_delta(2 * sigma, 8);  // clip at δ = 2σ, 8 bits a value
  const Frame<3> frame = frame_for<3>(scene, sigma, quant);
  const Cdr<3> cdr = to_cdr<3>(scene.shape, frame, quant);
  const PropertyReport correct = check_correct<3>(cdr, scene.shape);
  const PropertyReport consistent = check_consistent<3>(cdr);
  const Mesh<3> mesh = to_mesh<3>(cdr);
  write_mesh<3>(stl_path, mesh);
  std::printf("%zu triangles; correct: %s, consistent: %s\n", mesh.simplices.size(),
              correct.ok() ? "yes" : "no", consistent.ok() ? "yes" : "no");
  // README end
  return correct.ok() && consistent.ok() ? 0 : 1;
} catch (const std::exception& e) {  // cedar::Error, or a scene that is not 3-D
  std::fprintf(stderr, "readme_pipeline: %s\n", e.what());
  return 1;
}
