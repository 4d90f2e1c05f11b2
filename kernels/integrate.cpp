// kernels/integrate.cpp -- velocity Verlet for translation and rotation (Eqs. 2.32, 2.33).
//
// Spheres are integrated in the global frame, where the gyroscopic term of Eq. 2.33 vanishes.
// One writer: particle i updates only its own state. Reductions are per fixed block.
#include <cmath>

#include "cakeflow/kernels.hpp"
#include "geometry.hpp"

namespace cakeflow::kernels {

void kick(const ParticleView& p, double dt_k, double gx, double gy, double gz)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    // Eq. 2.32: m dV/dt = f_g + sum of contact (and later fluid) forces.
    const double im = p.inv_mass[i];
    p.vx[i] += dt_k * (p.fx[i] * im + gx);
    p.vy[i] += dt_k * (p.fy[i] * im + gy);
    p.vz[i] += dt_k * (p.fz[i] * im + gz);
    // Eq. 2.33: I dw/dt = sum of contact torques (sphere: I isotropic).
    const double ii = p.inv_inertia[i];
    p.wx[i] += dt_k * p.tx[i] * ii;
    p.wy[i] += dt_k * p.ty[i] * ii;
    p.wz[i] += dt_k * p.tz[i] * ii;
  });
}

void drift(const ParticleView& p, const Box& box, double dt)
{
  const Index n = p.n;
  const int px = box.periodic[0], py = box.periodic[1], pz = box.periodic[2];
  parallel_for(n, [=](Index i) {
    double x = p.x[i] + dt * p.vx[i];
    double y = p.y[i] + dt * p.vy[i];
    double z = p.z[i] + dt * p.vz[i];
    // A centre that crosses a periodic face re-enters from the opposite one (sec. 4.2.1).
    if (px) x = wrap_position(x, box.lo[0], box.len[0]);
    if (py) y = wrap_position(y, box.lo[1], box.len[1]);
    if (pz) z = wrap_position(z, box.lo[2], box.len[2]);
    p.x[i] = x;
    p.y[i] = y;
    p.z[i] = z;
  });
}

namespace {
CAKEFLOW_KERNEL_BEGIN
// |d|^2 of a displacement under the minimum image (one conditional shift per axis; an infinite
// half-length leaves a wall axis alone).
inline double moved2(double dx, double dy, double dz, const double* half, const double* len)
{
  dx = dx > half[0] ? dx - len[0] : (dx < -half[0] ? dx + len[0] : dx);
  dy = dy > half[1] ? dy - len[1] : (dy < -half[1] ? dy + len[1] : dy);
  dz = dz > half[2] ? dz - len[2] : (dz < -half[2] ? dz + len[2] : dz);
  return dx * dx + dy * dy + dz * dz;
}
CAKEFLOW_KERNEL_END
}  // namespace

void kick_drift_blocks(const ParticleView& p, const Box& box, double dt_k, double dt, double gx,
                       double gy, double gz, const double* x0, const double* y0, const double* z0,
                       double* block_max, const double* xr, const double* yr, const double* zr,
                       double* block_max_ref)
{
  const Index n = p.n;
  const Index nb = reduction_blocks(n);
  parallel_for(nb, [=](Index b) {
    double* __restrict x = p.x;
    double* __restrict y = p.y;
    double* __restrict z = p.z;
    double* __restrict vx = p.vx;
    double* __restrict vy = p.vy;
    double* __restrict vz = p.vz;
    double* __restrict wx = p.wx;
    double* __restrict wy = p.wy;
    double* __restrict wz = p.wz;
    const double* __restrict fx = p.fx;
    const double* __restrict fy = p.fy;
    const double* __restrict fz = p.fz;
    const double* __restrict tx = p.tx;
    const double* __restrict ty = p.ty;
    const double* __restrict tz = p.tz;
    const double* __restrict inv_mass = p.inv_mass;
    const double* __restrict inv_inertia = p.inv_inertia;
    const double* __restrict ax = x0;
    const double* __restrict ay = y0;
    const double* __restrict az = z0;
    const double* __restrict bx = xr;
    const double* __restrict by = yr;
    const double* __restrict bz = zr;
    // Box constants; a wall axis gets infinite bounds, so the selects below leave it alone.
    double lo[3], hi[3], len[3], half[3];
    for (int a = 0; a < 3; ++a) {
      const bool per = box.periodic[a] != 0;
      len[a] = box.len[a];
      lo[a] = per ? box.lo[a] : -__builtin_inf();
      hi[a] = per ? box.lo[a] + box.len[a] : __builtin_inf();
      half[a] = per ? 0.5 * box.len[a] : __builtin_inf();
    }
    double m = 0.0, mr = 0.0;
    const Index end = (b + 1) * kReductionBlock < n ? (b + 1) * kReductionBlock : n;
#pragma omp simd reduction(max : m, mr)
    for (Index i = b * kReductionBlock; i < end; ++i) {
      // Eqs. 2.32, 2.33: the opening half-kick, exactly as kick().
      const double im = inv_mass[i];
      const double vxi = vx[i] + dt_k * (fx[i] * im + gx);
      const double vyi = vy[i] + dt_k * (fy[i] * im + gy);
      const double vzi = vz[i] + dt_k * (fz[i] * im + gz);
      vx[i] = vxi; vy[i] = vyi; vz[i] = vzi;
      const double ii = inv_inertia[i];
      wx[i] += dt_k * tx[i] * ii;
      wy[i] += dt_k * ty[i] * ii;
      wz[i] += dt_k * tz[i] * ii;
      // The drift; a centre inside the box moves far less than the box in a step, so one
      // conditional shift wraps it (as wrap_position does).
      double xi = x[i] + dt * vxi, yi = y[i] + dt * vyi, zi = z[i] + dt * vzi;
      xi = xi < lo[0] ? xi + len[0] : (xi >= hi[0] ? xi - len[0] : xi);
      yi = yi < lo[1] ? yi + len[1] : (yi >= hi[1] ? yi - len[1] : yi);
      zi = zi < lo[2] ? zi + len[2] : (zi >= hi[2] ? zi - len[2] : zi);
      x[i] = xi; y[i] = yi; z[i] = zi;
      // Squared displacements (minimum image) since the last neighbour build, as
      // max_displacement2_blocks(), and since the contact near list was made.
      const double d2 = moved2(xi - ax[i], yi - ay[i], zi - az[i], half, len);
      const double e2 = moved2(xi - bx[i], yi - by[i], zi - bz[i], half, len);
      m = d2 > m ? d2 : m;
      mr = e2 > mr ? e2 : mr;
    }
    block_max[b] = m;
    block_max_ref[b] = mr;
  });
}

void max_displacement2_blocks(const ParticleView& p, const Box& box, const double* x0,
                              const double* y0, const double* z0, double* block_max)
{
  const Index n = p.n;
  const Index nb = reduction_blocks(n);
  parallel_for(nb, [=](Index b) {
    double m = 0.0;
    const Index end = (b + 1) * kReductionBlock < n ? (b + 1) * kReductionBlock : n;
    for (Index i = b * kReductionBlock; i < end; ++i) {
      // Both centres are inside the box, so the minimum image is one conditional shift.
      const double dx = min_image(p.x[i] - x0[i], box, 0);
      const double dy = min_image(p.y[i] - y0[i], box, 1);
      const double dz = min_image(p.z[i] - z0[i], box, 2);
      const double d2 = dx * dx + dy * dy + dz * dz;
      m = d2 > m ? d2 : m;
    }
    block_max[b] = m;
  });
}

void kinetic_energy_blocks(const ParticleView& p, double* block_trans, double* block_rot)
{
  const Index n = p.n;
  const Index nb = reduction_blocks(n);
  parallel_for(nb, [=](Index b) {
    double et = 0.0, er = 0.0;
    const Index end = (b + 1) * kReductionBlock < n ? (b + 1) * kReductionBlock : n;
    for (Index i = b * kReductionBlock; i < end; ++i) {
      et += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      er += 0.5 / p.inv_inertia[i] * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
    }
    block_trans[b] = et;
    block_rot[b] = er;
  });
}

}  // namespace cakeflow::kernels
