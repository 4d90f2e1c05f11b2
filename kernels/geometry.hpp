// kernels/geometry.hpp -- small geometric helpers shared by the kernels.
#pragma once

#include <cmath>

#include "cakeflow/params.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow {

CAKEFLOW_KERNEL_BEGIN

// Minimum image of a centre-to-centre difference along one axis. Centres are kept inside the box
// (drift wraps them), so |d| < len and one conditional shift suffices; it is odd in d, so the
// difference of a pair is exactly the negative of its reverse.
inline double min_image(double d, const Box& box, int axis)
{
  if (box.periodic[axis]) {
    const double half = 0.5 * box.len[axis];
    if (d > half) d -= box.len[axis];
    else if (d < -half) d += box.len[axis];
  }
  return d;
}

// A centre that crossed a periodic face re-enters from the opposite one (sec. 4.2.1). A step moves
// a centre by far less than the box, so one conditional shift is exact; the general form is kept
// for a centre that starts far outside (set-up).
inline double wrap_position(double x, double lo, double len)
{
  double y = x < lo ? x + len : (x >= lo + len ? x - len : x);
  if (y < lo || y >= lo + len) y = x - len * std::floor((x - lo) / len);
  return y;
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow
