// SPEC §9: OpenVDB level sets in and out (include/cedar/io/vdb.hpp). Compiled only when OpenVDB
// is found. The sample ↔ image mapping and the SPEC §3.1 quantisation are those of volume.cpp
// (certified there); OpenVDB itself is in the plugin libcedar_vdb.so (src/io/vdb_plugin.cpp,
// loaded on first use by plugin_loader.cpp), which only moves float32 samples between a
// FloatGrid and the plain buffers of src/io/vdb_plugin_abi.h.

#include "cedar/io/vdb.hpp"

#include <unistd.h>
#include <xxhash.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "cedar/detail/format.hpp"
#include "core/atomic_file.hpp"
#include "io/plugin_loader.hpp"
#include "io/vdb_plugin_abi.h"
#include "volume.hpp"

namespace cedar {
namespace {

using io_detail::SampleType;
using io_detail::Volume;

/// float32 holds γ·u to ½ ulp: u is recovered exactly while |u|·2⁻²⁴ < ¼.
constexpr std::int32_t kMaxExactM = std::int32_t{1} << 21;
/// A foreign grid's bounding box is read densely (4 bytes a voxel): at most 2²⁸ voxels (1 GiB).
constexpr std::int64_t kMaxDenseVoxels = std::int64_t{1} << 28;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

}  // namespace

namespace io_detail {

const cedar_vdb_plugin_api& vdb_plugin(const std::string& subject, const std::string& needs) {
  const auto entry = reinterpret_cast<cedar_vdb_plugin_entry>(
      plugin_symbol("cedar_vdb", CEDAR_VDB_PLUGIN_ENTRY, subject, needs));
  const cedar_vdb_plugin_api* api = entry();
  if (api == nullptr || api->abi != CEDAR_VDB_PLUGIN_ABI) {
    throw Error(subject + ": " + needs + ": its interface version is " +
                (api ? std::to_string(api->abi) : std::string("unknown")) + ", this cedar needs " +
                std::to_string(CEDAR_VDB_PLUGIN_ABI) +
                " (a plugin of another cedar build: reinstall, or set CEDAR_PLUGIN_DIR)");
  }
  return *api;
}

}  // namespace io_detail

namespace {

/// The message buffer of a plugin call.
struct PluginError {
  std::array<char, 4096> text{};
};

/// Reads the grid that `r` holds into a CDR (the dense box: cedar's own cells, or the foreign
/// grid's active voxels grown by one).
Cdr<3> read_grid(const cedar_vdb_plugin_api& api, const cedar_vdb_reader* r,
                 const VolumeReadOptions& options, const std::string& path) {
  const std::string name = api.read_name(r);
  std::map<std::string, std::string> keys;
  for (std::size_t i = 0; i < api.read_key_count(r); ++i)
    keys[api.read_key(r, i)] = api.read_value(r, i);
  Volume v;
  std::array<std::int32_t, 3> lo{};
  std::vector<std::int64_t> size(3);
  if (keys.count("kind")) {
    // cedar's own: the domain is cells 0 ≤ p < N (voxel index p ↔ cell p).
    const std::vector<std::string> words = io_detail::split_words(keys["size"]);
    if (words.size() != 3) fail(path, "cedar_size: must hold 3 sizes, got '" + keys["size"] + "'");
    std::int64_t cells = 1;
    for (int i = 0; i < 3; ++i) {
      std::int64_t s = 0;
      if (!io_detail::parse_int(words[static_cast<std::size_t>(i)], s) || s < 1 ||
          s > (std::int64_t{1} << 30))
        fail(path, "cedar_size: '" + keys["size"] + "' is not a valid size");
      size[static_cast<std::size_t>(i)] = s;
      cells *= s;
      if (cells > kMaxDenseVoxels)
        fail(path, "cedar_size: more than " + std::to_string(kMaxDenseVoxels) + " cells");
    }
  } else {
    std::int32_t min[3], max[3];
    if (api.read_active_box(r, min, max) == 0) fail(path, "grid " + name + ": no active voxels");
    // One voxel of margin: the border samples are then background (outside the band).
    std::int64_t cells = 1;
    for (int i = 0; i < 3; ++i) {
      lo[static_cast<std::size_t>(i)] = min[i] - 1;
      size[static_cast<std::size_t>(i)] =
          static_cast<std::int64_t>(max[i]) - static_cast<std::int64_t>(min[i]) + 3;
      cells *= size[static_cast<std::size_t>(i)];
      if (cells > kMaxDenseVoxels) {
        fail(path, "grid " + name + ": the active voxels span more than " +
                       std::to_string(kMaxDenseVoxels) + " voxels");
      }
    }
  }
  v.dimension = 3;
  v.size = size;
  v.type = SampleType::float32;
  v.data.resize(static_cast<std::size_t>(v.count() * 4));
  PluginError error;
  if (api.read_dense(r, lo.data(), size.data(), reinterpret_cast<unsigned char*>(v.data.data()),
                     error.text.data(), error.text.size()) != 0)
    fail(path, error.text.data());
  v.keys = std::move(keys);
  v.sigma = api.read_voxel_size(r);
  const double index[3] = {static_cast<double>(lo[0]), static_cast<double>(lo[1]),
                           static_cast<double>(lo[2])};
  double first[3];
  api.index_to_world(r, index, first);
  v.first_sample = {first[0], first[1], first[2]};
  io_detail::check_geometry(v, path, "grid bounding box", "grid voxel size", "grid transform");
  AnyImage image = io_detail::image_of(v, options, path);
  if (Cdr<3>* cdr = std::get_if<Cdr<3>>(&image)) return std::move(*cdr);
  fail(path,
       "cedar_kind: a .vdb holds a cdr, not " +
           std::string(std::visit([](const auto& im) { return image_kind_name(im.kind); }, image)));
}

/// OpenVDB stamps every file with a random UUID (36 ASCII characters after the magic, version
/// numbers and the grid-offsets flag, at byte 21). cedar's writers give the same bytes for the
/// same image, so the UUID is replaced by one derived from the rest of the file (XXH64).
void deterministic_uuid(std::vector<std::byte>& bytes) {
  constexpr std::size_t kAt = 21, kLength = 36;
  if (bytes.size() < kAt + kLength) return;
  const auto ch = [&](std::size_t k) { return static_cast<char>(bytes[kAt + k]); };
  if (ch(8) != '-' || ch(13) != '-' || ch(18) != '-' || ch(23) != '-') return;  // not a UUID
  const std::byte* rest = bytes.data() + kAt + kLength;
  const std::size_t rest_bytes = bytes.size() - kAt - kLength;
  const std::uint64_t a = XXH64(rest, rest_bytes, 0), b = XXH64(rest, rest_bytes, 1);
  char text[40];
  std::snprintf(
      text, sizeof text, "%08llx-%04llx-%04llx-%04llx-%012llx",
      static_cast<unsigned long long>(a >> 32), static_cast<unsigned long long>((a >> 16) & 0xFFFF),
      static_cast<unsigned long long>(a & 0xFFFF), static_cast<unsigned long long>(b >> 48),
      static_cast<unsigned long long>(b & 0xFFFFFFFFFFFFull));
  for (std::size_t k = 0; k < kLength; ++k) bytes[kAt + k] = static_cast<std::byte>(text[k]);
}

}  // namespace

void write_vdb(const std::string& path, const Cdr<3>& cdr, int threads) {
  const cedar_vdb_plugin_api& api = io_detail::vdb_plugin(path);
  Quant q;
  try {
    q = Quant::make(cdr.quant.gamma, cdr.quant.m, cdr.quant.bits);
  } catch (const Error& err) {
    fail(path, std::string("image.quant.") + err.what());
  }
  if (q.m > kMaxExactM) {
    fail(path, "m = " + std::to_string(q.m) +
                   ": a .vdb stores float32 distances, which hold "
                   "gamma * u exactly enough to re-import only for m <= 2^21 (at most 22 bits)");
  }
  // The cedar key/values (the same as NRRD's); the grid holds distances (cedar_values =
  // distance), and the checksum covers that key too, over the integer values (checksum_of).
  Volume keys = io_detail::volume_header_of(AnyImage(cdr), VolumeValues::integers, path);
  keys.keys["values"] = "distance";
  io_detail::SampleStreamOptions stream;
  stream.exec.threads = threads;
  keys.keys["checksum"] = io_detail::stream_samples(AnyImage(cdr), keys, stream,
                                                    [](std::span<const std::byte>, bool) {});
  std::vector<const char*> names, values;
  for (const auto& [key, value] : keys.keys) {
    names.push_back(key.c_str());
    values.push_back(value.c_str());
  }
  // OpenVDB writes to a path: a temporary file next to the target, read back and written
  // atomically (temp + fsync + rename) like every other cedar writer.
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string temp =
      (dir / ("." + target.filename().string() + io_detail::unique_suffix() + ".vdb")).string();
  cedar_vdb_write_args a{};
  a.path = temp.c_str();
  a.delta = static_cast<float>(q.delta());
  a.gamma = q.gamma;
  a.m = q.m;
  a.sigma = cdr.frame.sigma;
  const Index<3> tiles = cdr.grid.tile_counts();
  for (int i = 0; i < 3; ++i) {
    a.origin[i] = cdr.frame.origin[static_cast<std::size_t>(i)];
    a.size[i] = cdr.frame.size[static_cast<std::size_t>(i)];
    a.tiles[i] = tiles[static_cast<std::size_t>(i)];
  }
  a.key_count = names.size();
  a.keys = names.data();
  a.values = values.data();
  a.tile_context = const_cast<Cdr<3>*>(&cdr);
  a.tile = [](void* context, const std::int64_t t[3], std::int32_t* out, std::int32_t* fill) {
    const Cdr<3>& image = *static_cast<const Cdr<3>*>(context);
    const Index<3> tile{t[0], t[1], t[2]};
    if (image.grid.tile_uniform(tile)) {
      *fill = image.grid.tile_value(tile);
      return 1;
    }
    image.grid.read_tile(tile, std::span<std::int32_t>(out, Grid<3>::kTileCells));
    return 0;
  };
  try {
    PluginError error;
    if (api.write_grid(&a, error.text.data(), error.text.size()) != 0)
      fail(path, error.text.data());
    std::vector<std::byte> bytes = io_detail::read_whole_file(temp);
    ::unlink(temp.c_str());
    deterministic_uuid(bytes);
    io_detail::write_file_atomic(path, bytes);
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
}

Cdr<3> read_vdb(const std::string& path, const VolumeReadOptions& options) {
  {
    // Regular files only, with the usual messages ("cannot open: ...").
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) fail(path, "cannot open: No such file or directory");
    if (!std::filesystem::is_regular_file(st)) fail(path, "cannot read: not a regular file");
  }
  const cedar_vdb_plugin_api& api = io_detail::vdb_plugin(path);
  PluginError error;
  cedar_vdb_reader* r =
      api.read_open(path.c_str(), options.grid.c_str(), error.text.data(), error.text.size());
  if (r == nullptr) fail(path, error.text.data());
  struct Close {
    const cedar_vdb_plugin_api& api;
    cedar_vdb_reader* r;
    ~Close() { api.read_close(r); }
  } close{api, r};
  return read_grid(api, r, options, path);
}

}  // namespace cedar
