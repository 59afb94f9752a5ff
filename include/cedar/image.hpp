#pragma once
// SPEC §3: the three image kinds together — BIR, TIR and CDR of dimension 1 to 4 — and AnyImage,
// the one value type that holds any of them (what a file holds, what `cedar` commands take).

#include <string>
#include <utility>
#include <variant>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/tir.hpp"

namespace cedar {

/// Any image: the alternative follows the kind and the dimension n.
using AnyImage = std::variant<Bir<1>, Bir<2>, Bir<3>, Bir<4>, Tir<1>, Tir<2>, Tir<3>, Tir<4>,
                              Cdr<1>, Cdr<2>, Cdr<3>, Cdr<4>>;

/// The dimension n of an image type (Bir<3>, Cdr<2>, ...).
template <class Image>
inline constexpr int image_dimension = decltype(std::declval<Image>().frame.origin)::size();

/// The kind and the dimension of the image held.
ImageKind kind_of(const AnyImage& image) noexcept;
int dimension(const AnyImage& image) noexcept;

/// "a tir of dimension 2".
std::string describe_kind(ImageKind kind, int dimension);
/// describe_kind of the image held.
std::string describe(const AnyImage& image);

}  // namespace cedar
