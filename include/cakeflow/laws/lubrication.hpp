// cakeflow/laws/lubrication.hpp -- the hydrodynamic lubrication force of one pair (sec. 2.4.1) and the
// Stokes-number restitution closure (sec. 3.2), stateless; callable from host and device code.
//
// Orientation and sign: h is the surface-to-surface gap (h = |x_a - x_b| - r_a - r_b for a pair,
// distance of the centre to the plane minus r for a wall; h < 0 is the overlap delta = -h of
// Eq. 2.36), v_n > 0 is the speed at which the surfaces APPROACH (v_n = -(v_a - v_b).n with n the
// unit normal from b to a, as in laws/contact.hpp). The functions return the scalar force along n
// acting on a: F > 0 (repulsive) while approaching, F < 0 (attractive) while separating. b
// receives -F n. With v_rn = (v_a - v_b).n = -v_n this is Eq. 2.34, f = (-6 pi eta R* v_rn A_l) n.
//
// The law, piecewise in the gap (R* of Eq. 2.41; R_j the particle radius the reference scales the
// cut-off, roughness and search range with; see "Radius scale" below):
//
//   h >  range R_j              F = 0                       outside the imaginary sphere (Fig. 2.5)
//   h_c <= h <= range R_j       F = 6 pi mu R* v_n A(h)     Eqs. 2.34, 2.35
//   -rough R_j <= h < h_c       F = 6 pi mu R* v_n A(h_c)   cut-off, extended into the overlap
//   h < -rough R_j              F = 0                       overlap beyond the average roughness
//
// with h_c = cutoff R_j. Reading of the reference (sec. 2.4.1, seed lines 513-532):
//  - Eq. 2.35 is the whole gap function: its leading term R*/h alone gives the classical Reynolds
//    force 6 pi mu R*^2 v_n / h; the other terms are the finite-Reynolds amplification of Lin & Lin
//    (ref. 129; sec. 4.3.2: "at higher Reynolds number (>3) the effect ... is amplified"). The
//    reference gives no Reynolds-number switch, so `amplification` selects Eq. 2.35 (true) or
//    A = R*/h, the classical theory of Fig. 4.3 (false), for every gap.
//  - Cut-off: "for a distance (h) less than the cutoff distance (0.001 R_j) the lubrication force
//    is assumed to be constant": A is frozen at h_c; the force stays proportional to v_n.
//  - Roughness: "extending the cutoff lubrication force to a point where the overlap between the
//    surfaces is equal to the average roughness": the frozen force continues through contact
//    (h < 0) down to delta = roughness R_j (default 0.01, sec. 4.3.2) and ends there. The gap h is
//    the nominal one between the smooth spheres (not measured to the asperity peaks). With
//    roughness = 0 the force ends at contact, h < 0.
//  - Search range: the imaginary sphere is concentric with particle j and of radius 2 R_j
//    (Fig. 2.5, sec. 2.8 "search ... for a larger distance (2R_i)"); another surface is inside it
//    when its nearest point is closer than 2 R_j to x_j, i.e. h < 2 R_j - R_j = R_j, for a wall
//    and a sphere alike: range = 1 (x R_j). The force drops to zero there, as in the reference.
//  - Only the normal component is modelled: the reference defines no tangential (shear) or
//    rotational lubrication term (Eq. 2.34 is along n only; Eq. 2.33 has no lubrication torque).
//
// Radius scale R_j for a pair: the reference writes 0.001 R_j and 2 R_j with the radius of "the
// particle" and simulates lubrication only for equal spheres and sphere-wall (secs. 4.3.2,
// 4.3.3.3), where it is unambiguous. For unequal spheres cakeflow takes R_j = min(r_a, r_b): it is
// symmetric (the pair force stays exactly antisymmetric), it equals the particle radius in both
// cases the reference uses, and the sphere-wall law is its limit r_b -> infinity.
//
// Eq. 2.35 as printed (seed line 522) carries -(1/21) ln(h/R*) next to -0.2 ln(h/R*). In the
// Stokes-flow series for a sphere approaching a plane (Cooley & O'Neill) that term is most likely
// -(1/21) (h/R*) ln(h/R*); the factor h/R* seems lost in print. cakeflow implements the printed
// form. The two differ by (1/21)(1 - h/R*) ln(R*/h): over h_c <= h <= R_j at most 0.95 % of A for
// a sphere and a wall, 1.8 % for equal spheres (at h = R_j, where the force is smallest), and
// < 0.06 % at the cut-off, where the force matters; far below the scatter of Fig. 3.5
// (tests/test_lubrication.cpp bounds it).
//
// Precondition: cutoff > 0 (h_c > 0; host/case.cpp validates it), mu > 0, r > 0.
#pragma once

#include <cmath>

#include "cakeflow/laws/sphere.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow {
namespace lubrication {

CAKEFLOW_KERNEL_BEGIN

// Defaults of the reference: cut-off 0.001 R_j and average roughness 0.01 R_j (sec. 2.4.1,
// sec. 4.3.2), search sphere 2 R_j, i.e. gap range 1 R_j (Fig. 2.5, sec. 2.8).
inline constexpr double kDefaultCutoff = 0.001;
inline constexpr double kDefaultRoughness = 0.01;
inline constexpr double kDefaultRange = 1.0;

// Restitution closures (sec. 3.2): Legendre et al.'s fit of Eq. 3.2 (alpha 0.91, beta 35, for
// particles > 1000 um) and the reference's zirconia fit of Eq. 3.7 (alpha = e_dry = 0.846,
// beta = 34.8, for 200-1000 um).
inline constexpr double kLegendreAlpha = 0.91;
inline constexpr double kLegendreBeta = 35.0;
inline constexpr double kStokesDryRestitution = 0.846;
inline constexpr double kStokesBeta = 34.8;

CAKEFLOW_KERNEL_END

}  // namespace lubrication

// Parameters of the lubrication law (Eqs. 2.34-2.35). Lengths are relative to the radius scale R_j
// (see header). The DEM's contact passes (DemSystem::lubrication) apply it between surfaces in a
// liquid when `enabled`: off unless a liquid case enables it.
struct LubricationParams {
  double mu = 0.0;                              // fluid dynamic viscosity eta_f [Pa s]
  double cutoff = lubrication::kDefaultCutoff;  // h_c / R_j, below which A is frozen
  double roughness =
      lubrication::kDefaultRoughness;         // average roughness / R_j: the overlap where F ends
  bool amplification = true;                  // Eq. 2.35 (true) or classical A = R*/h (false)
  double range = lubrication::kDefaultRange;  // largest gap / R_j with a force (2 R_j sphere)
  bool enabled = false;                       // the contact passes apply the law
};

namespace lubrication {

CAKEFLOW_KERNEL_BEGIN

// Eq. 2.41: 1/R* = 1/R_j + 1/R_l. A wall is the limit R_l -> infinity, R* = R_j.
inline double effective_radius(double r1, double r2) { return r1 * r2 / (r1 + r2); }

// Eq. 2.35 as printed (see header on the -(1/21) ln term), x = h/R*:
//   A = 1/x - 0.2 ln x - (1/21) ln x + 0.24 x + 1.048.
inline double amplification_factor(double h, double r_eff)
{
  const double x = h / r_eff;
  const double lx = std::log(x);
  return 1.0 / x - 0.2 * lx - lx / 21.0 + 0.24 * x + 1.048;
}

// Gap function of Eq. 2.34: Eq. 2.35 with amplification, else the classical Reynolds R*/h.
inline double gap_factor(double h, double r_eff, bool amplification)
{
  return amplification ? amplification_factor(h, r_eff) : r_eff / h;
}

// The resistance c [kg/s] with F = c v_n (Eq. 2.34), over the piecewise range of the header:
// zero beyond the search sphere (Fig. 2.5) and beyond the roughness overlap, A frozen at the
// cut-off h_c below it (sec. 2.4.1). r_eff: R* (Eq. 2.41); r_ref: the radius scale R_j.
inline double resistance(double h, double r_eff, double r_ref, const LubricationParams& p)
{
  if (h > p.range * r_ref || h < -p.roughness * r_ref) return 0.0;
  const double h_c = p.cutoff * r_ref;
  const double h_eff = h < h_c ? h_c : h;
  return 6.0 * pi * p.mu * r_eff * gap_factor(h_eff, r_eff, p.amplification);
}

// Eq. 2.34, F = 6 pi mu R* v_n A, on a along n (v_n > 0 approaching: F > 0, repulsive).
inline double normal_force(double h, double v_n, double r_eff, double r_ref,
                           const LubricationParams& p)
{
  return resistance(h, r_eff, r_ref, p) * v_n;
}

// Eq. 2.34 between two spheres: R* of Eq. 2.41, radius scale min(r1, r2) (see header).
inline double sphere_sphere(double r1, double r2, double h, double v_n, const LubricationParams& p)
{
  const double r_ref = r1 < r2 ? r1 : r2;
  return normal_force(h, v_n, effective_radius(r1, r2), r_ref, p);
}

// Eq. 2.34 between a sphere and a plane wall: R* = r (Eq. 2.41, R_l -> infinity), scale r.
inline double sphere_wall(double r, double h, double v_n, const LubricationParams& p)
{
  return normal_force(h, v_n, r, r, p);
}

// Eq. 3.1: St = m V_imp / (6 pi eta R^2) with m = rho_p pi d^3 / 6, R = d / 2 (= rho_p d V / (9 eta)).
// The impact speed enters as a magnitude.
inline double stokes_number(double rho_p, double d, double v, double mu)
{
  const double r = 0.5 * d;
  const double m = rho_p * pi * d * d * d / 6.0;
  return m * std::fabs(v) / (6.0 * pi * mu * r * r);
}

// Eq. 3.2 (Legendre et al.): e_n = alpha exp(-beta / St); e_n -> 0 as St -> 0 (also for St <= 0,
// no rebound), e_n -> alpha as St -> infinity.
inline double legendre_restitution(double alpha, double beta, double st)
{
  if (!(st > 0.0)) return 0.0;
  return alpha * std::exp(-beta / st);
}

// Eq. 3.7: e_n = 0.846 exp(-34.8 / St) (printed "5t" is St, seed line 1025), with the dry
// restitution e_dry in place of 0.846 (the St > 1000 plateau is the dry value, sec. 3.2.5). This is
// the constant equivalent restitution of sec. 4.3.3.3 for a known impact St.
inline double stokes_restitution(double e_dry, double st)
{
  return legendre_restitution(e_dry, kStokesBeta, st);
}

CAKEFLOW_KERNEL_END

}  // namespace lubrication
}  // namespace cakeflow
