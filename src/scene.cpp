// SPEC §2: the scene-file reader. Two passes: a SAX pass that rejects malformed JSON, number
// overflow and duplicate keys with the JSON path and line:column, then a DOM pass that builds the
// shape through the validating builders of shape.hpp, prefixing their messages with the path.

#include "cedar/scene.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"

namespace cedar {
namespace {

using json = nlohmann::json;

// A message may quote a key or a type the file spelt with control characters (\u0000 would cut
// the message short): those are written as \uXXXX (issue 11).
std::string escape_control(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string strip_nlohmann_prefix(std::string what) {
  if (!what.empty() && what[0] == '[') {
    const auto close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
  }
  if (what.rfind("parse error at line", 0) == 0) {
    const auto colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
  }
  return what;
}

// The deepest nesting of JSON objects and arrays a scene may have (each nested shape takes two).
constexpr std::size_t kMaxSceneDepth = 1000;

// SAX pass: syntax, overflow and duplicate keys, with the JSON path of the offending value.
class Checker : public nlohmann::json_sax<json> {
 public:
  Checker(std::string_view text, const std::string& source) : text_(text), source_(source) {}
  const std::string& error() const { return error_; }

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    value();
    frames_.push_back(Frame{false, -1, {}, {}});
    return shallow();
  }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    f.key = k;
    if (!f.keys.insert(k).second) {
      error_ =
          escape_control(source_ + ": " + path() + ": duplicate key (each key may appear once)");
      return false;
    }
    return true;
  }
  bool end_object() override {
    frames_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    value();
    frames_.push_back(Frame{true, -1, {}, {}});
    return shallow();
  }
  bool end_array() override {
    frames_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& ex) override {
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < position && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = strip_nlohmann_prefix(ex.what());
    if (ex.id == 406) what += " (numbers must be finite)";
    const std::string where = path();
    error_ = source_ + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
             (where.empty() ? "" : where + ": ") + "malformed JSON: " + what;
    return false;
  }

 private:
  struct Frame {
    bool array;
    long index;
    std::string key;
    std::unordered_set<std::string> keys;
  };
  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return true;
  }
  // Issue 11, bug 1: the shape tree is built, compiled and printed by recursion, so nesting is
  // limited here, before the DOM is built (10 000 nested unions overflowed the stack).
  bool shallow() {
    if (frames_.size() <= kMaxSceneDepth) return true;
    std::string where = path();
    if (where.size() > 80) where = where.substr(0, 80) + "...";
    error_ = source_ + ": " + where + ": nested more than " + std::to_string(kMaxSceneDepth) +
             " levels deep (objects and arrays; cedar's limit, about " +
             std::to_string(kMaxSceneDepth / 2) +
             " nested shapes): flatten the scene, e.g. one "
             "union of many shapes instead of unions of unions";
    return false;
  }
  std::string path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.array) {
        if (f.index >= 0) p += "[" + std::to_string(f.index) + "]";
      } else if (!f.key.empty()) {
        if (!p.empty()) p += ".";
        p += f.key;
      }
    }
    return p;
  }

  std::string_view text_;
  const std::string& source_;
  std::vector<Frame> frames_;
  std::string error_;
};

std::string type_of(const json& j) {
  if (j.is_number()) return "a number";
  if (j.is_array()) return "an array of " + std::to_string(j.size());
  if (j.is_object()) return "an object";
  if (j.is_string()) return "a string";
  if (j.is_boolean()) return "a boolean";
  return "null";
}

// An error of the parser itself, already carrying source and path (build() must not re-prefix).
class ParseError : public Error {
 public:
  using Error::Error;
};

const char* const kShapeTypes =
    "ball, box, rounded_box, half_space, capsule, cylinder, torus, union, intersection, "
    "difference, complement, offset, translate, rotate, scale";

template <int n>
class Parser {
 public:
  explicit Parser(const std::string& source) : source_(source) {}

  Scene<n> scene(const json& root) {
    check_keys(root, "", {"dimension", "shape"}, {"domain", "description", "expect"});
    std::optional<Box<n>> domain;
    if (root.contains("domain")) domain = parse_domain(root["domain"], "domain");
    std::string description;
    if (root.contains("description")) {
      if (!root["description"].is_string())
        fail("description", "must be a string, got " + type_of(root["description"]));
      description = root["description"].get<std::string>();
    }
    std::optional<SceneExpect> expect;
    if (root.contains("expect")) expect = parse_expect(root["expect"], "expect");
    Shape<n> shape = node(root["shape"], "shape");
    return Scene<n>{std::move(shape), domain, std::move(description), expect};
  }

 private:
  const std::string& source_;

  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    throw ParseError(escape_control(source_ + ": " + path + ": " + problem));
  }

  // The object must have every key of `required`, and no keys beyond `required` + `optional`.
  void check_keys(const json& j, const std::string& path,
                  std::initializer_list<const char*> required,
                  std::initializer_list<const char*> optional = {}) const {
    const std::string at = path.empty() ? "" : path + ".";
    if (!j.is_object()) fail(path.empty() ? "scene" : path, "must be an object, got " + type_of(j));
    std::string expected;
    for (const char* k : required) expected += std::string(expected.empty() ? "" : ", ") + k;
    for (const char* k : optional) expected += std::string(expected.empty() ? "" : ", ") + k;
    for (const auto& [key, value] : j.items()) {
      bool known = false;
      for (const char* k : required) known = known || key == k;
      for (const char* k : optional) known = known || key == k;
      if (!known) fail(at + key, "unknown key (expected " + expected + ")");
    }
    for (const char* k : required) {
      if (!j.contains(k)) fail(at + k, "missing");
    }
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, "must be a number, got " + type_of(j));
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(path, "must be finite");
    return x;
  }

  Interval scalar(const json& j, const std::string& path) const {
    if (j.is_number()) return Interval(number(j, path));
    if (j.is_array() && j.size() == 2 && j[0].is_number() && j[1].is_number()) {
      const double lo = number(j[0], path + "[0]"), hi = number(j[1], path + "[1]");
      if (!(lo <= hi)) {
        fail(path, "an interval [lo, hi] needs lo <= hi, got [" + detail::format_number(lo) + ", " +
                       detail::format_number(hi) + "]");
      }
      return Interval(lo, hi);
    }
    fail(path, "must be a number or an interval [lo, hi], got " + type_of(j));
  }

  IBox<n> vector(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != static_cast<std::size_t>(n)) {
      fail(path, "must be an array of " + std::to_string(n) +
                     " scalars (the scene's dimension), got " + type_of(j));
    }
    IBox<n> v;
    for (int i = 0; i < n; ++i)
      v[i] = scalar(j[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]");
    return v;
  }

  Box<n> parse_domain(const json& j, const std::string& path) const {
    check_keys(j, path, {"min", "max"});
    Box<n> b;
    for (const char* side : {"min", "max"}) {
      const json& v = j[side];
      const std::string p = path + "." + side;
      if (!v.is_array() || v.size() != static_cast<std::size_t>(n)) {
        fail(p, "must be an array of " + std::to_string(n) +
                    " numbers (the scene's dimension), got " + type_of(v));
      }
      for (int i = 0; i < n; ++i) {
        const double x = number(v[static_cast<std::size_t>(i)], p + "[" + std::to_string(i) + "]");
        (side[1] == 'i' ? b.lo : b.hi)[i] = x;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!(b.lo[i] < b.hi[i])) {
        fail(path + ".max[" + std::to_string(i) + "]",
             "must be > domain.min[" + std::to_string(i) + "] (" + detail::format_number(b.lo[i]) +
                 "), got " + detail::format_number(b.hi[i]));
      }
    }
    return b;
  }

  // A count: a JSON integer 0 ≤ k ≤ 10⁶ (a number with a fraction, or beyond that, is refused).
  int count(const json& j, const std::string& path) const {
    constexpr std::int64_t kMaxCount = 1000000;
    const bool in_range = j.is_number_unsigned() ? j.get<std::uint64_t>() <= kMaxCount
                          : j.is_number_integer()
                              ? j.get<std::int64_t>() >= 0 && j.get<std::int64_t>() <= kMaxCount
                              : false;
    if (!in_range) {
      const std::string got = j.is_number_unsigned()  ? std::to_string(j.get<std::uint64_t>())
                              : j.is_number_integer() ? std::to_string(j.get<std::int64_t>())
                              : j.is_number()         ? detail::format_number(j.get<double>())
                                                      : type_of(j);
      fail(path, "must be an integer 0.." + std::to_string(kMaxCount) + ", got " + got);
    }
    return static_cast<int>(j.get<std::int64_t>());
  }

  SceneExpect parse_expect(const json& j, const std::string& path) const {
    if constexpr (n == 3) {
      check_keys(j, path, {"components"}, {"cavities", "genus"});
    } else {
      if (j.is_object() && j.contains("genus"))
        fail(path + ".genus",
             "only 3-D scenes state a genus, this one has dimension " + std::to_string(n));
      check_keys(j, path, {"components"}, {"cavities"});
    }
    SceneExpect e;
    e.components = count(j["components"], path + ".components");
    if (j.contains("cavities")) e.cavities = count(j["cavities"], path + ".cavities");
    if (j.contains("genus")) e.genus = count(j["genus"], path + ".genus");
    return e;
  }

  // Runs a builder; its "<field>: <problem>" errors become "<source>: <path>.<field>: <problem>".
  template <class F>
  Shape<n> build(const std::string& path, F&& f) const {
    try {
      return f();
    } catch (const ParseError&) {
      throw;
    } catch (const Error& e) {
      throw ParseError(escape_control(source_ + ": " + path) + "." + e.what());
    }
  }

  std::vector<Shape<n>> list(const json& j, const std::string& path, std::size_t at_least,
                             const char* what) const {
    if (!j.is_array()) fail(path, std::string("must be an array of shapes, got ") + type_of(j));
    if (j.size() < at_least) fail(path, what);
    std::vector<Shape<n>> r;
    for (std::size_t i = 0; i < j.size(); ++i)
      r.push_back(node(j[i], path + "[" + std::to_string(i) + "]"));
    return r;
  }

  Shape<n> node(const json& j, const std::string& path) const {
    if (!j.is_object() || j.size() != 1) {
      std::string got = type_of(j);
      if (j.is_object()) {
        got = "an object with " + std::to_string(j.size()) + " keys";
        if (!j.empty()) {
          got += " (";
          bool first = true;
          for (const auto& [key, value] : j.items())
            got += (first ? "" : ", ") + key, first = false;
          got += ")";
        }
      }
      fail(path, "a shape must be an object with exactly one key, its type; got " + got);
    }
    const std::string type = j.begin().key();
    const json& body = j.begin().value();
    const std::string p = path + "." + type;
    const auto at = [&](const char* key) { return p + "." + key; };

    if (type == "ball") {
      check_keys(body, p, {"center", "radius"});
      return build(p, [&] {
        return ball<n>(vector(body["center"], at("center")), scalar(body["radius"], at("radius")));
      });
    }
    if (type == "box") {
      check_keys(body, p, {"center", "half"});
      return build(p, [&] {
        return box<n>(vector(body["center"], at("center")), vector(body["half"], at("half")));
      });
    }
    if (type == "rounded_box") {
      check_keys(body, p, {"center", "half", "radius"});
      return build(p, [&] {
        return rounded_box<n>(vector(body["center"], at("center")),
                              vector(body["half"], at("half")),
                              scalar(body["radius"], at("radius")));
      });
    }
    if (type == "half_space") {
      check_keys(body, p, {"normal", "offset"});
      return build(p, [&] {
        return half_space<n>(vector(body["normal"], at("normal")),
                             scalar(body["offset"], at("offset")));
      });
    }
    if (type == "capsule") {
      check_keys(body, p, {"a", "b", "radius"});
      return build(p, [&] {
        return capsule<n>(vector(body["a"], at("a")), vector(body["b"], at("b")),
                          scalar(body["radius"], at("radius")));
      });
    }
    if (type == "cylinder" || type == "torus") {
      if constexpr (n == 3) {
        if (type == "cylinder") {
          check_keys(body, p, {"center", "axis", "radius", "half_length"});
          return build(p, [&] {
            return cylinder(vector(body["center"], at("center")), vector(body["axis"], at("axis")),
                            scalar(body["radius"], at("radius")),
                            scalar(body["half_length"], at("half_length")));
          });
        }
        check_keys(body, p, {"center", "axis", "major", "minor"});
        return build(p, [&] {
          return torus(vector(body["center"], at("center")), vector(body["axis"], at("axis")),
                       scalar(body["major"], at("major")), scalar(body["minor"], at("minor")));
        });
      } else {
        fail(p, type + " is defined only in 3 dimensions; this scene has dimension " +
                    std::to_string(n));
      }
    }
    if (type == "union") {
      auto parts = list(body, p, 1, "must list at least one shape");
      return build(p, [&] { return unite<n>(parts); });
    }
    if (type == "intersection") {
      auto parts = list(body, p, 1, "must list at least one shape");
      return build(p, [&] { return intersection<n>(parts); });
    }
    if (type == "difference") {
      auto parts =
          list(body, p, 2, "must list the shape and at least one shape to subtract from it");
      return build(p, [&] {
        return difference<n>(parts[0], std::vector<Shape<n>>(parts.begin() + 1, parts.end()));
      });
    }
    if (type == "complement") {
      Shape<n> inner = node(body, p);
      return build(p, [&] { return complement<n>(inner); });
    }
    if (type == "offset") {
      check_keys(body, p, {"by", "shape"});
      Shape<n> inner = node(body["shape"], at("shape"));
      return build(p, [&] { return offset<n>(inner, scalar(body["by"], at("by"))); });
    }
    if (type == "translate") {
      check_keys(body, p, {"by", "shape"});
      Shape<n> inner = node(body["shape"], at("shape"));
      return build(p, [&] { return translate<n>(inner, vector(body["by"], at("by"))); });
    }
    if (type == "rotate") {
      if constexpr (n == 2) {
        check_keys(body, p, {"degrees", "shape"});
        Shape<2> inner = node(body["shape"], at("shape"));
        return build(p, [&] { return rotate(inner, scalar(body["degrees"], at("degrees"))); });
      } else if constexpr (n == 3) {
        check_keys(body, p, {"axis", "degrees", "shape"});
        Shape<3> inner = node(body["shape"], at("shape"));
        return build(p, [&] {
          return rotate(inner, vector(body["axis"], at("axis")),
                        scalar(body["degrees"], at("degrees")));
        });
      } else {
        fail(p, "rotate is defined in 2 and 3 dimensions; this scene has dimension " +
                    std::to_string(n));
      }
    }
    if (type == "scale") {
      check_keys(body, p, {"by", "shape"});
      Shape<n> inner = node(body["shape"], at("shape"));
      const json& by = body["by"];
      if (by.is_number()) return build(p, [&] { return scale<n>(inner, scalar(by, at("by"))); });
      if (!by.is_array())
        fail(at("by"), "must be a number (uniform) or an array of " + std::to_string(n) +
                           " scalars (per axis), got " + type_of(by));
      return build(p, [&] { return scale<n>(inner, vector(by, at("by"))); });
    }
    fail(path, "unknown shape type '" + type + "' (expected one of: " + kShapeTypes + ")");
  }
};

template <int n>
AnyScene parse_as(const json& root, const std::string& source) {
  return Parser<n>(source).scene(root);
}

}  // namespace

AnyScene parse_scene(std::string_view text, const std::string& source) {
  Checker checker(text, source);
  json::sax_parse(text, &checker);
  if (!checker.error().empty()) throw Error(checker.error());
  const json root = json::parse(text);
  if (!root.is_object()) throw Error(source + ": scene: must be an object, got " + type_of(root));
  if (!root.contains("dimension")) throw Error(source + ": dimension: missing");
  const json& d = root["dimension"];
  if (!d.is_number_integer() && !d.is_number_unsigned()) {
    throw Error(source + ": dimension: must be an integer from 1 to 4, got " + type_of(d));
  }
  switch (d.get<long long>()) {
    case 1:
      return parse_as<1>(root, source);
    case 2:
      return parse_as<2>(root, source);
    case 3:
      return parse_as<3>(root, source);
    case 4:
      return parse_as<4>(root, source);
    default:
      throw Error(source + ": dimension: must be an integer from 1 to 4, got " + d.dump());
  }
}

AnyScene load_scene(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(path + ": cannot read: is a directory, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open for reading: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(path + ": read error");
  const std::string bytes = text.str();
  if (const std::size_t nul = bytes.find('\0'); nul != std::string::npos) {
    throw Error(path + ": not a text file (a NUL byte at offset " + std::to_string(nul) +
                "): a scene is JSON text (docs/scene.md)");
  }
  return parse_scene(bytes, path);
}

}  // namespace cedar
