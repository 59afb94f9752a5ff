#pragma once
// src/core: exact orientation predicates [Shewchuk 1997] — the sign of orient2d / orient3d:
// the floating-point value when it exceeds Shewchuk's error bound A, otherwise the exact value
// from expansion arithmetic. Exact for coordinates whose differences and their products neither
// overflow nor underflow (|x| in about [1e-75, 1e75]). Used by the mesh checks (triangle–
// triangle intersection) and by anything else that must decide a side without rounding error.
// Call them in the default rounding mode (round to nearest), outside any RoundingScope.

#include "cedar/vec.hpp"

namespace cedar::exact {

/// sign det[b − a, c − a] for 2-D points.
int orient2(double ax, double ay, double bx, double by, double cx, double cy);

/// sign det[b − a, c − a, d − a] = sign ((b − a) × (c − a)) · (d − a): positive when d lies on
/// the side the right-hand normal of (a, b, c) points to.
int orient3(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, const Vec<3>& d);

}  // namespace cedar::exact
