// tests/test_lubrication.cpp -- the lubrication law of sec. 2.4.1 (Eqs. 2.34, 2.35, cut-off,
// roughness, search sphere) and the Stokes-number restitution of sec. 3.2 (Eqs. 3.1, 3.2, 3.7),
// cakeflow/laws/lubrication.hpp.
//
// The expected values are written out here from the equations, independently of the kernel:
//   F = 6 pi mu R* v_n A(h),  A = R*/h - 0.2 ln(h/R*) - (1/21) ln(h/R*) + 0.24 h/R* + 1.048,
// or A = R*/h (classical Reynolds, amplification off). The dynamics tests integrate a sphere
// approaching a wall under lubrication alone (RK4, in the test) and compare with the closed-form
// first integral m (v0 - v) = integral of 6 pi mu R* A(h') dh' from h to h0, which holds because
// m dv/dt = -c(h) v and dh/dt = -v give m dv = c(h) dh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "cakeflow/laws/lubrication.hpp"

namespace lub = cakeflow::lubrication;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Zirconia in ethanol, the reference's lubrication validation (sec. 4.3.2): d = 250 um.
constexpr double kR = 125e-6;    // m
constexpr double kRho = 6060.0;  // kg/m^3 (sec. 3.2.2)
constexpr double kMu = 1.2e-3;   // Pa s (ethanol)

double sphere_mass(double r, double rho) { return rho * 4.0 / 3.0 * kPi * r * r * r; }

cakeflow::LubricationParams params(bool amplification)
{
  cakeflow::LubricationParams p{kMu};
  p.amplification = amplification;
  return p;  // cutoff 0.001, roughness 0.01, range 1 (x R_j): the reference's values
}

// Eq. 2.35 as printed, written out.
double a_printed(double h, double rs)
{
  const double x = h / rs;
  return 1.0 / x - 0.2 * std::log(x) - (1.0 / 21.0) * std::log(x) + 0.24 * x + 1.048;
}

// Antiderivative of a_printed in h: rs [ln x - (0.2 + 1/21)(x ln x - x) + 0.12 x^2 + 1.048 x].
double a_printed_integral(double h, double rs)
{
  const double x = h / rs;
  const double k = 0.2 + 1.0 / 21.0;
  return rs * (std::log(x) - k * (x * std::log(x) - x) + 0.12 * x * x + 1.048 * x);
}

// Relative comparison helper: |a - b| <= tol |b|.
void expect_rel(double a, double b, double tol)
{
  EXPECT_LE(std::fabs(a - b), tol * std::fabs(b)) << "got " << a << ", expected " << b;
}

}  // namespace

// ---- the force law --------------------------------------------------------------------------

// Sphere-wall (R* = R, Eq. 2.41 with R_l -> infinity) against Eqs. 2.34-2.35 written out.
// Tolerance 1e-13 relative: the same arithmetic in a different order, a few ulp apart.
TEST(Lubrication, SphereWallMatchesEq234And235)
{
  const auto p = params(true);
  const double v = 0.05;  // m/s approach
  for (double x : {0.001, 0.002, 0.01, 0.05, 0.1, 0.3, 0.7, 1.0}) {
    const double h = x * kR;
    const double expected = 6.0 * kPi * kMu * kR * v * a_printed(h, kR);
    expect_rel(lub::sphere_wall(kR, h, v, p), expected, 1e-13);
  }
  // At h = R* the logarithms vanish: A = 1 + 0.24 + 1.048 (tolerance 1e-15, rounding).
  expect_rel(lub::amplification_factor(kR, kR), 2.288, 1e-15);
}

// Amplification off: the classical Reynolds force 6 pi mu R*^2 v / h (sec. 4.3.2's "classical
// lubrication theory"), for a wall, equal spheres (R* = R/2) and a 1:3 pair (R* = 3R/4 for R, 3R).
// Tolerance 1e-13 relative (rounding only).
TEST(Lubrication, ClassicalReynoldsWithoutAmplification)
{
  const auto p = params(false);
  const double v = 0.02;
  for (double x : {0.001, 0.01, 0.1, 0.5, 1.0}) {
    const double h = x * kR;
    expect_rel(lub::sphere_wall(kR, h, v, p), 6.0 * kPi * kMu * kR * kR * v / h, 1e-13);
    const double rh = 0.5 * kR;
    expect_rel(lub::sphere_sphere(kR, kR, h, v, p), 6.0 * kPi * kMu * rh * rh * v / h, 1e-13);
    const double r3 = 3.0 * kR * kR / (4.0 * kR);  // R * 3R / (R + 3R)
    expect_rel(lub::sphere_sphere(kR, 3.0 * kR, h, v, p), 6.0 * kPi * kMu * r3 * r3 * v / h, 1e-13);
  }
}

// Equal spheres with the amplification: Eq. 2.35 takes h / R* with R* = R / 2 (Eq. 2.41), while
// the cut-off, roughness and range scale with the particle radius R. Tolerance 1e-13 relative.
TEST(Lubrication, EqualSpheresUseEffectiveRadius)
{
  const auto p = params(true);
  const double v = 0.03, rs = 0.5 * kR;
  for (double x : {0.002, 0.01, 0.2, 0.9}) {
    const double h = x * kR;
    expect_rel(lub::sphere_sphere(kR, kR, h, v, p), 6.0 * kPi * kMu * rs * v * a_printed(h, rs),
               1e-13);
  }
  // Below the cut-off 0.001 R (= 0.002 R*), A is frozen at h_c = 0.001 R.
  const double h_c = 0.001 * kR;
  expect_rel(lub::sphere_sphere(kR, kR, 0.2 * h_c, v, p),
             6.0 * kPi * kMu * rs * v * a_printed(h_c, rs), 1e-13);
}

// Sign: the force resists the relative normal motion (Eq. 2.34 with v_rn = -v_n): repulsive while
// approaching, attractive while separating, exactly odd in v_n, zero at rest. Exact comparisons:
// F is c(h) v_n with c independent of v_n, and negation is exact in floating point.
TEST(Lubrication, SignResistsRelativeMotion)
{
  const auto p = params(true);
  for (double h : {-0.005 * kR, 0.0, 0.0005 * kR, 0.01 * kR, 0.5 * kR}) {
    const double approach = lub::sphere_sphere(kR, 2.0 * kR, h, 0.1, p);
    const double separate = lub::sphere_sphere(kR, 2.0 * kR, h, -0.1, p);
    EXPECT_GT(approach, 0.0) << "h = " << h;
    EXPECT_EQ(separate, -approach) << "h = " << h;
    EXPECT_EQ(lub::sphere_sphere(kR, 2.0 * kR, h, 0.0, p), 0.0);
  }
}

// Cut-off (sec. 2.4.1): below h_c = 0.001 R the force is the one at h_c, held through contact
// (h < 0) to an overlap equal to the average roughness 0.01 R, and zero at larger overlap. Exact
// comparisons: the kernel evaluates the same expression at the same h_c on every branch.
TEST(Lubrication, CutoffHoldsForceConstantThroughRoughness)
{
  for (bool amp : {true, false}) {
    const auto p = params(amp);
    const double v = 0.04, h_c = 0.001 * kR, h_r = 0.01 * kR;
    const double f_c = lub::sphere_wall(kR, h_c, v, p);
    for (double h : {0.999 * h_c, 0.5 * h_c, 0.0, -0.5 * h_r, -h_r})
      EXPECT_EQ(lub::sphere_wall(kR, h, v, p), f_c) << "amp " << amp << " h = " << h;
    // Just above h_c the force is larger still (it would grow without the cut-off).
    EXPECT_LT(lub::sphere_wall(kR, 1.01 * h_c, v, p), f_c);
    // The roughness extension ends at overlap h_r.
    EXPECT_EQ(lub::sphere_wall(kR, -1.001 * h_r, v, p), 0.0);
    // Without roughness the force ends at contact.
    auto smooth = p;
    smooth.roughness = 0.0;
    EXPECT_EQ(lub::sphere_wall(kR, 0.0, v, smooth), f_c);
    EXPECT_EQ(lub::sphere_wall(kR, -1e-3 * h_c, v, smooth), 0.0);
    // The cut-off value is what Eq. 2.34 gives at h_c: 6 pi mu R v A(h_c) (1e-13, rounding).
    const double a_c = amp ? a_printed(h_c, kR) : kR / h_c;
    expect_rel(f_c, 6.0 * kPi * kMu * kR * v * a_c, 1e-13);
  }
}

// Search range (Fig. 2.5, sec. 2.8): a surface inside the imaginary sphere of radius 2 R about the
// centre, i.e. h <= R, feels the force; beyond, none. For equal spheres the range is R (not R*).
// Exact zero comparisons.
TEST(Lubrication, ZeroBeyondSearchSphere)
{
  const auto p = params(true);
  const double v = 0.1;
  EXPECT_GT(lub::sphere_wall(kR, kR, v, p), 0.0);
  EXPECT_EQ(lub::sphere_wall(kR, 1.0001 * kR, v, p), 0.0);
  EXPECT_EQ(lub::sphere_wall(kR, 10.0 * kR, v, p), 0.0);
  EXPECT_GT(lub::sphere_sphere(kR, kR, 0.99 * kR, v, p), 0.0);  // 0.99 R = 1.98 R*: inside
  EXPECT_EQ(lub::sphere_sphere(kR, kR, 1.01 * kR, v, p), 0.0);
  // Unequal pair: the smaller radius sets the range (symmetric in the pair).
  EXPECT_GT(lub::sphere_sphere(kR, 4.0 * kR, 0.99 * kR, v, p), 0.0);
  EXPECT_EQ(lub::sphere_sphere(kR, 4.0 * kR, 1.01 * kR, v, p), 0.0);
  EXPECT_EQ(lub::sphere_sphere(4.0 * kR, kR, 1.01 * kR, v, p), 0.0);
  // A larger range parameter extends it.
  auto wide = p;
  wide.range = 2.0;
  EXPECT_GT(lub::sphere_wall(kR, 1.5 * kR, v, wide), 0.0);
}

// A wall is a sphere of infinite radius: sphere_sphere(r, 1e12 r) equals sphere_wall(r) over the
// whole piecewise law. Tolerance 1e-10 relative: R* = r / (1 + 1e-12) differs from r by 1e-12
// relative, which A(h) (leading term R*/h, F ~ R*^2) amplifies at most a few times.
TEST(Lubrication, WallIsSphereOfInfiniteRadius)
{
  for (bool amp : {true, false}) {
    const auto p = params(amp);
    const double v = -0.07;  // separating, to exercise the sign too
    for (double x : {-0.02, -0.01, -0.003, 0.0, 0.0005, 0.001, 0.004, 0.05, 0.4, 1.0, 1.2}) {
      const double h = x * kR;
      const double wall = lub::sphere_wall(kR, h, v, p);
      const double big = lub::sphere_sphere(kR, 1e12 * kR, h, v, p);
      if (wall == 0.0) EXPECT_EQ(big, 0.0) << "x = " << x;
      else expect_rel(big, wall, 1e-10);
    }
  }
}

// Monotonic: between the cut-off and the range the force decreases strictly with the gap, for a
// wall, equal spheres and a 1:3 pair, with and without amplification. With amplification
// dA/dh < 0 for h < 2.62 R*, and h <= R_j <= 2 R* (R_j = min radius), so it holds everywhere in
// range. The amplified force also exceeds the classical one everywhere in range (sec. 4.3.2:
// the amplification raises the force, lowering the restitution).
TEST(Lubrication, MonotonicDecreasingInGap)
{
  const double v = 0.05;
  const auto amp = params(true), cls = params(false);
  const double radii[3][2] = {{kR, 1e12 * kR}, {kR, kR}, {kR, 3.0 * kR}};
  for (const auto& rr : radii) {
    double prev_a = std::numeric_limits<double>::infinity(), prev_c = prev_a;
    for (int k = 0; k <= 300; ++k) {
      const double h = 0.001 * kR * std::pow(1000.0, k / 300.0);  // h_c .. R, log-spaced
      const double fa = lub::sphere_sphere(rr[0], rr[1], h, v, amp);
      const double fc = lub::sphere_sphere(rr[0], rr[1], h, v, cls);
      EXPECT_LT(fa, prev_a) << "r2/r1 = " << rr[1] / rr[0] << " h/R = " << h / kR;
      EXPECT_LT(fc, prev_c);
      EXPECT_GT(fa, fc);
      EXPECT_GT(fc, 0.0);
      prev_a = fa;
      prev_c = fc;
    }
  }
}

// Eq. 2.35 as printed has -(1/21) ln(h/R*); the series form is probably -(1/21)(h/R*) ln(h/R*)
// (see cakeflow/laws/lubrication.hpp). This bounds what the choice changes: < 0.06 % at the
// cut-off and < 1 % of A between the cut-off and the range for a sphere and a wall (1.8 % for
// equal spheres). The test fails if the kernel stops following the printed form or if the bounds
// quoted in the kernel's header are wrong.
TEST(Lubrication, PrintedEq235CloseToSeriesForm)
{
  auto series = [](double h, double rs) {
    const double x = h / rs;
    return 1.0 / x - 0.2 * std::log(x) - x * std::log(x) / 21.0 + 0.24 * x + 1.048;
  };
  for (double ratio : {1.0, 2.0}) {  // R_j / R*: wall 1, equal spheres 2
    const double rs = kR / ratio;
    double worst = 0.0;
    for (int k = 0; k <= 1000; ++k) {
      const double h = 0.001 * kR * std::pow(1000.0, k / 1000.0);
      const double a = lub::amplification_factor(h, rs);
      expect_rel(a, a_printed(h, rs), 1e-14);
      worst = std::max(worst, std::fabs(a - series(h, rs)) / a);
    }
    const double h_c = 0.001 * kR;
    EXPECT_LT(std::fabs(lub::amplification_factor(h_c, rs) - series(h_c, rs)) /
                  lub::amplification_factor(h_c, rs),
              6e-4);
    EXPECT_LT(worst, ratio == 1.0 ? 0.0095 : 0.018);
    EXPECT_GT(worst, ratio == 1.0 ? 0.009 : 0.017);  // the bound is tight, not vacuous
  }
}

// ---- Stokes number and restitution (sec. 3.2) -------------------------------------------------

// Eq. 3.1, St = m V / (6 pi eta R^2), equals rho_p d V / (9 eta) for a sphere. Tolerance 1e-13
// relative (rounding). 250 um zirconia at 0.1 m/s in ethanol: St = 14.03.
TEST(Restitution, StokesNumberEq31)
{
  const double d = 2.0 * kR, v = 0.1;
  const double st = lub::stokes_number(kRho, d, v, kMu);
  expect_rel(st, kRho * d * v / (9.0 * kMu), 1e-13);
  expect_rel(st, sphere_mass(kR, kRho) * v / (6.0 * kPi * kMu * kR * kR), 1e-13);
  EXPECT_NEAR(st, 14.0278, 1e-4);
  EXPECT_EQ(lub::stokes_number(kRho, d, -v, kMu), st);  // impact speed is a magnitude
}

// Eq. 3.7, e = 0.846 exp(-34.8 / St), at St = 10, 100, 1000. The literals are 0.846 exp(-34.8/St)
// evaluated independently (Python math.exp); tolerance 1e-14 relative (libm exp may differ by an
// ulp).
TEST(Restitution, Eq37Values)
{
  const double e_dry = lub::kStokesDryRestitution;
  EXPECT_EQ(e_dry, 0.846);
  expect_rel(lub::stokes_restitution(e_dry, 10.0), 0.026063069733707422, 1e-14);
  expect_rel(lub::stokes_restitution(e_dry, 100.0), 0.5973596492773692, 1e-14);
  expect_rel(lub::stokes_restitution(e_dry, 1000.0), 0.817065578929465, 1e-14);
  // Eq. 3.7 is Eq. 3.2 with (alpha, beta) = (e_dry, 34.8); Legendre's fit (0.91, 35) at St = 100.
  expect_rel(lub::legendre_restitution(lub::kLegendreAlpha, lub::kLegendreBeta, 100.0),
             0.91 * std::exp(-0.35), 1e-14);
  // Another dry value scales the curve.
  expect_rel(lub::stokes_restitution(0.5, 100.0), 0.5 * std::exp(-0.348), 1e-14);
}

// Limits: St -> 0 gives no rebound (exactly 0, also at St = 0 and for a non-positive St),
// St -> infinity gives the dry restitution. Exact comparisons: exp(-34.8/1e-3) underflows to 0 and
// exp(-0) = 1.
TEST(Restitution, Eq37Limits)
{
  const double e_dry = 0.846;
  EXPECT_EQ(lub::stokes_restitution(e_dry, 0.0), 0.0);
  EXPECT_EQ(lub::stokes_restitution(e_dry, -1.0), 0.0);
  EXPECT_EQ(lub::stokes_restitution(e_dry, 1e-3), 0.0);
  EXPECT_EQ(lub::stokes_restitution(e_dry, std::numeric_limits<double>::infinity()), e_dry);
  EXPECT_NEAR(lub::stokes_restitution(e_dry, 1e9), e_dry, 1e-7);
  // Increasing in St.
  double prev = 0.0;
  for (double st = 1.0; st < 1e5; st *= 1.5) {
    const double e = lub::stokes_restitution(e_dry, st);
    EXPECT_GT(e, prev);
    EXPECT_LT(e, e_dry);
    prev = e;
  }
}

// Against what sec. 3.2.5 reports of the data the fit was made to (seed line 1023): "no
// appreciable" restitution below St = 7 (Eq. 3.7 gives 0.006), up to 0.72 at St = 250 (0.736: 3 %
// tolerance, the data's scatter in Fig. 3.5 is much larger), and near 0.846 above St = 1000
// (0.817 at 1000). Catches a mistyped constant (e.g. beta = 3.48 gives 0.51 at St = 7).
TEST(Restitution, Eq37MatchesReportedData)
{
  EXPECT_LT(lub::stokes_restitution(0.846, 7.0), 0.01);
  EXPECT_NEAR(lub::stokes_restitution(0.846, 250.0), 0.72, 0.03);
  EXPECT_GT(lub::stokes_restitution(0.846, 1000.0), 0.80);
}

// ---- dynamics: a sphere approaching a wall under lubrication alone ------------------------------

namespace {

struct State {
  double h, v;  // gap, approach speed (dh/dt = -v)
};

// One classical RK4 step of dh/dt = -v, m dv/dt = -F(h, v) with F = sphere_wall(...).
State rk4_step(const State& s, double dt, double m, const cakeflow::LubricationParams& p)
{
  auto deriv = [&](const State& q) { return State{-q.v, -lub::sphere_wall(kR, q.h, q.v, p) / m}; };
  const State k1 = deriv(s);
  const State k2 = deriv({s.h + 0.5 * dt * k1.h, s.v + 0.5 * dt * k1.v});
  const State k3 = deriv({s.h + 0.5 * dt * k2.h, s.v + 0.5 * dt * k2.v});
  const State k4 = deriv({s.h + dt * k3.h, s.v + dt * k3.v});
  return {s.h + dt / 6.0 * (k1.h + 2.0 * k2.h + 2.0 * k3.h + k4.h),
          s.v + dt / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v)};
}

// Time step: 1e-3 of the local viscous relaxation time m / c(h) and of the time to travel the
// local length scale max(|h|, h_c) (the law changes on that scale; h_c keeps the step finite at
// contact).
double time_step(const State& s, double m, const cakeflow::LubricationParams& p)
{
  const double h_c = p.cutoff * kR;
  const double c = lub::sphere_wall(kR, std::max(s.h, h_c), 1.0, p);  // c(h) at v_n = 1
  const double t_visc = m / c;
  const double t_move = std::max(std::fabs(s.h), h_c) / std::max(std::fabs(s.v), 1e-300);
  return 1e-3 * std::min(t_visc, t_move);
}

}  // namespace

// Classical Reynolds force F = 6 pi mu R^2 v / h: m (v0 - v) = 6 pi mu R^2 ln(h0 / h) at every
// step, and the sphere stops at h0 exp(-St) with St = m v0 / (6 pi mu R^2), Eq. 3.1 itself (a
// smooth sphere never touches; it reaches the cut-off 0.001 R from h0 = R only for St > ln 1000 =
// 6.9, the St below which sec. 3.2.5 sees no rebound). Tolerance 1e-6 relative to m v0 (RK4 at
// 1e-3 of the relaxation time has a global error ~1e-12; 1e-6 leaves margin while any error in
// sign or magnitude -- a factor R vs R*, a missing 6 or pi -- shifts it by O(1)).
TEST(LubricationDynamics, ClassicalApproachDecaysLogarithmically)
{
  const auto p = params(false);
  const double m = sphere_mass(kR, kRho);
  const double c0 = 6.0 * kPi * kMu * kR * kR;
  const double st = 2.0;
  const double v0 = st * c0 / m;  // 1.4 cm/s
  ASSERT_NEAR(lub::stokes_number(kRho, 2.0 * kR, v0, kMu), st, 1e-12);
  const double h0 = 0.5 * kR;
  const double h_stop = h0 * std::exp(-st);
  State s{h0, v0};
  double worst = 0.0, t = 0.0;
  const double t_end = h0 / v0 + 40.0 * m * h_stop / c0;  // transit + 40 final relaxation times
  long steps = 0;
  while (t < t_end) {
    const double dt = time_step(s, m, p);
    s = rk4_step(s, dt, m, p);
    t += dt;
    ++steps;
    worst = std::max(worst, std::fabs(m * (v0 - s.v) - c0 * std::log(h0 / s.h)) / (m * v0));
  }
  EXPECT_LT(worst, 1e-6) << steps << " steps";
  EXPECT_NEAR(s.h / h_stop, 1.0, 1e-6);
  EXPECT_LT(s.v, 1e-6 * v0);
  EXPECT_GT(s.v, 0.0);  // it never turns back: the force only resists
}

// Same with the amplification (Eq. 2.35): m (v0 - v) = 6 pi mu R [I(h0) - I(h)], I the
// antiderivative of A written out above. The sphere (St = 4, h0 = R) stops well above the cut-off.
// Tolerance 1e-6 relative to m v0, as above.
TEST(LubricationDynamics, AmplifiedApproachMatchesIntegralOfEq235)
{
  const auto p = params(true);
  const double m = sphere_mass(kR, kRho);
  const double c1 = 6.0 * kPi * kMu * kR;
  const double v0 = 4.0 * c1 * kR / m;  // St = 4
  const double h0 = kR;
  State s{h0, v0};
  double worst = 0.0, t = 0.0;
  const double t_end = 0.2;  // s; ~100 relaxation times at the final gap
  long steps = 0;
  while (t < t_end) {
    const double dt = time_step(s, m, p);
    s = rk4_step(s, dt, m, p);
    t += dt;
    ++steps;
    const double rhs = c1 * (a_printed_integral(h0, kR) - a_printed_integral(s.h, kR));
    worst = std::max(worst, std::fabs(m * (v0 - s.v) - rhs) / (m * v0));
  }
  EXPECT_LT(worst, 1e-6) << steps << " steps";
  EXPECT_LT(s.v, 1e-6 * v0);
  EXPECT_GT(s.h, 0.001 * kR);  // stopped above the cut-off
  // The stopping gap solves m v0 = 6 pi mu R [I(h0) - I(h_stop)].
  const double rhs = c1 * (a_printed_integral(h0, kR) - a_printed_integral(s.h, kR));
  EXPECT_NEAR(rhs / (m * v0), 1.0, 1e-6);
}

// Through the whole law: a faster sphere (St = 40) crosses the cut-off into the roughness overlap
// and leaves the force at overlap 0.01 R with
//   m (v0 - v_exit) = 6 pi mu R [I(h0) - I(h_c) + A(h_c) (h_c + h_r)],
// the frozen resistance acting over the gap h_c + h_r (no contact force here: lubrication only).
// The last step is cut by bisection to end on h = -h_r, where the force drops to zero.
// Tolerance 1e-6 relative to v0: RK4 at 1e-3 of the relaxation time gives ~1e-10 here (measured
// 4e-10; 5e-8 at 10x the step); the kink of c(h) at h_c (continuous value, discontinuous slope)
// costs one lower-order step, far below it. Without the event location a stage past -h_r costs
// ~1e-5, which this tolerance catches.
TEST(LubricationDynamics, CrossesCutoffAndRoughnessLikeTheClosedForm)
{
  const auto p = params(true);
  const double m = sphere_mass(kR, kRho);
  const double c1 = 6.0 * kPi * kMu * kR;
  const double v0 = 40.0 * c1 * kR / m;  // St = 40, ~0.28 m/s
  const double h0 = kR, h_c = 0.001 * kR, h_r = 0.01 * kR;
  State s{h0, v0};
  long steps = 0;
  while (s.h > -h_r) {
    double dt = time_step(s, m, p);
    State next = rk4_step(s, dt, m, p);
    if (next.h < -h_r) {
      // Land on -h_r: bisect the step length, integrating the held branch (the frozen resistance
      // continued past -h_r) so that no RK4 stage sees the jump to zero -- an event location.
      auto held = p;
      held.roughness = 1.0;
      double lo = 0.0, hi = dt;
      for (int it = 0; it < 200 && hi - lo > 1e-18 * dt; ++it) {
        const double mid = 0.5 * (lo + hi);
        (rk4_step(s, mid, m, held).h < -h_r ? hi : lo) = mid;
      }
      next = rk4_step(s, lo, m, held);
      s = next;
      ++steps;
      break;
    }
    s = next;
    ++steps;
    ASSERT_GT(s.v, 0.0) << "stopped before the overlap at h/R = " << s.h / kR;
    ASSERT_LT(steps, 50000000L);
  }
  EXPECT_NEAR(s.h / h_r, -1.0, 1e-9);
  const double loss = c1 * (a_printed_integral(h0, kR) - a_printed_integral(h_c, kR) +
                            a_printed(h_c, kR) * (h_c + h_r));
  const double v_exit = v0 - loss / m;
  ASSERT_GT(v_exit, 0.1 * v0);
  EXPECT_NEAR(s.v / v0, v_exit / v0, 1e-6) << steps << " steps";
  // Beyond the roughness overlap no lubrication acts: the speed is kept.
  EXPECT_EQ(lub::sphere_wall(kR, s.h - 1e-3 * h_r, s.v, p), 0.0);
}
