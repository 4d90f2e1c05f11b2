// cakeflow/laws/drag.hpp -- drag closures (sec. 2.3.4). Stateless; callable from host and device code.
//
// Each law returns k, the drag coefficient per unit PARTICLE volume [kg/(m^3 s)]: a particle of
// volume V_p feels f_d = k V_p (u - V), and a cell of void fraction eps exchanges the momentum
// density S_pf = beta (<V> - u) with beta = (1 - eps) k (the coefficient per unit cell volume).
// Writing k avoids the 0/0 of beta / (1 - eps) for an isolated particle (eps -> 1).
//
//   slip = |u - V| (interstitial), Re = eps rho slip d / mu (Eqs. 2.14, 2.20)
#pragma once

#include <cmath>

#include "cakeflow/laws/sphere.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow::drag {

CAKEFLOW_KERNEL_BEGIN

inline double reynolds(double eps, double rho, double slip, double d, double mu)
{
  return eps * rho * slip * d / mu;
}

// Ergun, Eq. 2.31. As printed, Eq. 2.31 carries a factor (1 - eps) too many (V_p (1 - eps) (...)):
// with it a packed bed would give (1 - eps) times the Ergun pressure drop of Eq. 4.1. The form below
// reproduces Eq. 4.1 exactly in steady uniform flow:
//   k = A (1-eps) mu / (eps d^2) + B rho slip / d   (beta = (1-eps) k).
inline double ergun(double eps, double d, double mu, double rho, double slip, double A, double B)
{
  return A * (1.0 - eps) * mu / (eps * d * d) + B * rho * slip / d;
}

// Fand et al. coefficient ranges quoted with Eq. 2.31: (150, 1.75) below Re 5, (182, 1.92) up to
// Re 80, (225, 1.61) above.
inline void fand_coefficients(double re, double& A, double& B)
{
  if (re < 5.0) {
    A = 150.0;
    B = 1.75;
  } else if (re <= 80.0) {
    A = 182.0;
    B = 1.92;
  } else {
    A = 225.0;
    B = 1.61;
  }
}

// Beetstra F(eps, Re) of Eq. 2.13 (mean Reynolds number of Eq. 2.14).
inline double beetstra_F(double eps, double re)
{
  const double s = 1.0 - eps;
  double F = 10.0 * s / (eps * eps) + eps * eps * (1.0 + 1.5 * std::sqrt(s));
  if (re > 0.0) {
    F += 0.413 * re / (24.0 * eps * eps) *
         (1.0 / eps + 3.0 * eps * s + 8.4 * std::pow(re, -0.343)) /
         (1.0 + std::pow(10.0, 3.0 * s) * std::pow(re, -0.5 - 2.0 * s));
  }
  return F;
}

// Poly-disperse factor p(y), y = d / <d> (Eq. 2.12; <d> the Sauter mean of Eq. 2.15), of a
// Model A solver, in which the particle feels the mean pressure gradient -V_p grad p separately.
// Beetstra, van der Hoef & Kuipers, AIChE J. 53 (2007) 489, fit the force on species i of a
// bi-disperse array as F_i / F = eps y + (1 - eps) y^2 + 0.064 eps y^3 (with van der Hoef et al.,
// J. Fluid Mech. 528 (2005) 233); their erratum (AIChE J. 53 (2007) 3020) states that this factor
// differs between Models A and B. Its (1 - eps) y^2 part, proportional to the particle's volume, is
// the share of the mean pressure gradient; with that share applied separately the Model A drag
// factor is y_i (MFIX's reading of the erratum: F_cor = y_i for Model A, the y^3 term neglected;
// CFDEMcoupling-PFM keeps y + 0.064 y^3). p = y gives the mixture exactly the drag of a mono bed of
// <d> (sum x_i p(y_i) / y_i^2 = sum x_i / y_i = 1) and p(1) = 1. docs/physics.md, "Drag closures".
inline double beetstra_poly_model_a(double y) { return y; }
// The seed's Eq. 2.11 as printed: eps y + (1 - eps) y^2 + 0.022 (1 - eps) (y^2 - y)
// = y + 1.022 (1 - eps) y (y - 1): the total-force factor (with 0.022 (y^2 - y) in place of the
// paper's 0.064 eps y^3) applied to the Model A drag; drag.polydisperse = "seed".
inline double beetstra_poly_seed(double eps, double y)
{
  const double s = 1.0 - eps;
  return eps * y + s * y * y + 0.022 * s * (y * y - y);
}

// Beetstra, Eq. 2.10: a particle feels 3 pi mu d eps beta_j (u - V), beta_j = p(y) F (Eq. 2.11)
// with F at the mean Reynolds number of Eq. 2.14 (built on <d>); per unit particle volume
// k = 18 mu eps p(y) F / d^2. One size: y = 1, p = 1 in both forms.
inline double beetstra(double eps, double d, double dmean, double mu, double rho, double slip,
                       bool seed_factor = false)
{
  const double y = d / dmean;
  const double poly = seed_factor ? beetstra_poly_seed(eps, y) : beetstra_poly_model_a(y);
  const double F = beetstra_F(eps, reynolds(eps, rho, slip, dmean, mu));
  return 18.0 * mu * eps * poly * F / (d * d);
}
inline double beetstra_mono(double eps, double d, double mu, double rho, double slip)
{
  return beetstra(eps, d, d, mu, rho, slip);
}

// Di Felice (1994): per particle 1/8 C_D rho pi d^2 eps^2 slip (u - V) eps^-chi, with
// C_D = (0.63 + 4.8 / sqrt(Re))^2 and chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2).
// chi_fixed > 0 replaces chi by a fixed voidage exponent (a hindered-settling exponent to calibrate).
inline double di_felice(double eps, double d, double mu, double rho, double slip,
                        double chi_fixed = 0.0)
{
  const double re = reynolds(eps, rho, slip, d, mu);
  if (re <= 0.0) {
    // Stokes limit of C_D slip: (4.8)^2 mu / (eps rho d); chi -> 3.7 - 0.65 exp(-large) = 3.7.
    const double cd_slip = 4.8 * 4.8 * mu / (eps * rho * d);
    return 0.75 * cd_slip * rho * eps * eps * std::pow(eps, chi_fixed > 0.0 ? -chi_fixed : -3.7) /
           d;
  }
  const double a = 0.63 + 4.8 / std::sqrt(re);
  const double cd = a * a;
  const double l = 1.5 - std::log10(re);
  const double chi = chi_fixed > 0.0 ? chi_fixed : 3.7 - 0.65 * std::exp(-0.5 * l * l);
  // 1/8 C_D rho pi d^2 eps^2 slip eps^-chi per particle, over V_p = pi d^3 / 6
  return 0.75 * cd * rho * eps * eps * slip * std::pow(eps, -chi) / d;
}

// Gidaspow: Ergun (150, 1.75) in dense beds, Wen-Yu above eps 0.8, blended smoothly by the
// Huilin-Gidaspow switch phi = 1/2 + atan(262.5 (eps - 0.8)) / pi.
inline double gidaspow(double eps, double d, double mu, double rho, double slip)
{
  const double re = rho * eps * slip * d / mu;
  double cd = 0.44;
  if (re < 1000.0) cd = re > 0.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.0;
  // Wen-Yu: beta = 3/4 C_D rho eps (1-eps) slip / d eps^-2.65; Stokes limit C_D slip = 24 mu / (rho eps d).
  const double cd_slip = re > 0.0 ? cd * slip : 24.0 * mu / (rho * eps * d);
  const double wen_yu = 0.75 * cd_slip * rho * eps / d * std::pow(eps, -2.65);
  const double erg = ergun(eps, d, mu, rho, slip, 150.0, 1.75);
  const double phi = 0.5 + std::atan(262.5 * (eps - 0.8)) / pi;
  return (1.0 - phi) * erg + phi * wen_yu;
}

// Wall hindrance of a sphere of diameter d settling along the axis of a column of diameter D
// (lambda = d / D < 1): Francis (1933) gives u / u_inf = ((1 - lambda) / (1 - 0.475 lambda))^4 in the
// Stokes regime; the drag coefficient is multiplied by the inverse, with the exponent n free (4 is
// Francis's value; larger Re lowers it). Not in the reference: an effect for calibrating bounded
// columns (the unresolved grid cannot see a wall a few diameters away). D <= d is refused by the case.
inline double wall_factor(double d, double column_diameter, double n)
{
  if (!(column_diameter > 0.0)) return 1.0;
  const double lambda = d / column_diameter;
  if (lambda >= 1.0) return 1.0;
  return std::pow((1.0 - 0.475 * lambda) / (1.0 - lambda), n);
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow::drag
