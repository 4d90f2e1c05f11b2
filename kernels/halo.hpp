// kernels/halo.hpp -- Newton's third law for the pairs a particle is partner of in another contact
// block (kernels/contact_pass.cpp): the sums of its halo records that carry this pass's stamp.
#pragma once

#include "cakeflow/kernels.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN

struct HaloSum {
  double fx, fy, fz, tx, ty, tz;
};

// -f and the partner torque of every halo record of i written in this pass, in slot order (an
// older record is stale: skipped, not zeroed).
inline HaloSum halo_sum(const PairView& pv, Index i)
{
  const double stamp = pv.stamp;
  HaloSum s{0, 0, 0, 0, 0, 0};
  for (Index m = pv.halo_offset[i]; m < pv.halo_offset[i + 1]; ++m) {
    const double* __restrict r = pv.halo_rec + m * kHaloRecord;
    const bool on = r[6] == stamp;
    s.fx -= on ? r[0] : 0.0;
    s.fy -= on ? r[1] : 0.0;
    s.fz -= on ? r[2] : 0.0;
    s.tx += on ? r[3] : 0.0;
    s.ty += on ? r[4] : 0.0;
    s.tz += on ? r[5] : 0.0;
  }
  return s;
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow::kernels
