// cedar render IN -o OUT.png [--axis A --slice I] [--shape SCENE] [--cell-px P]
// SPEC §8 "Pictures", §9: a PNG picture of a 2-D image, or of one slice of a 3-D image, drawn
// like the seed's figures (include/cedar/render.hpp), with the true boundary of a scene's shape.

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>

#include <nlohmann/json.hpp>

#include "cedar/error.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/png.hpp"
#include "cedar/render.hpp"
#include "cedar/scene.hpp"
#include "commands.hpp"
#include "output.hpp"

namespace cedar::cli {
namespace {

struct RenderArgs {
  std::string input, output, scene;
  int axis = 2, cell_px = 0;
  std::int64_t slice = -1;
  bool slice_given = false, axis_given = false, json = false;
};

template <class Image>
void render_one(const Image& image, const RenderArgs& a, const std::optional<AnyScene>& scene) {
  constexpr int n = image_dimension<std::decay_t<decltype(image)>>;
  if constexpr (n != 2 && n != 3) {
    (void)scene;
    throw Error(a.input +
                ": only 2-D images and slices of 3-D images can be rendered, this one is " +
                std::to_string(n) + "-D");
  } else {
    if (n == 2 && (a.axis_given || a.slice_given))
      throw Error(a.input + ": --axis and --slice apply to 3-D images; this one is 2-D");
    RenderOptions o;
    o.cell_px = a.cell_px;
    o.axis = a.axis;
    if (a.slice_given) o.slice = a.slice;
    const Shape<n>* shape = nullptr;
    if (scene) {
      shape = std::visit(
          [&](const auto& s) -> const Shape<n>* {
            if constexpr (std::is_same_v<std::decay_t<decltype(s)>, Scene<n>>) {
              return &s.shape;
            } else {
              throw Error(a.scene + ": dimension: the scene is " +
                          std::to_string(dimension(*scene)) + "-D, the image " + a.input + " is " +
                          std::to_string(n) + "-D");
            }
          },
          *scene);
    }
    RgbImage picture;
    try {
      picture = render<n>(image, o, shape);
    } catch (const Error& e) {
      throw Error(a.input + ": " + e.what());
    }
    write_png(a.output, picture);
    if (a.json) {
      std::error_code ec;
      const std::uint64_t bytes = std::filesystem::is_regular_file(a.output, ec)
                                      ? std::filesystem::file_size(a.output, ec)
                                      : 0;
      const nlohmann::json j = {{"output", a.output},
                                {"width", picture.width},
                                {"height", picture.height},
                                {"bytes_on_disk", bytes}};
      summary_stream(a.output) << j.dump(2) << "\n";
      return;
    }
    summary_stream(a.output) << "wrote " << a.output << ": " << picture.width << " x "
                             << picture.height << " pixels\n";
  }
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "render", "Draw a 2-D image, or a slice of a 3-D image, as a PNG picture (SPEC §8)");
  auto a = std::make_shared<RenderArgs>();
  cmd->add_option("IN", a->input, "Input image file (.cedar, .nrrd, .mha, .mhd, .vdb)")->required();
  cmd->add_option("-o,--output", a->output, "Output picture (.png)")->required();
  cmd->add_option("--axis", a->axis, "3-D: the axis across which to slice")
      ->check(CLI::Range(0, 2))
      ->capture_default_str();
  cmd->add_option("--slice", a->slice, "3-D: the slice's cell index along the axis (default: N/2)");
  cmd->add_option("--shape", a->scene, "Scene file whose true boundary is traced in green");
  cmd->add_option("--cell-px", a->cell_px,
                  "Pixels per cell side (default: about 800 px wide, >= 4)")
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--json", a->json, "Print what was written as one JSON object");
  cmd->callback([a, cmd] {
    a->axis_given = cmd->count("--axis") > 0;
    a->slice_given = cmd->count("--slice") > 0;
    const std::string& out = a->output;  // before any work (issue 11, bug 7)
    const bool png = out.size() >= 4 && (out.compare(out.size() - 4, 4, ".png") == 0 ||
                                         out.compare(out.size() - 4, 4, ".PNG") == 0);
    if (!png) throw Error(out + ": output: cedar render writes a .png picture, not this extension");
    refuse_output_over_input(out, {a->input, a->scene});
    std::optional<AnyScene> scene;
    if (!a->scene.empty()) scene = load_scene(a->scene);
    // A slice of a 3-D .cedar reads only the chunks the slice's plane touches (issue 17); the
    // image keeps the file's frame, so the picture is the same bytes as from the whole image.
    std::optional<AnyImage> image;
    const bool native =
        image_format_of(a->input).value_or(ImageFormat::native) == ImageFormat::native;
    if (native) {
      const NativeInfo h = read_native_info(a->input);
      if (h.dimension == 3 && h.version >= 2) {
        const std::int64_t slice =
            a->slice_given ? a->slice : h.size[static_cast<std::size_t>(a->axis)] / 2;
        if (slice >= 0 && slice < h.size[static_cast<std::size_t>(a->axis)]) {
          CellBox box{{0, 0, 0}, h.size};
          box.lo[static_cast<std::size_t>(a->axis)] = slice;
          box.hi[static_cast<std::size_t>(a->axis)] = slice + 1;
          image = read_region(a->input, box, {}, false).image;
        }
      }
    }
    if (!image) image = read_image(a->input);
    std::visit([&](const auto& im) { render_one(im, *a, scene); }, *image);
  });
}

}  // namespace cedar::cli
