#pragma once
// The one seam between `cedar make` and how its conversion runs. make_command.cpp calls these;
// `cedar` links make_hook.cpp (the conversion in this process), `cedar-mpi` links
// apps/cedar-mpi/mpi_make.cpp instead (the chunks split across MPI ranks, docs/mpi.md).

#include <optional>

#include "cedar/convert.hpp"

namespace cedar::cli {

/// The image `cedar make` writes: Image is Bir<n>, Tir<n> or Cdr<n> (`quant` is used for a CDR
/// only). Empty on the processes that do not write it (cedar-mpi's ranks other than 0), which
/// then print nothing and return.
template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant, const ConvertOptions& options);

/// Whether this process runs the work `make` does not split (mesh inputs) and writes its output:
/// true in `cedar`; in `cedar-mpi`, true on rank 0 only.
bool runs_unsplit_work();

}  // namespace cedar::cli

/// The explicit instantiations every definition of convert_for_make provides (make_hook.cpp,
/// apps/cedar-mpi/mpi_make.cpp), used inside namespace cedar::cli.
#define CEDAR_MAKE_HOOK_FOR(n)                                                \
  template std::optional<Converted<Bir<n>>> convert_for_make<Bir<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&); \
  template std::optional<Converted<Tir<n>>> convert_for_make<Tir<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&); \
  template std::optional<Converted<Cdr<n>>> convert_for_make<Cdr<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&);
#define CEDAR_MAKE_HOOK_INSTANTIATIONS() \
  CEDAR_MAKE_HOOK_FOR(1)                 \
  CEDAR_MAKE_HOOK_FOR(2)                 \
  CEDAR_MAKE_HOOK_FOR(3)                 \
  CEDAR_MAKE_HOOK_FOR(4)
