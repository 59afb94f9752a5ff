// SPEC §9: OpenVDB level sets in and out (include/cedar/io/vdb.hpp). Compiled only when OpenVDB
// is found. The sample ↔ image mapping and the SPEC §3.1 quantisation are those of volume.cpp
// (certified there); this file only moves float32 samples between a FloatGrid and a dense Volume.
// Checked: OpenVDB 10's headers compile warning-free and run correctly under cedar_fp's
// -frounding-math, so this file keeps the library's flags.

#include "cedar/io/vdb.hpp"

#include <openvdb/io/File.h>
#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>

#include <unistd.h>
#include <xxhash.h>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cedar/detail/format.hpp"
#include "core/atomic_file.hpp"
#include "volume.hpp"

namespace cedar {
namespace {

using io_detail::SampleType;
using io_detail::Volume;

constexpr const char* kGridName = "level_set";
/// float32 holds γ·u to ½ ulp: u is recovered exactly while |u|·2⁻²⁴ < ¼.
constexpr std::int32_t kMaxExactM = std::int32_t{1} << 21;
/// A foreign grid's bounding box is read densely (4 bytes a voxel): at most 2²⁸ voxels (1 GiB).
constexpr std::int64_t kMaxDenseVoxels = std::int64_t{1} << 28;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

void initialize() {
  static const bool once = [] {
    openvdb::initialize();
    return true;
  }();
  (void)once;
}

void put_float(Volume& v, std::int64_t k, float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  for (int b = 0; b < 4; ++b)
    v.data[static_cast<std::size_t>(k * 4 + b)] = static_cast<std::byte>((bits >> (8 * b)) & 0xFF);
}

/// Reads the dense box lo ≤ p < lo + size of the grid into a float32 Volume.
Volume dense(const openvdb::FloatGrid& grid, const openvdb::Coord& lo,
             const std::vector<std::int64_t>& size) {
  Volume v;
  v.dimension = 3;
  v.size = size;
  v.type = SampleType::float32;
  v.data.resize(static_cast<std::size_t>(v.count() * 4));
  const auto acc = grid.getConstAccessor();
  std::int64_t k = 0;
  for (std::int64_t z = 0; z < size[2]; ++z)
    for (std::int64_t y = 0; y < size[1]; ++y)
      for (std::int64_t x = 0; x < size[0]; ++x, ++k) {
        const openvdb::Coord c(lo.x() + static_cast<openvdb::Int32>(x),
                               lo.y() + static_cast<openvdb::Int32>(y),
                               lo.z() + static_cast<openvdb::Int32>(z));
        put_float(v, k, acc.getValue(c));
      }
  return v;
}

Cdr<3> read_grid(const openvdb::FloatGrid& grid, const VolumeReadOptions& options,
                 const std::string& path) {
  if (grid.getGridClass() == openvdb::GRID_FOG_VOLUME ||
      grid.getGridClass() == openvdb::GRID_STAGGERED)
    fail(path, "grid " + grid.getName() + ": class " +
                   openvdb::GridBase::gridClassToString(grid.getGridClass()) +
                   ", not a level set (signed distances)");
  const openvdb::math::Transform& xf = grid.transform();
  const std::string map = xf.baseMap()->type();
  if (!xf.isLinear() || !xf.hasUniformScale() ||
      (map != openvdb::math::UniformScaleMap::mapType() &&
       map != openvdb::math::UniformScaleTranslateMap::mapType() &&
       map != openvdb::math::ScaleMap::mapType() &&
       map != openvdb::math::ScaleTranslateMap::mapType() &&
       map != openvdb::math::TranslationMap::mapType())) {
    fail(path, "grid " + grid.getName() + ": transform " + map +
                   ": cedar needs a uniform scale and a translation (no rotation, no frustum)");
  }
  const openvdb::Vec3d voxel = xf.voxelSize();
  // Volume keys: the grid's cedar_ string metadata (cedar's own file) or none (foreign).
  std::map<std::string, std::string> keys;
  for (auto it = grid.beginMeta(); it != grid.endMeta(); ++it) {
    if (it->first.rfind("cedar_", 0) != 0) continue;  // other metadata: the writer's business
    if (!it->second || it->second->typeName() != "string") {
      fail(path, "grid " + grid.getName() + ": " + it->first +
                     ": cedar metadata must be strings, got a " +
                     (it->second ? it->second->typeName() : std::string("null")));
    }
    keys[it->first.substr(6)] = it->second->str();
  }
  Volume v;
  openvdb::Coord lo;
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
    lo = openvdb::Coord(0, 0, 0);
  } else {
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (box.empty()) fail(path, "grid " + grid.getName() + ": no active voxels");
    // One voxel of margin: the border samples are then background (outside the band).
    lo = box.min() - openvdb::Coord(1, 1, 1);
    std::int64_t cells = 1;
    for (int i = 0; i < 3; ++i) {
      size[static_cast<std::size_t>(i)] =
          static_cast<std::int64_t>(box.max()[i]) - static_cast<std::int64_t>(box.min()[i]) + 3;
      cells *= size[static_cast<std::size_t>(i)];
      if (cells > kMaxDenseVoxels) {
        fail(path, "grid " + grid.getName() + ": the active voxels span more than " +
                       std::to_string(kMaxDenseVoxels) + " voxels");
      }
    }
  }
  v = dense(grid, lo, size);
  v.keys = std::move(keys);
  v.sigma = voxel[0];
  const openvdb::Vec3d first = xf.indexToWorld(openvdb::Vec3d(lo.x(), lo.y(), lo.z()));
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
  initialize();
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
  const float delta = static_cast<float>(q.delta());
  try {
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(delta);
    grid->setName(kGridName);
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setSaveFloatAsHalf(false);
    openvdb::math::Transform::Ptr xf =
        openvdb::math::Transform::createLinearTransform(cdr.frame.sigma);
    xf->postTranslate(openvdb::Vec3d(cdr.frame.origin[0] + 0.5 * cdr.frame.sigma,
                                     cdr.frame.origin[1] + 0.5 * cdr.frame.sigma,
                                     cdr.frame.origin[2] + 0.5 * cdr.frame.sigma));
    grid->setTransform(xf);
    for (const auto& [key, value] : keys.keys)
      grid->insertMeta("cedar_" + key, openvdb::StringMetadata(value));
    // Cell by cell: +m is the background (nothing set), −m inactive −δ, any other u active γ·u.
    // A cedar tile is an OpenVDB leaf (8³ at multiples of 8): a uniform +m tile sets nothing, and
    // a uniform −m tile inside the grid is an inactive −δ tile at the leaf level — what its 512
    // inactive −δ voxels become in prune() below, so the tree is the same.
    auto acc = grid->getAccessor();
    const Index<3> size = cdr.frame.size;
    const Index<3> tiles = cdr.grid.tile_counts();
    std::array<std::int32_t, Grid<3>::kTileCells> values{};
    const auto set = [&](const openvdb::Coord& c, std::int32_t u) {
      if (u == q.m) return;  // the background
      if (u == -q.m) {
        acc.setValueOff(c, -delta);
      } else {
        acc.setValueOn(c, static_cast<float>(q.gamma * u));
      }
    };
    Index<3> t{};
    for (t[2] = 0; t[2] < tiles[2]; ++t[2]) {
      for (t[1] = 0; t[1] < tiles[1]; ++t[1]) {
        for (t[0] = 0; t[0] < tiles[0]; ++t[0]) {
          bool whole = true;
          for (int i = 0; i < 3; ++i) whole = whole && (t[i] + 1) * 8 <= size[i];
          const bool uniform = cdr.grid.tile_uniform(t);
          const std::int32_t fill = uniform ? cdr.grid.tile_value(t) : 0;
          if (uniform && fill == q.m) continue;
          const openvdb::Coord base(static_cast<openvdb::Int32>(t[0] * 8),
                                    static_cast<openvdb::Int32>(t[1] * 8),
                                    static_cast<openvdb::Int32>(t[2] * 8));
          if (uniform && fill == -q.m && whole) {
            grid->tree().addTile(1, base, -delta, false);
            continue;
          }
          if (!uniform) cdr.grid.read_tile(t, values);
          for (int c = 0; c < Grid<3>::kTileCells; ++c) {
            const openvdb::Coord p = base.offsetBy(c & 7, (c >> 3) & 7, c >> 6);
            if (p[0] >= size[0] || p[1] >= size[1] || p[2] >= size[2]) continue;
            set(p, uniform ? fill : values[static_cast<std::size_t>(c)]);
          }
        }
      }
    }
    grid->tree().prune();  // uniform inactive −δ leaves become tiles (values unchanged)
    // OpenVDB writes to a path: a temporary file next to the target, read back and written
    // atomically (temp + fsync + rename) like every other cedar writer.
    namespace fs = std::filesystem;
    const fs::path target(path);
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    const std::string temp =
        (dir / ("." + target.filename().string() + io_detail::unique_suffix() + ".vdb")).string();
    try {
      openvdb::io::File file(temp);
      file.setCompression(openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
      file.write(openvdb::GridCPtrVec{grid});
      file.close();
      std::vector<std::byte> bytes = io_detail::read_whole_file(temp);
      ::unlink(temp.c_str());
      deterministic_uuid(bytes);
      io_detail::write_file_atomic(path, bytes);
    } catch (...) {
      ::unlink(temp.c_str());
      throw;
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, std::string("cannot write: OpenVDB: ") + e.what());
  }
}

Cdr<3> read_vdb(const std::string& path, const VolumeReadOptions& options) {
  initialize();
  {
    // Regular files only, with the usual messages ("cannot open: ...").
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) fail(path, "cannot open: No such file or directory");
    if (!std::filesystem::is_regular_file(st)) fail(path, "cannot read: not a regular file");
  }
  try {
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridBase::Ptr chosen;
    std::string names;
    for (auto it = file.beginName(); it != file.endName(); ++it)
      names += (names.empty() ? "" : ", ") + *it;
    if (!options.grid.empty()) {
      if (!file.hasGrid(options.grid))
        fail(path, "--grid: no grid named '" + options.grid + "' (the file has: " + names + ")");
      chosen = file.readGrid(options.grid);
      if (!chosen->isType<openvdb::FloatGrid>())
        fail(path,
             "--grid " + options.grid + ": a " + chosen->valueType() + " grid, not a float grid");
    } else {
      const openvdb::GridPtrVecPtr grids = file.getGrids();
      for (const openvdb::GridBase::Ptr& g : *grids) {
        if (g->isType<openvdb::FloatGrid>()) {
          chosen = g;
          break;
        }
      }
      if (!chosen) fail(path, "no float grid (a level set) in the file (grids: " + names + ")");
    }
    file.close();
    return read_grid(*openvdb::gridPtrCast<openvdb::FloatGrid>(chosen), options, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, std::string("cannot read: OpenVDB: ") + e.what());
  }
}

}  // namespace cedar
