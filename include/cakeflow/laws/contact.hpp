// cakeflow/laws/contact.hpp -- the Hertz-Mindlin contact law of one pair, stateless (sec. 2.4.2).
//
// Orientation: the pair is (a, b), `n` is the unit normal from b to a (Eq. 2.42, erratum: a
// difference of positions), `delta` the overlap (Eq. 2.36), `vr` the velocity of a's surface
// relative to b's at the contact point, `wr` = w_a - w_b. The returned force acts on a; b receives
// exactly its negative, so momentum is conserved to the last bit.
//
// Conventions (docs/physics.md):
//  - the normal force is not clamped at zero while the spheres overlap (LIGGGHTS 3.8 convention),
//    so the measured restitution equals the input e_n to within the integration error;
//  - tangential damping uses G* in Eq. 2.49 (the reference prints E*; LIGGGHTS and Tsuji use the
//    tangential stiffness 8 G* sqrt(R* delta), see docs/physics.md);
//  - with adhesion, the load that limits sliding (Eq. 2.45) and sets the rolling torque
//    (Eq. 2.56) is, by interaction.adhesive_load, the seed's net normal force |f_el - F_JKR|
//    (Eqs. 2.45, 2.53-2.56; the default) or Thornton-Yin's f_el + F_JKR (the pull-off load adds
//    to the contact load); without adhesion both are f_el;
//  - the rolling torque uses the elastic (+ adhesive) normal force, not the dashpot, as LIGGGHTS'
//    rolling_friction cdt does.
#pragma once

#include <cmath>

#include "cakeflow/params.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow {

CAKEFLOW_KERNEL_BEGIN

struct PairForce {
  double fx, fy, fz;     // force on a
  double tax, tay, taz;  // torque on a (tangential Eq. 2.50 + rolling Eq. 2.51)
  double tbx, tby, tbz;  // torque on b
};

// Hertz-Mindlin with Di Renzo history, Coulomb limit, rolling resistance and JKR (Eqs. 2.36-2.56).
// (sx, sy, sz): tangential displacement of the contact (Eq. 2.48), updated in place.
// m_eff: the effective mass (Eq. 2.44).
inline PairForce hertz_mindlin(const PairLaw& law, double nx, double ny, double nz, double delta,
                               double r_eff, double m_eff, double ra, double rb, double vrx,
                               double vry, double vrz, double wrx, double wry, double wrz,
                               double dt, double& sx, double& sy, double& sz)
{
  PairForce out;
  const double sqrt_rd = std::sqrt(r_eff * delta);
  const double damp = std::sqrt(m_eff * sqrt_rd);  // sqrt(m*) (R* delta)^(1/4) of Eqs. 2.43, 2.49

  // Normal: Hertz elastic (Eq. 2.39), viscous damping (Eq. 2.43), JKR pull (Eq. 2.54).
  const double f_el = law.k_n * sqrt_rd * delta;
  const double gamma_n = law.c_n * damp;
  const double vn = vrx * nx + vry * ny + vrz * nz;
  const double f_jkr = law.f_adh * r_eff;
  const double f_n = f_el - gamma_n * vn - f_jkr;
  // The load of the Coulomb limit and the rolling torque, |f_cnwa^el| of Eqs. 2.45, 2.53, 2.56:
  // the net |f_el - F_JKR| (the seed's; tensile when f_el < F_JKR, taken by its modulus) or
  // Thornton-Yin's f_el + F_JKR, by the sign of law.f_adh_load; the dashpot is left out (below).
  const double load = std::fabs(f_el + law.f_adh_load * r_eff);

  // Tangential history (Eq. 2.48): project the stored displacement onto the current tangent plane
  // (the normal turns by O(w dt) per step, so the length change is second order, as in LAMMPS'
  // gran/hertz/history), then add this step's tangential slip.
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  const double sn = sx * nx + sy * ny + sz * nz;
  sx += vtx * dt - sn * nx;
  sy += vty * dt - sn * ny;
  sz += vtz * dt - sn * nz;

  // Mindlin spring (Eq. 2.46) and dashpot (Eq. 2.49), limited by Coulomb (Eq. 2.45).
  const double k_t = law.k_t * sqrt_rd;
  const double gamma_t = law.c_t * damp;
  double ftx = -k_t * sx - gamma_t * vtx;
  double fty = -k_t * sy - gamma_t * vty;
  double ftz = -k_t * sz - gamma_t * vtz;
  const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
  const double f_crit = law.mu_s * load;
  // Sliding: the force sits on the Coulomb limit; the spring is reset so that it, with the
  // dashpot, gives that force (Luding's truncation keeps the history consistent). Written as
  // selects (scale 1 while sticking), so a run of pairs evaluates in SIMD lanes.
  const double fc2 = f_crit * f_crit;
  // Sliding: the force sits on the Coulomb limit; the spring is reset so that it, with the
  // dashpot, gives that force (Luding's truncation keeps the history consistent). Written as
  // selects (scale 1 while sticking), so a run of pairs evaluates in SIMD lanes; both quotients,
  // f_crit / |f_t| and 1 / k_t, come from one reciprocal (the divider bounds this loop).
  const double ft_norm = std::sqrt(ft2 > fc2 ? ft2 : 1.0);
  const double kt_safe = k_t > 0.0 ? k_t : 1.0;
  const double q = 1.0 / (ft_norm * kt_safe);
  const double scale = ft2 > fc2 ? f_crit * (kt_safe * q) : 1.0;
  ftx *= scale;
  fty *= scale;
  ftz *= scale;
  const double inv_kt = k_t > 0.0 ? ft_norm * q : 0.0;
  sx = ft2 > fc2 ? -(ftx + gamma_t * vtx) * inv_kt : sx;
  sy = ft2 > fc2 ? -(fty + gamma_t * vty) * inv_kt : sy;
  sz = ft2 > fc2 ? -(ftz + gamma_t * vtz) * inv_kt : sz;

  out.fx = f_n * nx + ftx;
  out.fy = f_n * ny + fty;
  out.fz = f_n * nz + ftz;

  // Torque of the tangential force about each centre (Eq. 2.50 / 2.55): -R n x f_t.
  const double cx = ny * ftz - nz * fty;
  const double cy = nz * ftx - nx * ftz;
  const double cz = nx * fty - ny * ftx;
  out.tax = -ra * cx;
  out.tay = -ra * cy;
  out.taz = -ra * cz;
  out.tbx = -rb * cx;
  out.tby = -rb * cy;
  out.tbz = -rb * cz;

  // Constant-torque rolling resistance (Eqs. 2.51, 2.52, 2.56) against the relative rotation; the
  // twisting (normal) part is removed, as in LIGGGHTS' rolling_friction cdt.
  const double wr2 = wrx * wrx + wry * wry + wrz * wrz;
  // (mu_r >= 0: with mu_r = 0 the torque is zero either way.)
  const double m = wr2 > 0.0 ? law.mu_r * r_eff * load / std::sqrt(wr2) : 0.0;
  double mrx = -m * wrx, mry = -m * wry, mrz = -m * wrz;
  const double mn = mrx * nx + mry * ny + mrz * nz;
  mrx -= mn * nx;
  mry -= mn * ny;
  mrz -= mn * nz;
  out.tax += mrx;
  out.tay += mry;
  out.taz += mrz;
  out.tbx -= mrx;
  out.tby -= mry;
  out.tbz -= mrz;
  return out;
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow
