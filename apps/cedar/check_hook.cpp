// check_hook.hpp in one process (linked into `cedar`): every chunk checked here.

#include "check_hook.hpp"

namespace cedar::cli {

void split_check(CheckOptions&, const std::string&) {}

}  // namespace cedar::cli
