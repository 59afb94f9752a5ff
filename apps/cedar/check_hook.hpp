#pragma once
// The one seam between `cedar check` and how its scans run (check_command.cpp calls it): `cedar`
// links check_hook.cpp (every chunk in this process), `cedar-mpi` links
// apps/cedar-mpi/mpi_check.cpp instead (the chunks split across MPI ranks, docs/mpi.md "check").

#include <string>

#include "cedar/properties.hpp"

namespace cedar::cli {

/// Sets the chunk filter and the parts exchange (CheckOptions) of the check `check` ("consistent
/// of a.cedar", "correct of a.cedar against scene.json", …); cedar: leaves them empty.
void split_check(CheckOptions& options, const std::string& check);

}  // namespace cedar::cli
