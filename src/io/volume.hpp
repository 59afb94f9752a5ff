#pragma once
// SPEC §3, §3.1, §9: what the interchange formats (NRRD, MetaImage, OpenVDB) share — a dense
// array of samples, one per cell, at the cell centres, and the mapping between such an array and
// cedar's images. Internal to the library (src/io); include/cedar/io/nrrd.hpp documents the
// conventions (docs/format.md "Interchange").
//
//   export: BIR / TIR / CDR → integer samples (the narrowest signed type holding the values) or,
//           for a CDR with --as distance, float32 γ·u; plus the cedar key/values that make the
//           import exact.
//   import: cedar's own (cedar key/values present) → the same image, exactly; a foreign integer
//           volume → BIR (value ≠ 0 → 1); a foreign float volume → CDR by SPEC §3.1 quantisation
//           of signed distances (negative inside, world units), rounded down in magnitude by a
//           stated tolerance so that every claim stays a lower bound.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/exec.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/nrrd.hpp"
#include "core/errors.hpp"

namespace cedar::io_detail {

using detail::fail;
using detail::format_number;

enum class SampleType {
  int8,
  uint8,
  int16,
  uint16,
  int32,
  uint32,
  int64,
  uint64,
  float32,
  float64
};

int sample_bytes(SampleType type) noexcept;

/// A format's name of a sample type. A format's table lists every name it reads; the first entry
/// of a type is the name it writes.
struct SampleTypeName {
  const char* name;
  SampleType type;
};
/// The written name of `type` in `table` (the first entry of that type).
const char* sample_type_name(std::span<const SampleTypeName> table, SampleType type) noexcept;
/// The type a name stands for in `table`, or false.
bool sample_type_of(std::span<const SampleTypeName> table, std::string_view name,
                    SampleType& type) noexcept;

/// A header longer than this is not a volume header (NRRD and MetaImage headers are a few
/// hundred bytes).
inline constexpr std::size_t kMaxVolumeHeaderBytes = std::size_t{1} << 20;
bool is_float(SampleType type) noexcept;

/// A dense volume: samples at the cell centres, axis 0 fastest, little-endian in `data`.
struct Volume {
  int dimension = 0;
  std::vector<std::int64_t> size;    ///< samples per axis
  double sigma = 0.0;                ///< sample spacing (the same on every axis)
  std::vector<double> first_sample;  ///< world position of sample 0 (VTK / ITK "origin")
  SampleType type = SampleType::int8;
  std::vector<std::byte> data;  ///< product(size) · sample_bytes(type) bytes
  /// The cedar key/values without their "cedar_" prefix (kind, n, size, sigma, origin, surround,
  /// gamma, m, delta, bits, values); empty for a foreign volume.
  std::map<std::string, std::string> keys;

  std::int64_t count() const noexcept;
};

/// How the samples of an export are made (stream_samples).
struct SampleStreamOptions {
  Exec exec;  ///< workers filling slabs (the bytes do not depend on it)
  /// Cells per slab (rounded to whole planes of the last axis, whole tiles when ≥ 8 planes): the
  /// memory is about (threads + 1) slabs of 4 + sample_bytes bytes per cell.
  std::int64_t slab_cells = std::int64_t{1} << 23;
};

/// Receives the samples in order, one slab at a time, never concurrently; `last` on the last.
using SampleSink = std::function<void(std::span<const std::byte> samples, bool last)>;

/// Tests only: when > 0, the slab size of the writers (many slabs on a small image).
inline std::int64_t test_slab_cells = 0;

/// The stream options of a writer: its threads (0: all), the default slab size.
inline SampleStreamOptions writer_stream_options(const ImageWriteOptions& options) {
  SampleStreamOptions o;
  o.exec.threads = options.threads;
  if (test_slab_cells > 0) o.slab_cells = test_slab_cells;
  return o;
}

/// A file held in memory, written like an AtomicFileWriter (append, write_at, size).
struct ByteVectorOut {
  std::vector<std::byte> bytes;
  std::uint64_t size() const noexcept { return bytes.size(); }
  void append(std::span<const std::byte> b) { bytes.insert(bytes.end(), b.begin(), b.end()); }
  void write_at(std::uint64_t at, std::span<const std::byte> b) {
    std::copy(b.begin(), b.end(), bytes.begin() + static_cast<std::ptrdiff_t>(at));
  }
};

/// Export without the samples: the geometry, the type and the keys, with a placeholder
/// cedar_checksum of the real one's length (16 hex digits). Throws cedar::Error naming `name`
/// when `values` is distance and the image is not a CDR, or when the dense samples would not
/// fit in memory. Nothing is allocated for the samples.
Volume volume_header_of(const AnyImage& image, VolumeValues values, const std::string& name);

/// The samples of the export `header` (volume_header_of of the same image and values), little-
/// endian in sample order (axis 0 fastest), in slabs along the last axis filled in parallel and
/// handed to `sink` in order. Returns the cedar_checksum (the same as checksum_of of the whole
/// volume), computed on the way.
std::string stream_samples(const AnyImage& image, const Volume& header,
                           const SampleStreamOptions& options, const SampleSink& sink);

/// Export with the samples in memory: volume_header_of, then stream_samples into data; the keys
/// include cedar_checksum.
Volume volume_of(const AnyImage& image, VolumeValues values, const std::string& name,
                 const SampleStreamOptions& options = {});

/// The cedar_checksum of a volume (docs/format.md "Interchange: the cedar keys on import"): 16
/// lowercase hex digits of XXH64, seed 0, over the lines "cedar_<key>=<value>\n" of every key but
/// checksum in ascending byte order of the names, followed by the cell values u of the image in
/// sample order (axis 0 fastest), each as 4 bytes little-endian two's complement. u is what an
/// import decodes: the integer sample, or for a distance sample the nearest integer to d / gamma
/// (`gamma` is read only then). So the checksum is one of the image and its keys, not of an
/// encoding: integer, distance and .vdb exports of one image with the same keys agree.
std::string checksum_of(const Volume& volume, double gamma);

/// Incremental form of checksum_of: the keys first, then every value in sample order.
class Checksum {
 public:
  explicit Checksum(const std::map<std::string, std::string>& keys);
  ~Checksum();
  Checksum(const Checksum&) = delete;
  Checksum& operator=(const Checksum&) = delete;
  void add(std::int32_t u) {
    if (used_ == sizeof buffer_) flush();
    const auto x = static_cast<std::uint32_t>(u);
    for (int k = 0; k < 4; ++k) buffer_[used_++] = static_cast<unsigned char>(x >> (8 * k));
  }
  /// Many values at once (one hash update on a little-endian machine).
  void add(std::span<const std::int32_t> u);
  std::string hex();

 private:
  void flush();
  void* state_;  // XXH64_state_t
  unsigned char buffer_[4096];
  std::size_t used_ = 0;
};

/// The data of a volume (its samples, in sample order), read piece by piece so that an import
/// never holds more than a slab of them: raw bytes of a file or of memory, or a zlib / gzip
/// stream inflated on the way. Throws cedar::Error naming the source and field on a short,
/// corrupt or overlong body.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  /// The next `bytes` bytes: in place (memory) or in `buffer` (resized to hold them).
  virtual std::span<const std::byte> next(std::size_t bytes, std::vector<std::byte>& buffer) = 0;
  /// After the last piece: throws if the data go on (more compressed output, trailing bytes).
  virtual void finish() {}
};
/// The bytes of `data` (which must outlive the source), no copy.
std::unique_ptr<SampleSource> memory_source(std::span<const std::byte> data);
/// `size` bytes of the regular file `path` from `offset` ("<path>: cannot read: ..."); the
/// caller has checked them against the file's size.
std::unique_ptr<SampleSource> file_source(const std::string& path, std::uint64_t offset,
                                          std::uint64_t size);
/// The zlib or gzip stream of the `compressed_size` bytes of `compressed`, which must decode to
/// exactly `expected` bytes; throws "<source>: <field>: ..." on a corrupt stream or a size
/// mismatch, never allocating more than `expected`. Holds about 1 MiB of input.
std::unique_ptr<SampleSource> inflate_source(std::unique_ptr<SampleSource> compressed,
                                             std::uint64_t compressed_size, std::uint64_t expected,
                                             const std::string& source, const std::string& field);

/// The first min(max_bytes, size) bytes of the regular file `path`, and its size (the messages of
/// read_whole_file).
std::vector<std::byte> read_file_head(const std::string& path, std::size_t max_bytes,
                                      std::uint64_t& size);

/// Tests only: when > 0, the cells per slab of the readers (many slabs on a small image).
inline std::int64_t test_read_slab_cells = 0;

/// Import. `source` starts every message; the cedar keys are named "cedar_<key>" in messages
/// (the same names in NRRD key/values, MetaImage fields and OpenVDB grid metadata).
AnyImage image_of(const Volume& volume, const VolumeReadOptions& options,
                  const std::string& source);
/// image_of in the caller's task arena (options.threads ignored).
AnyImage image_in_arena(const Volume& volume, const VolumeReadOptions& options,
                        const std::string& source);
/// Import streamed: `header` holds no data (check_geometry passed, the data's size checked
/// against the file); its data_bytes(header) bytes come from `data`, big-endian samples when
/// `big_endian`. Slabs of whole tile layers along the last axis (about 2^23 cells) are read,
/// decoded in parallel and built into the grid's chunks, so the memory is the image's
/// memory_bytes() plus about 5 + sample_bytes bytes per cell of one slab; the first bad sample
/// is the one named, whatever the threads. The same image, and the same messages, as image_of
/// of the whole volume in memory.
AnyImage image_of(const Volume& header, SampleSource& data, bool big_endian,
                  const VolumeReadOptions& options, const std::string& source);

/// Checks a volume's geometry before any sample is allocated: 1 ≤ n ≤ 4, sizes within the
/// limits of frame.hpp, spacing finite and > 0, origin finite. Messages name `source` and the
/// format's own field names (`size_field`, `spacing_field`, `origin_field`).
void check_geometry(const Volume& volume, const std::string& source, const std::string& size_field,
                    const std::string& spacing_field, const std::string& origin_field);

/// The bytes the samples of `volume` need, after check_geometry (no overflow).
std::uint64_t data_bytes(const Volume& volume) noexcept;

/// gzip (NRRD "encoding: gzip") or zlib (MetaImage "CompressedData = True") of `raw`.
std::vector<std::byte> deflate_bytes(std::span<const std::byte> raw, bool gzip);

/// deflate_bytes piece by piece: add() the input in order, the last piece with last = true; the
/// compressed bytes go to `out` as they are made. One deflate stream is serial: the bytes are
/// those of deflate_bytes of the whole input, however it is cut.
class Deflater {
 public:
  explicit Deflater(bool gzip);
  ~Deflater();
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
  void add(std::span<const std::byte> raw, bool last,
           const std::function<void(std::span<const std::byte>)>& out);

 private:
  void* state_;  // z_stream
  std::vector<std::byte> buffer_;
};

/// stream_samples of `header` appended to `out` (a ByteVectorOut or an AtomicFileWriter) as they
/// are made: raw, or deflated on the way when `compress` (gzip framing for NRRD, zlib for
/// MetaImage). Returns the cedar_checksum of the samples.
template <class Out>
std::string stream_samples_into(const AnyImage& image, const Volume& header,
                                const SampleStreamOptions& options, bool compress, bool gzip,
                                Out& out) {
  std::optional<Deflater> z;
  if (compress) z.emplace(gzip);
  const auto put = [&](std::span<const std::byte> piece) { out.append(piece); };
  return stream_samples(image, header, options, [&](std::span<const std::byte> samples, bool last) {
    if (z) {
      z->add(samples, last, put);
    } else {
      out.append(samples);
    }
  });
}

/// The largest ratio of decompressed to compressed size deflate allows (about 1032:1); a header
/// claiming more samples than that is rejected before anything is allocated.
inline constexpr std::uint64_t kDeflateMaxExpansion = 1040;

/// Number parsing shared by the header parsers: the whole of `text` must be the number.
bool parse_double(std::string_view text, double& out) noexcept;
bool parse_int(std::string_view text, std::int64_t& out) noexcept;
/// Whitespace-separated tokens.
std::vector<std::string> split_words(std::string_view text);
std::string trim(std::string_view text);

}  // namespace cedar::io_detail
