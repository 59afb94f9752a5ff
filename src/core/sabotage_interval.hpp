#pragma once
// src/core (issue 18, docs/testing.md "Sabotage"): the declarations of the rounding hooks of
// RoundingScope (cedar/interval.hpp). Test-only: cedar_mutant (tests/CMakeLists.txt) is compiled
// with CEDAR_SABOTAGE_HOOKS and force-includes this header (-include) into itself and into every
// test executable that links it, because RoundingScope is inline in a public header. The real
// libcedar and its users neither define the macro nor see this file, and interval.hpp's code for
// them is the same, line for line, as before the hooks existed (no cost, same objects).
//
// The functions are defined in src/interval.cpp and follow CEDAR_SABOTAGE (core/sabotage.hpp):
//   rounding_nearest  RoundingScope(upward) stays in round-to-nearest
//   rounding_down     RoundingScope(upward) rounds downward
// and round upward otherwise.

#if !defined(CEDAR_SABOTAGE_HOOKS)
#error "core/sabotage_interval.hpp is for the mutant library only (CEDAR_SABOTAGE_HOOKS)"
#endif

#include <cstdint>

namespace cedar::detail {

/// The MXCSR rounding-control bits RoundingScope(upward) sets: 0x4000 (upward) unless a rounding
/// mutation is active (0 nearest, 0x2000 downward).
std::uint32_t sabotage_upward_mxcsr() noexcept;
/// The <cfenv> rounding mode RoundingScope(upward) sets (FE_UPWARD unless a rounding mutation).
int sabotage_upward_fe() noexcept;

}  // namespace cedar::detail
