// A first program with cedar's library: build a shape, evaluate it on a box, read a scene.
// Built with the project (build/release/examples/tour) and run by the test suite.

#include <cstdio>

#include <cedar/scene.hpp>

int main() {
  using namespace cedar;
  // A ball of radius 5 with a square hole through it.
  const Shape<3> part = ball<3>(IBox<3>{{8.0, 8.0, 8.0}}, 5.0) -
                        box<3>(IBox<3>{{8.0, 8.0, 8.0}}, IBox<3>{{1.0, 1.0, 9.0}});
  // Interval evaluation on a box certifies where the whole box lies.
  const IBox<3> cell{{Interval(1.5, 2.0), Interval(8.0, 8.5), Interval(8.0, 8.5)}};
  const Interval d = part.eval(cell);
  std::printf("on the box: %s -> %s\n", to_string(d).c_str(),
              d.lo > 0   ? "outside, that far from the boundary at least"
              : d.hi < 0 ? "inside, that deep at least"
                         : "undecided");
  std::printf("%s", part.describe().c_str());
  // The same from a scene file.
  const AnyScene scene = load_scene(CEDAR_EXAMPLES_DIR "/ball.json");
  std::printf("ball.json has dimension %d\n", dimension(scene));
  return d.lo > 0 ? 0 : 1;
}
