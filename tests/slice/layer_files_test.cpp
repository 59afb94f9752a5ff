// Issue 16 (include/cedar/io/layer_files.hpp): the layer files read back. The SVG parses (a small
// reader here, and /usr/bin/python3's xml.etree in read_layer_svg.py) into one <g> per layer with
// the layer's height and the same contours; the CLI file parses back to the same layers and
// polygons (dir by orientation, first point repeated); PNG masks read back with the PNG reader as
// layer_mask drew them; the `cedar slice` command writes each format, prints the JSON keys of
// docs/cli.md, and refuses bad input with clear errors and without writing anything.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/convert.hpp"
#include "cedar/io/layer_files.hpp"
#include "cedar/io/native.hpp"
#include "cedar/io/png.hpp"
#include "cedar/scene.hpp"
#include "cedar/slice.hpp"
#include "support/temp_dir.hpp"

namespace cedar::test {
namespace {

constexpr const char* kTorus =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"torus": {"center": [8, 8, 8], "axis": [0, 0, 1], "major": 4, "minor": 1.5}}})";

Cdr<3> torus_cdr(double sigma) {
  const Scene<3> scene = parse_scene_as<3>(kTorus, "torus");
  return to_cdr<3>(scene.shape, frame_covering<3>(*scene.domain, sigma),
                   Quant::from_delta(2 * sigma, 8));
}

std::vector<Layer> torus_layers(bool keep_sections) {
  SliceLayersOptions o;
  o.start = 6.0;
  o.keep_sections = keep_sections;
  return slice_layers(torus_cdr(0.25), 0.75, o);
}

std::vector<double> numbers(const std::string& text) {
  std::vector<double> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '-' || c == '.' || (c >= '0' && c <= '9')) {
      std::size_t used = 0;
      out.push_back(std::stod(text.substr(i), &used));
      i += used;
    } else {
      ++i;
    }
  }
  return out;
}

/// The value of attribute `name` in the tag text, or "".
std::string attribute(const std::string& tag, const std::string& name) {
  const std::size_t at = tag.find(" " + name + "=\"");
  if (at == std::string::npos) return "";
  const std::size_t from = at + name.size() + 3;
  return tag.substr(from, tag.find('"', from) - from);
}

TEST(LayerFiles, SvgReadsBackToTheSameLayersAndContours) {
  const std::vector<Layer> layers = torus_layers(false);
  ASSERT_GE(layers.size(), 4u);
  const Frame<2> frame = slice_frame(torus_cdr(0.25).frame, 2);
  const std::string svg = encode_layer_svg(layers, 2, frame);
  ASSERT_EQ(svg.rfind("<?xml", 0), 0u);
  const std::size_t root = svg.find("<svg ");
  ASSERT_NE(root, std::string::npos);
  const std::string root_tag = svg.substr(root, svg.find('>', root) - root);
  EXPECT_EQ(attribute(root_tag, "width"), "16mm");
  EXPECT_EQ(attribute(root_tag, "viewBox"), "0 -16 16 16");
  std::size_t pos = 0, count = 0;
  while ((pos = svg.find("<g ", pos)) != std::string::npos) {
    const std::string g = svg.substr(pos, svg.find('>', pos) - pos);
    const Layer& l = layers[count];
    char id[32];
    std::snprintf(id, sizeof id, "layer_%04zu", count);
    EXPECT_EQ(attribute(g, "id"), id);
    EXPECT_EQ(std::stod(attribute(g, "data-z")), l.z);
    EXPECT_EQ(std::stoi(attribute(g, "data-outer")), l.outer);
    EXPECT_EQ(std::stoi(attribute(g, "data-holes")), l.holes);
    const std::size_t end = svg.find("</g>", pos);
    const std::size_t path = svg.find("<path ", pos);
    if (l.contours.empty()) {
      EXPECT_TRUE(path == std::string::npos || path > end);
    } else {
      ASSERT_LT(path, end);
      const std::string tag = svg.substr(path, svg.find('>', path) - path);
      EXPECT_EQ(attribute(tag, "fill-rule"), "nonzero");
      const std::string d = attribute(tag, "d");
      // Subpaths "M x,y L x,y … Z", one per contour, (u, −v).
      std::size_t k = 0, from = 0;
      for (const Contour& c : l.contours) {
        const std::size_t z = d.find('Z', from);
        ASSERT_NE(z, std::string::npos);
        const std::vector<double> xy = numbers(d.substr(from, z - from));
        ASSERT_EQ(xy.size(), 2 * c.points.size()) << "contour " << k;
        for (std::size_t j = 0; j < c.points.size(); ++j) {
          EXPECT_EQ(xy[2 * j], c.points[j][0]);
          EXPECT_EQ(xy[2 * j + 1], -c.points[j][1]);
        }
        from = z + 1;
        ++k;
      }
    }
    pos = end;
    ++count;
  }
  EXPECT_EQ(count, layers.size());
}

struct CliLayer {
  double z = 0;
  std::vector<std::pair<int, std::vector<double>>> polylines;  // dir, x1 y1 … xn yn
};

/// A reader of Common Layer Interface 2.0 ASCII as the issue lists it.
std::vector<CliLayer> read_cli(const std::string& text, double& units) {
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  while (std::getline(in, line) && line != "$$HEADEREND") header.push_back(line);
  EXPECT_EQ(header.at(0), "$$HEADERSTART");
  EXPECT_EQ(header.at(1), "$$ASCII");
  EXPECT_EQ(header.at(2).rfind("$$UNITS/", 0), 0u);
  units = std::stod(header.at(2).substr(8));
  EXPECT_EQ(header.at(3), "$$VERSION/200");
  EXPECT_EQ(header.at(4).rfind("$$LAYERS/", 0), 0u);
  const std::size_t count = std::stoul(header.at(4).substr(9));
  std::getline(in, line);
  EXPECT_EQ(line, "$$GEOMETRYSTART");
  std::vector<CliLayer> layers;
  bool ended = false;
  while (std::getline(in, line)) {
    if (line == "$$GEOMETRYEND") {
      ended = true;
      break;
    }
    if (line.rfind("$$LAYER/", 0) == 0) {
      layers.push_back(CliLayer{std::stod(line.substr(8)), {}});
    } else if (line.rfind("$$POLYLINE/", 0) == 0) {
      std::vector<double> v;
      std::stringstream fields(line.substr(11));
      std::string f;
      while (std::getline(fields, f, ',')) v.push_back(std::stod(f));
      EXPECT_GE(v.size(), 3u);
      EXPECT_EQ(v[0], 1.0);  // id
      const auto n = static_cast<std::size_t>(v[2]);
      EXPECT_EQ(v.size(), 3 + 2 * n);
      EXPECT_FALSE(layers.empty());
      layers.back().polylines.emplace_back(static_cast<int>(v[1]),
                                           std::vector<double>(v.begin() + 3, v.end()));
    } else {
      ADD_FAILURE() << "unexpected line " << line;
    }
  }
  EXPECT_TRUE(ended);
  EXPECT_EQ(layers.size(), count);
  return layers;
}

TEST(LayerFiles, CliFileParsesBackToTheSamePolygons) {
  const std::vector<Layer> layers = torus_layers(false);
  double units = 0;
  const std::vector<CliLayer> back = read_cli(encode_cli_layers(layers), units);
  EXPECT_EQ(units, 1.0);
  ASSERT_EQ(back.size(), layers.size());
  std::size_t holes = 0;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    EXPECT_EQ(back[i].z, layers[i].z);
    ASSERT_EQ(back[i].polylines.size(), layers[i].contours.size());
    for (std::size_t k = 0; k < layers[i].contours.size(); ++k) {
      const Contour& c = layers[i].contours[k];
      const auto& [dir, xy] = back[i].polylines[k];
      EXPECT_EQ(dir, c.hole ? 0 : 1);
      holes += dir == 0;
      ASSERT_EQ(xy.size(), 2 * (c.points.size() + 1));
      for (std::size_t j = 0; j <= c.points.size(); ++j) {
        EXPECT_EQ(xy[2 * j], c.points[j % c.points.size()][0]);
        EXPECT_EQ(xy[2 * j + 1], c.points[j % c.points.size()][1]);
      }
      // dir agrees with the orientation of the polygon as read.
      double twice = 0;
      for (std::size_t j = 0; j + 1 <= c.points.size(); ++j)
        twice += xy[2 * j] * xy[2 * j + 3] - xy[2 * j + 2] * xy[2 * j + 1];
      EXPECT_EQ(twice > 0, dir == 1);
    }
  }
  EXPECT_GT(holes, 0u);
}

TEST(LayerFiles, PngMasksReadBackAsDrawn) {
  const std::vector<Layer> layers = torus_layers(true);
  TempDir dir("layer_masks");
  const std::string out = dir.file("masks/deeper");
  MaskOptions o;
  o.pixel = 0.1;
  write_layer_masks(out, layers, o);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/layer_%04zu.png", i);
    const RgbImage back = read_png(out + name);
    const RgbImage drawn = layer_mask(layers[i], o);
    EXPECT_EQ(back.width, 160);
    EXPECT_EQ(back.height, 160);
    ASSERT_EQ(back.pixels, drawn.pixels) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/layer_" + std::to_string(layers.size()) + ".png"));
}

// ---- the command ------------------------------------------------------------------------------

struct Result {
  int status;
  std::string out, err;
};

Result cedar(const std::string& args, const TempDir& dir) {
  const std::string out = dir.file("stdout"), err = dir.file("stderr");
  const int rc =
      std::system((std::string(CEDAR_CLI_PATH) + " " + args + " >" + out + " 2>" + err).c_str());
  const auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  return Result{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(out), slurp(err)};
}

TEST(LayerFiles, SliceCommandWritesEachFormatAndPrintsItsJson) {
  TempDir dir("slice_cli");
  write_native<3>(dir.file("t.cedar"), torus_cdr(0.25));
  const std::string in = dir.file("t.cedar");
  const Result svg = cedar("slice " + in + " --layer 0.75 --start 6 -o " + dir.file("t.svg"), dir);
  ASSERT_EQ(svg.status, 0) << svg.err;
  EXPECT_NE(svg.out.find("wrote"), std::string::npos);
  EXPECT_NE(svg.out.find("bound"), std::string::npos);
  const Result cli =
      cedar("slice " + in + " --layer 0.75 --start 6 --json -o " + dir.file("t.cli"), dir);
  ASSERT_EQ(cli.status, 0) << cli.err;
  const nlohmann::json j = nlohmann::json::parse(cli.out);
  for (const char* key : {"file", "output", "axis", "layer_height", "start", "bound", "layers"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["axis"], "z");
  const std::vector<Layer> layers = torus_layers(false);
  ASSERT_EQ(j["layers"].size(), layers.size());
  for (std::size_t i = 0; i < layers.size(); ++i) {
    const nlohmann::json& l = j["layers"][i];
    for (const char* key : {"z", "outer", "holes", "area", "perimeter", "bound"})
      EXPECT_TRUE(l.contains(key)) << key;
    EXPECT_EQ(l["z"].get<double>(), layers[i].z);
    EXPECT_EQ(l["outer"].get<int>(), layers[i].outer);
    EXPECT_EQ(l["holes"].get<int>(), layers[i].holes);
    EXPECT_EQ(l["bound"].get<double>(), layers[i].bound);
  }
  std::ifstream file(dir.file("t.cli"));
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_EQ(text.str(), encode_cli_layers(layers));
  // Another axis and a directory of masks.
  const Result masks = cedar(
      "slice " + in + " --layer 2 --axis x --pixel 0.5 --uncertain -o " + dir.file("m") + "/", dir);
  ASSERT_EQ(masks.status, 0) << masks.err;
  EXPECT_TRUE(std::filesystem::exists(dir.file("m/layer_0000.png")));
  EXPECT_EQ(read_png(dir.file("m/layer_0007.png")).width, 32);
  EXPECT_FALSE(std::filesystem::exists(dir.file("m/layer_0008.png")));
}

TEST(LayerFiles, SliceCommandRefusesBadInput) {
  TempDir dir("slice_cli_bad");
  write_native<3>(dir.file("t.cedar"), torus_cdr(0.5));
  const std::string in = dir.file("t.cedar");
  const std::string out = dir.file("o.svg");
  const auto refused = [&](const std::string& args, const std::string& says) {
    const Result r = cedar("slice " + args, dir);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.err.find("cedar: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  };
  refused(in + " --layer 0 -o " + out, "layer height must be a finite number > 0");
  refused(in + " --layer -0.2 -o " + out, "layer height must be a finite number > 0");
  refused(in + " --layer 17 -o " + out, "larger than the domain's extent 16");
  refused(in + " --layer 0.2 --axis w -o " + out, "--axis: expected x, y, z");
  refused(in + " --layer 0.2 --axis 3 -o " + out, "--axis");
  refused(in + " --layer 0.2 --start 20 -o " + out, "no layer");
  refused(in + " --layer 0.2 -o " + dir.file("o.stl"), "writes .svg, .cli or a directory");
  refused(dir.file("missing.cedar") + " --layer 0.2 -o " + out, "missing.cedar");
  refused(in + " -o " + out, "--layer");
  const Scene<2> disk = parse_scene_as<2>(
      R"({"dimension": 2, "domain": {"min": [0, 0], "max": [16, 16]},
          "shape": {"ball": {"center": [8, 8], "radius": 5}}})",
      "disk");
  write_native<2>(dir.file("d.cedar"), to_cdr<2>(disk.shape, frame_covering<2>(*disk.domain, 0.5),
                                                 Quant::from_delta(1.0, 8)));
  refused(dir.file("d.cedar") + " --layer 0.2 -o " + out, "cedar slice cuts 3-D CDRs");
}

}  // namespace
}  // namespace cedar::test
