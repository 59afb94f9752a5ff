#pragma once
// SPEC §9: interchange volumes for ParaView, 3D Slicer, ITK and VTK — NRRD (.nrrd, attached
// header, raw or gzip data) and MetaImage (.mha single file, .mhd header + raw data file).
// docs/format.md "Interchange" lists every field written and read.
//
// Conventions (docs/decisions.md "Interchange"):
// * One sample per cell, at the cell centre, axis 0 fastest. The file's origin ("space origin",
//   "Offset") is the centre of cell 0, ċ(0) = o + σ/2 (SPEC §0), because VTK and ITK put the
//   origin at the first sample: a viewer then shows every value where cedar's claim is made.
//   The exact o is kept in the key cedar_origin.
// * Values: BIR 0/1 and TIR −1/0/+1 as int8; CDR −m..m as the narrowest of int8 / int16 / int32
//   holding m. With VolumeValues::distance (CDR only): float32 γ·u, so saturated cells read ±δ.
// * cedar key/values (NRRD "key:=value", MetaImage "key = value"): cedar_kind, cedar_n,
//   cedar_size, cedar_sigma, cedar_origin, cedar_surround, cedar_values (integers|distance) and for
//   a CDR cedar_gamma, cedar_m, cedar_delta, cedar_bits; numbers in shortest round-trip decimal,
//   so cedar's own exports re-import to the same image (the same .cedar bytes). cedar_checksum
//   (XXH64 over the other keys and the cell values, docs/format.md "Interchange: the cedar keys
//   on import") must match on import; unknown cedar_ keys are refused, other keys ignored.
// * Import of a foreign volume (no cedar_kind): an integer volume is a binary or label image and
//   becomes a BIR with value ≠ 0 → 1 (surround 1 only when every border sample is non-zero, else
//   0); a float volume holds signed distances in world units, negative inside, and becomes a CDR
//   by SPEC §3.1 with δ, b from VolumeReadOptions (default δ = 2σ, b = 8): a sample d gives
//   u = sign(d)·min(m, ⌊ℓ/γ + ½⌋) with ℓ = |d| − ε a lower bound of the true distance, ε = the
//   stated tolerance plus the sample type's own rounding (½ ulp of |d|); |d| ≤ ε gives 0. The
//   surround is −m when every border sample is < 0, else +m.
// * Readers validate every header field, check the declared data size against the file (and,
//   for compressed data, against the largest deflate ratio) before allocating, and throw
//   cedar::Error "<file>: <field>: <problem>". Writers are atomic (temporary file + rename).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "cedar/image.hpp"
#include "cedar/io/image_io.hpp"

namespace cedar {

/// The options of the volume formats are those of image_io.hpp (every image format takes them).
using VolumeWriteOptions = ImageWriteOptions;
using VolumeReadOptions = ImageReadOptions;

/// The tolerance actually used for a sample spacing σ (options.tolerance, or σ/256).
double volume_tolerance(const VolumeReadOptions& options, double sigma) noexcept;

// ---- NRRD ---------------------------------------------------------------------------------
std::vector<std::byte> encode_nrrd(const AnyImage& image, const VolumeWriteOptions& options = {},
                                   const std::string& name = "image");
void write_nrrd(const std::string& path, const AnyImage& image,
                const VolumeWriteOptions& options = {});
AnyImage decode_nrrd(std::span<const std::byte> bytes, const std::string& source_name,
                     const VolumeReadOptions& options = {});
AnyImage read_nrrd(const std::string& path, const VolumeReadOptions& options = {});

// ---- MetaImage ----------------------------------------------------------------------------
/// A single-file MetaImage (.mha: header, then "ElementDataFile = LOCAL" and the data).
std::vector<std::byte> encode_metaimage(const AnyImage& image,
                                        const VolumeWriteOptions& options = {},
                                        const std::string& name = "image");
/// path ending in .mhd: the header there and the data in <stem>.raw (or .zraw when compressed)
/// next to it, both written atomically (data first); otherwise a single .mha file.
void write_metaimage(const std::string& path, const AnyImage& image,
                     const VolumeWriteOptions& options = {});
/// A single-file MetaImage held in memory (ElementDataFile must be LOCAL).
AnyImage decode_metaimage(std::span<const std::byte> bytes, const std::string& source_name,
                          const VolumeReadOptions& options = {});
/// .mha, or .mhd whose ElementDataFile names a file (relative to the header's directory).
AnyImage read_metaimage(const std::string& path, const VolumeReadOptions& options = {});
/// The data file read_metaimage(path) reads besides the header: ElementDataFile joined to the
/// header's directory; empty for LOCAL (a .mha) and when `path` holds no MetaImage header that
/// read_metaimage would accept (it then fails before reading any data).
std::string metaimage_data_file(const std::string& path);
/// The data file write_metaimage(path, …) writes besides the header: <stem>.raw, or <stem>.zraw
/// when compressed, for a path ending in .mhd; empty otherwise (a single .mha file).
std::string metaimage_written_data_file(const std::string& path, bool compress);

}  // namespace cedar
