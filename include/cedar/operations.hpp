#pragma once
// Certified operations on images (issue 15; the proofs are in docs/operations.md):
//
//   unite / intersect / subtract / complement   CSG, SPEC §2's operators on images: a CDR or a
//                                               TIR cell-wise min / max / −u, a BIR OR / AND /
//                                               NOT. Correct for the operated shape whenever the
//                                               inputs are correct for theirs.
//   offset(cdr, R)                              A ⊕ B_R (R > 0) or A ⊖ B_|R| (R < 0), from the
//                                               union-of-balls reading (SPEC §3.2) and the
//                                               cell-set distance kernel (SPEC §6.1).
//   shell(cdr, T)                               A ∖ (A ⊖ B_T) (or A ⊕ B_T ∖ A outward), with
//                                               drain holes: a wall at least T thick for every
//                                               shape the input is correct for.
//
// Every result is correct for the operated shape of *every* shape the inputs are correct for.
// The shape builders of include/cedar/shape.hpp use the same names (unite, intersect,
// subtract, complement, offset).

#include <cstdint>
#include <string>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/tir.hpp"
#include "cedar/vec.hpp"

namespace cedar {

/// What an operation did. `cells`: cells of the output's domain; `cells_changed`: output cells
/// whose value differs from the first input's value of the same cell (the first input resampled
/// onto the output's frame when the frames differ; its surround beyond its domain);
/// `cells_uncertified`: output cells of value 0 (that claim nothing) — for a CDR of a smooth
/// shape about one cell's layer along the boundary, thicker after an offset with |R| + 2σ > δ.
struct OperationStats {
  std::int64_t cells = 0;
  std::int64_t cells_changed = 0;
  std::int64_t cells_uncertified = 0;
};

template <class Image>
struct Operated {
  Image image;
  OperationStats stats;
};

enum class CsgOperation : std::uint8_t {
  unite,      ///< A ∪ B ∪ …
  intersect,  ///< A ∩ B ∩ …
  subtract,   ///< A ∖ (B ∪ C ∪ …)
};

/// "union", "intersection", "difference" (the CLI's words).
const char* csg_operation_name(CsgOperation operation) noexcept;

struct CsgOptions {
  Exec exec;
  /// CDRs only. When the inputs' frames or quantisations differ (or sigma / bits are given), every
  /// input is first resampled (SPEC §6.4) onto one frame: the lattice hull of all inputs'
  /// domains (csg_frame) at cell size `sigma` (0: the first input's), quantised with the first
  /// input's γ and m, or with δ of the first input and `bits` bits (0: the first input's).
  double sigma = 0.0;
  int bits = 0;
};

/// The frame the CSG of images on these frames uses: cell size sigma (0: the first frame's), the
/// origin on the first frame's lattice (o₁ + kσ), covering every domain.
template <int n>
Frame<n> csg_frame(const std::vector<Frame<n>>& frames, double sigma = 0.0);

/// CSG of two or more images of one kind and dimension. TIRs and BIRs must share their frame
/// (there is no resampling of them); CDRs are resampled when needed (CsgOptions). Throws
/// cedar::Error for fewer than two images or different frames of TIRs / BIRs.
template <class Image>
Operated<Image> csg(CsgOperation operation, const std::vector<Image>& images,
                    const CsgOptions& options = {});
/// The complement (−u for a CDR or a TIR, surround included; 1 − b for a BIR).
template <class Image>
Operated<Image> complement_with_stats(const Image& image, const Exec& exec = {});

template <class Image>
requires requires {
  Image::kind;
}
Image unite(const Image& a, const Image& b, const CsgOptions& options = {}) {
  return csg<Image>(CsgOperation::unite, {a, b}, options).image;
}
template <class Image>
requires requires {
  Image::kind;
}
Image intersect(const Image& a, const Image& b, const CsgOptions& options = {}) {
  return csg<Image>(CsgOperation::intersect, {a, b}, options).image;
}
template <class Image>
requires requires {
  Image::kind;
}
Image subtract(const Image& a, const Image& b, const CsgOptions& options = {}) {
  return csg<Image>(CsgOperation::subtract, {a, b}, options).image;
}
template <int n>
Cdr<n> complement(const Cdr<n>& image) {
  return complement_with_stats<Cdr<n>>(image).image;
}
template <int n>
Tir<n> complement(const Tir<n>& image) {
  return complement_with_stats<Tir<n>>(image).image;
}
template <int n>
Bir<n> complement(const Bir<n>& image) {
  return complement_with_stats<Bir<n>>(image).image;
}

struct OffsetOptions {
  Exec exec;
};

/// The frame grown by `cells` on every side (the same σ and lattice).
template <int n>
Frame<n> grown_frame(const Frame<n>& frame, std::int64_t cells);

/// Offset by r: a CDR correct for A ⊕ B_r (r > 0) or A ⊖ B_|r| (r < 0) for every shape A the
/// input is correct for (docs/operations.md "Offset"). Same σ and quantisation; the frame grows on
/// every side by the fewest cells that let the cells outside it be certified ±m (offset_growth).
/// A cell that cannot be certified is 0. Throws cedar::Error for a non-finite r, a surround of
/// 0, or rad(m) ≤ σ√n/2 (the surround cells must lie inside their own balls).
template <int n>
Operated<Cdr<n>> offset_with_stats(const Cdr<n>& cdr, double r, const OffsetOptions& options = {});
template <int n>
Cdr<n> offset(const Cdr<n>& cdr, double r, const OffsetOptions& options = {}) {
  return offset_with_stats<n>(cdr, r, options).image;
}
/// The cells the frame of offset(cdr, r) grows by on every side.
template <int n>
std::int64_t offset_growth(const Cdr<n>& cdr, double r);
/// True when |r| + 2σ > δ: the input knows too little beyond δ to certify the offset's band (the
/// CLI warns and advises a larger --delta).
template <int n>
bool offset_needs_larger_delta(const Cdr<n>& cdr, double r) noexcept;

/// The warning the CLI and Python give when offset_needs_larger_delta(cdr, r), or "" otherwise:
/// "|R| + 2 sigma = … > delta = …: …; remake the input with a delta of … or more". `shell`
/// words it for a shell of thickness r (T, the cavity) instead of an offset by r.
template <int n>
std::string larger_delta_advice(const Cdr<n>& cdr, double r, bool shell = false);

/// A drain hole: a cylinder of diameter `diameter` along `axis` from `point` (in the cavity) out
/// through the wall and beyond the domain. It is subtracted as a capsule (a cylinder with a
/// round cap of the same diameter at `point`), the cap in the cavity.
template <int n>
struct Drain {
  Vec<n> point{};
  double diameter = 0.0;
  Vec<n> axis{};  ///< any non-zero length
};

template <int n>
struct ShellOptions {
  Exec exec;
  bool outward = false;  ///< A ⊕ B_T ∖ A (a mould) instead of A ∖ (A ⊖ B_T)
  std::vector<Drain<n>> drains;
};

/// Hollowing: shell(A, T) = A ∖ (A ⊖ B_T), T > 0 — every cavity point at depth ≥ T in A, so the
/// wall is at least T thick for every shape the input is correct for; outward: (A ⊕ B_T) ∖ A.
/// Then every drain is subtracted (docs/operations.md "Shell"). Throws cedar::Error for T ≤ 0
/// or a drain of diameter ≤ 0 or axis 0.
template <int n>
Operated<Cdr<n>> shell_with_stats(const Cdr<n>& cdr, double thickness,
                                  const ShellOptions<n>& options = {});
template <int n>
Cdr<n> shell(const Cdr<n>& cdr, double thickness, const ShellOptions<n>& options = {}) {
  return shell_with_stats<n>(cdr, thickness, options).image;
}

}  // namespace cedar
