// cakeflow/laws/sphere.hpp -- the constants and the geometry of one sphere shared by the laws and
// the kernels: pi and the volume of a sphere. Callable from host and device code.
#pragma once

#include "cakeflow/parallel.hpp"

namespace cakeflow {

CAKEFLOW_KERNEL_BEGIN

inline constexpr double pi = 3.14159265358979323846;

// V = 4/3 pi r^3, evaluated as 4/3 * pi * r * r * r (left to right, in that order).
inline double sphere_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

CAKEFLOW_KERNEL_END

}  // namespace cakeflow
