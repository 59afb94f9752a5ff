#pragma once
// Images to and from dense arrays of cell values, axis 0 fastest (the order of `cedar dump`, of
// NRRD and MetaImage samples, and of a C-ordered numpy array of shape (N_{n-1}, …, N_0)): for
// the Python module and for anyone handing cedar's images to array code.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "cedar/exec.hpp"
#include "cedar/image.hpp"

namespace cedar {

/// Every cell value of the domain, cell p at Σ p_i·∏_{j<i} N_j (axis 0 fastest).
template <int n>
std::vector<std::int32_t> dense_values(const ImageBase<n>& image, const Exec& exec = {});
/// dense_values into `out`, which must hold exactly frame.cell_count() values.
template <int n>
void dense_values(const ImageBase<n>& image, std::span<std::int32_t> out, const Exec& exec = {});

/// An image of `kind` on `frame` from its dense values (axis 0 fastest), validated: the value
/// count, every value in the kind's range (BIR 0..1, TIR −1..1, CDR −m..m), the surround (BIR 0
/// or 1, TIR ±1, CDR ±m), `quant` given exactly for a CDR. Throws cedar::Error naming `source`,
/// the field and the first offending cell, e.g. "from_values: values: cell (3, 0) holds 9,
/// outside the cdr range -7..7".
template <int n>
AnyImage image_from_dense(ImageKind kind, const Frame<n>& frame, std::int32_t surround,
                          const std::optional<Quant>& quant, std::span<const std::int32_t> values,
                          const std::string& source, const Exec& exec = {});

}  // namespace cedar
