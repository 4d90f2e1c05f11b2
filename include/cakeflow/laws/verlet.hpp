// cakeflow/laws/verlet.hpp -- the kick of velocity Verlet for one sphere (Eqs. 2.32, 2.33), the
// one form every kernel that kicks uses (kernels::kick, kick_drift_blocks, contact_halo,
// contact_halo_step). Stateless; callable from host and device code.
//
// Spheres are integrated in the global frame, where the gyroscopic term of Eq. 2.33 vanishes.
#pragma once

#include "cakeflow/parallel.hpp"

namespace cakeflow::verlet {

CAKEFLOW_KERNEL_BEGIN

// Eq. 2.32: m dV/dt = f_g + sum of contact (and fluid) forces, v += dt_k (f/m + g);
// Eq. 2.33: I dw/dt = sum of contact torques (sphere: I isotropic), w += dt_k t/I.
// im = 1/m, ii = 1/I.
__attribute__((always_inline)) inline void kick(double dt_k, double im, double ii, double fx,
                                                double fy, double fz, double tx, double ty,
                                                double tz, double gx, double gy, double gz,
                                                double& vx, double& vy, double& vz, double& wx,
                                                double& wy, double& wz)
{
  vx += dt_k * (fx * im + gx);
  vy += dt_k * (fy * im + gy);
  vz += dt_k * (fz * im + gz);
  wx += dt_k * tx * ii;
  wy += dt_k * ty * ii;
  wz += dt_k * tz * ii;
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow::verlet
