// cakeflow/laws/lu_wei_wei.hpp -- the Lu-Wei-Wei drag of non-spherical particles (sec. 2.3.4.2,
// Eqs. 2.17-2.31) and the projected area of a multisphere clump that it needs (Eqs. 2.21-2.22,
// generalised to any clump: the exact area of the union of the sub-spheres' discs). Stateless;
// callable from host and device code.
//
// Like cakeflow/laws/drag.hpp, the law returns k, the drag coefficient per unit PARTICLE volume
// [kg/(m^3 s)]: a body of volume V_p feels f_d = k V_p (u - V). Eqs. 2.17 and 2.31 as printed carry
// a factor (1 - eps) too many (V_p (1 - eps) (...)); it is dropped here as for Eq. 2.31 in
// docs/physics.md, so that an isolated body (eps = 1) feels C_D rho A |u - V| (u - V) / 2 with
// A = pi d_pv^2 / 4.
//
//   dilute (Eq. 2.17): k = 3 rho eps C_D lambda slip / (4 d_pv)
//   dense (Eq. 2.31):  k = A (1 - eps) mu / (eps (psi d_pv)^2) + B rho slip / (psi d_pv)
// blended across eps = 0.8 by the Huilin-Gidaspow switch phi = 1/2 + atan(262.5 (eps - 0.8)) / pi,
// as drag::gidaspow does (sec. 2.3.4.2: "similar to the Gidaspow drag model a switch function can
// be used").
#pragma once

#include <cmath>

#include "cakeflow/laws/sphere.hpp"
#include "cakeflow/parallel.hpp"

namespace cakeflow::lww {

CAKEFLOW_KERNEL_BEGIN

// The most sub-spheres whose projected area projected_area() forms (its work arrays are on the
// stack); the case loader refuses bigger clumps with drag.model = "lu_wei_wei".
inline constexpr int kMaxDiscs = 64;

// Eq. 2.24 (Ganser 1993): K2 = 10^(1.8148 (-log10 psi)^0.5743); 1 for a sphere.
inline double k2(double psi)
{
  if (!(psi < 1.0)) return 1.0;
  return std::pow(10.0, 1.8148 * std::pow(-std::log10(psi), 0.5743));
}

// Eq. 2.21: K1 = 1 / (d_prj / (3 d_pv) + 2 / (3 sqrt(psi))), d_prj the projected-area diameter
// normal to the slip.
inline double k1(double d_prj, double d_pv, double psi)
{
  return 1.0 / (d_prj / (3.0 * d_pv) + 2.0 / (3.0 * std::sqrt(psi)));
}

// Eq. 2.19 times the slip [m/s], C_D |u - V|, at Re of Eq. 2.20 (Re = eps rho slip d_pv / mu);
// written so that slip -> 0 has its Stokes limit 24 mu / (eps rho d_pv K1).
inline double cd_slip(double eps, double rho, double mu, double d_pv, double slip, double K1,
                      double K2)
{
  const double re = eps * rho * slip * d_pv / mu;
  const double stokes = 24.0 * mu / (eps * rho * d_pv * K1);  // 24 / (Re K1) x slip
  if (!(re > 0.0)) return stokes;
  const double x = re * K1 * K2;
  return stokes * (1.0 + 0.1118 * std::pow(x, 0.6567)) +
         0.4305 * re * K1 * K2 * K2 / (x + 3305.0) * slip;
}

// Eq. 2.28 (Haider-Levenspiel, with Eq. 2.29's dimensionless diameter d*): the terminal velocity of
// an isolated particle of volume-equivalent diameter d_pv and sphericity psi [m/s].
inline double terminal_velocity(double d_pv, double psi, double rho_p, double rho_f, double mu,
                                double g)
{
  const double ds = d_pv * std::cbrt(g * rho_f * (rho_p - rho_f) / (mu * mu));  // Eq. 2.29
  const double scale = std::cbrt(rho_f * rho_f / (g * mu * (rho_p - rho_f)));
  return 1.0 / ((18.0 / (ds * ds) + (2.3343 - 1.7439 * psi) / std::sqrt(ds)) * scale);
}

// The suspension factor's exponent 2 + (gamma - 2) n of Eq. 2.25 (lambda = eps^exponent), with
// gamma of Eq. 2.26 and n of Eq. 2.30 at the terminal Reynolds number of Eq. 2.27,
// Re_t = rho_f u_t d_pv / mu, u_t of Eq. 2.28. The logarithms are natural and Re_t takes the
// liquid's density (Eq. 2.27 prints rho_p): so the exponents of Table 4.12 come out (D: -2.2413
// against the printed -2.2463, E: -0.582 against -0.593; the printed rho_p would give -1.91 and
// -0.45).
inline double suspension_exponent(double d_pv, double psi, double rho_p, double rho_f, double mu,
                                  double g)
{
  const double re_t = rho_f * terminal_velocity(d_pv, psi, rho_p, rho_f, mu, g) * d_pv / mu;
  const double gamma =
      1.002 / std::pow(psi, 2.145) -
      0.0429 * std::exp(std::log(re_t / std::pow(psi, 3.1618)) / 3.749);  // Eq. 2.26
  const double l = std::log(re_t * psi);
  const double n = std::exp(-0.0153 * l * l - 0.0279 * l + 1.6896);  // Eq. 2.30
  return 2.0 + (gamma - 2.0) * n;
}

// The species constants of the law (host-computed once; see the functions above).
struct Shape {
  double d_pv = 0.0;      // volume-equivalent diameter, Eq. 2.18 [m]
  double psi = 1.0;       // sphericity, Eq. 2.23
  double K2 = 1.0;        // Eq. 2.24
  double exponent = 2.0;  // 2 + (gamma - 2) n of Eq. 2.25
};

// The dilute branch (Eq. 2.17 without the extra (1 - eps)), per unit particle volume.
inline double dilute(double eps, double rho, double mu, double slip, double d_prj, const Shape& s)
{
  const double lambda = std::pow(eps, s.exponent);  // Eq. 2.25
  const double K1 = k1(d_prj, s.d_pv, s.psi);
  return 0.75 * rho * eps * lambda * cd_slip(eps, rho, mu, s.d_pv, slip, K1, s.K2) / s.d_pv;
}

// The dense branch: Ergun (Eq. 2.31 without the extra (1 - eps)) on the diameter psi d_pv.
inline double dense(double eps, double rho, double mu, double slip, const Shape& s, double A,
                    double B)
{
  const double d = s.psi * s.d_pv;
  return A * (1.0 - eps) * mu / (eps * d * d) + B * rho * slip / d;
}

// k of the Lu-Wei-Wei law: the two branches blended across eps = 0.8 (see the file comment).
// A, B: Ergun's coefficients (150 and 1.75 by default, drag.viscous_coefficient /
// drag.inertial_coefficient do not apply to clumps).
inline double k(double eps, double rho, double mu, double slip, double d_prj, const Shape& s,
                double A = 150.0, double B = 1.75)
{
  const double phi = 0.5 + std::atan(262.5 * (eps - 0.8)) / pi;
  return (1.0 - phi) * dense(eps, rho, mu, slip, s, A, B) +
         phi * dilute(eps, rho, mu, slip, d_prj, s);
}

// Eq. 2.22: the area of the union of two discs of radius R whose centres lie zeta apart (the
// projection of two equal sub-spheres), 2 pi R^2 minus their lens.
inline double two_disc_area(double R, double zeta)
{
  if (zeta >= 2.0 * R) return 2.0 * pi * R * R;
  return 2.0 * pi * R * R - (2.0 * R * R * std::acos(zeta / (2.0 * R)) -
                             0.5 * zeta * std::sqrt(4.0 * R * R - zeta * zeta));
}

// Green's theorem's 1/2 (x dy - y dx) along the arc [t1, t2] of the circle (cx, cy, r).
inline double arc_area(double cx, double cy, double r, double t1, double t2)
{
  return 0.5 * (r * r * (t2 - t1) + r * cx * (std::sin(t2) - std::sin(t1)) -
                r * cy * (std::cos(t2) - std::cos(t1)));
}

// The exact area of the union of n <= kMaxDiscs discs (cx, cy, r), by Green's theorem over the
// arcs of each circle that no other disc covers: area = sum over those arcs of
// 1/2 (r^2 dtheta + r cx d(sin) - r cy d(cos)). A disc inside another (or equal to an earlier one)
// has no uncovered arc. Exact up to round-off for any arrangement (two discs: Eq. 2.22).
inline double union_disc_area(int n, const double* cx, const double* cy, const double* r)
{
  constexpr double two_pi = 2.0 * pi;
  double area = 0.0;
  for (int i = 0; i < n; ++i) {
    double lo[2 * kMaxDiscs], hi[2 * kMaxDiscs];
    int m = 0;
    bool covered = false;
    for (int j = 0; j < n && !covered; ++j) {
      if (j == i) continue;
      const double dx = cx[j] - cx[i], dy = cy[j] - cy[i];
      const double d = std::sqrt(dx * dx + dy * dy);
      if (d >= r[i] + r[j]) continue;  // apart (or touching)
      if (d + r[i] <= r[j]) {          // i inside j; equal discs: the later one is covered
        if (d + r[i] < r[j] || r[i] < r[j] || j < i) covered = true;
        continue;
      }
      if (d + r[j] <= r[i]) continue;  // j inside i: covers none of i's circle
      double c = (r[i] * r[i] + d * d - r[j] * r[j]) / (2.0 * r[i] * d);
      c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
      const double h = std::acos(c);
      double a = std::atan2(dy, dx) - h;  // the covered arc [a, a + 2h], a in [0, 2 pi)
      a = std::fmod(a, two_pi);
      if (a < 0.0) a += two_pi;
      const double b = a + 2.0 * h;
      if (b > two_pi) {  // wraps: two pieces
        lo[m] = a, hi[m] = two_pi, ++m;
        lo[m] = 0.0, hi[m] = b - two_pi, ++m;
      } else {
        lo[m] = a, hi[m] = b, ++m;
      }
    }
    if (covered) continue;
    for (int s = 1; s < m; ++s) {  // insertion sort by start
      const double l = lo[s], u = hi[s];
      int t = s - 1;
      while (t >= 0 && lo[t] > l) {
        lo[t + 1] = lo[t], hi[t + 1] = hi[t];
        --t;
      }
      lo[t + 1] = l, hi[t + 1] = u;
    }
    // the uncovered arcs between the merged covered intervals
    double at = 0.0;  // start of the current uncovered stretch
    for (int s = 0; s < m; ++s) {
      if (lo[s] > at) area += arc_area(cx[i], cy[i], r[i], at, lo[s]);
      if (hi[s] > at) at = hi[s];
    }
    if (at < two_pi) area += arc_area(cx[i], cy[i], r[i], at, two_pi);
  }
  return area;
}

// The projected area of a clump along the unit direction (nx, ny, nz): the union of the discs of
// its n <= kMaxDiscs sub-spheres (centres x, y, z relative to any origin, radii r) on the plane
// normal to n [m^2]. The projected-area diameter of Eq. 2.21 is sqrt(4 A / pi).
inline double projected_area(int n, const double* x, const double* y, const double* z,
                             const double* r, double nx, double ny, double nz)
{
  // e1: the axis least aligned with n, minus its component along n; e2 = n x e1.
  const double ax = std::fabs(nx), ay = std::fabs(ny), az = std::fabs(nz);
  double ex = 0.0, ey = 0.0, ez = 0.0;
  if (ax <= ay && ax <= az) ex = 1.0;
  else if (ay <= az) ey = 1.0;
  else ez = 1.0;
  const double dot = ex * nx + ey * ny + ez * nz;
  ex -= dot * nx, ey -= dot * ny, ez -= dot * nz;
  const double inv = 1.0 / std::sqrt(ex * ex + ey * ey + ez * ez);
  ex *= inv, ey *= inv, ez *= inv;
  const double fx = ny * ez - nz * ey, fy = nz * ex - nx * ez, fz = nx * ey - ny * ex;
  double cx[kMaxDiscs], cy[kMaxDiscs];
  for (int k = 0; k < n; ++k) {
    cx[k] = x[k] * ex + y[k] * ey + z[k] * ez;
    cy[k] = x[k] * fx + y[k] * fy + z[k] * fz;
  }
  return union_disc_area(n, cx, cy, r);
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow::lww
