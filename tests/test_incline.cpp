// tests/test_incline.cpp -- friction and rolling resistance of a single sphere on a wall
// (Eqs. 2.45-2.52): rolling vs slipping down an incline, and the constant-torque rolling
// resistance on a horizontal wall.
//
// The incline is the bottom wall z = 0 with gravity tilted by theta: g (sin th, 0, -cos th).
// Rolling without slipping needs a friction force 2/7 m g sin th (+ mu_r m g cos th), so it rolls
// while tan th < 3.5 mu_s (for mu_r << mu_s) with a = 5/7 g (sin th - mu_r cos th), and slips
// beyond with a = g (sin th - mu_s cos th).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace cakeflow;

namespace {

constexpr double kRadius = 125e-6;
constexpr double kDensity = 2500.0;
constexpr double kYoungs = 1e8;
constexpr double kPoisson = 0.3;
constexpr double kG = 9.81;
constexpr double kDt = 5e-7;  // ~ 1/100 of the tangential contact period (~6e-5 s)

// Single sphere resting on the bottom wall at the static overlap of normal load m g cos(theta).
struct Sphere {
  DemSystem dem;
  double mass = 0.0;
};

void make_sphere_on_wall(Sphere& s, double theta, double e_n, double mu_s, double mu_r, double vx0,
                         double wy0)
{
  DemSystem& dem = s.dem;
  cftest::set_box(dem, 2e-3, 2e-3, 2e-3, 1, 1, 0);  // periodic in x and y: it can roll freely
  cftest::add_wall(dem, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1);
  cftest::single_material_table(dem, kYoungs, kPoisson, cftest::interaction(e_n, mu_s, mu_r));
  dem.dt = kDt;
  dem.gravity[0] = kG * std::sin(theta);
  dem.gravity[1] = 0.0;
  dem.gravity[2] = -kG * std::cos(theta);
  s.mass = cftest::sphere_mass(kRadius, kDensity);
  // Hertz static overlap (Eq. 2.39 with R* = R): m g cos = 4/3 E* sqrt(R) d^(3/2).
  const double es = cftest::e_star_same(kYoungs, kPoisson);
  const double d0 =
      std::pow(3.0 * s.mass * kG * std::cos(theta) / (4.0 * es * std::sqrt(kRadius)), 2.0 / 3.0);
  dem.particles.add(0, 0, 1e-3, 1e-3, kRadius - d0, kRadius, kDensity);
  dem.particles.vx[0] = vx0;
  dem.particles.wy[0] = wy0;
  dem.finalize();
}

struct Trace {
  std::vector<double> t, vx, slip, wy, gap;
};

Trace run(Sphere& s, double t_end)
{
  Trace tr;
  const long n = static_cast<long>(std::lround(t_end / kDt));
  for (long k = 0; k < n; ++k) {
    s.dem.step();
    s.dem.sync_host();  // the host copies (an offload run keeps the state on the device)
    const ParticleSoA& p = s.dem.particles;
    tr.t.push_back(s.dem.time());
    tr.vx.push_back(p.vx[0]);
    tr.wy.push_back(p.wy[0]);
    tr.slip.push_back(p.vx[0] - kRadius * p.wy[0]);  // contact-point velocity along x
    tr.gap.push_back(p.z[0] - kRadius);
  }
  return tr;
}

// Least-squares slope of y over t0 <= t <= t1.
cftest::LineFit fit_window(const std::vector<double>& t, const std::vector<double>& y, double t0,
                           double t1)
{
  std::vector<double> xs, ys;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t0 && t[k] <= t1) {
      xs.push_back(t[k]);
      ys.push_back(y[k]);
    }
  return cftest::fit_line(xs, ys);
}

using Incline = cftest::SingleThreadTest;

struct InclineCase {
  double tan_theta, mu_s, mu_r;
};

}  // namespace

// (c) Below tan th = 3.5 mu_s the sphere rolls: a = 5/7 g (sin - mu_r cos), no slip at the contact.
TEST_F(Incline, RollsWithoutSlippingBelowCriticalAngle)
{
  for (const InclineCase ic : {InclineCase{0.5, 0.3, 0.0}, InclineCase{0.5, 0.3, 0.002},
                               InclineCase{0.5, 0.3, 0.05}, InclineCase{0.25, 0.3, 0.002}}) {
    const double th = std::atan(ic.tan_theta);
    Sphere s;
    make_sphere_on_wall(s, th, 0.5, ic.mu_s, ic.mu_r, 0.0, 0.0);
    const Trace tr = run(s, 10e-3);
    const cftest::LineFit f = fit_window(tr.t, tr.vx, 2e-3, 10e-3);
    const double a_pred = 5.0 / 7.0 * kG * (std::sin(th) - ic.mu_r * std::cos(th));
    double max_slip = 0.0, max_gap = -1.0;
    for (std::size_t k = 0; k < tr.t.size(); ++k)
      if (tr.t[k] >= 2e-3) {
        max_slip = std::max(max_slip, std::fabs(tr.slip[k]) / std::fabs(tr.vx[k]));
        max_gap = std::max(max_gap, tr.gap[k]);
      }
    std::printf(
        "tan th %.2f mu_s %.2f mu_r %.3f: a = %.5f m/s^2, predicted 5/7 g (sin - mu_r cos) "
        "= %.5f, ratio %.5f; max |v - R w|/v = %.2e\n",
        ic.tan_theta, ic.mu_s, ic.mu_r, f.slope, a_pred, f.slope / a_pred, max_slip);
    char key[64];
    std::snprintf(key, sizeof key, "rolling_ratio_tan%.2f_mur%.3f", ic.tan_theta, ic.mu_r);
    RecordProperty(key, std::to_string(f.slope / a_pred));
    // The fit over 2-10 ms averages the residual tangential oscillation; 1 % is the requirement.
    EXPECT_NEAR(f.slope / a_pred, 1.0, 1e-2) << "tan th " << ic.tan_theta << " mu_r " << ic.mu_r;
    // Rolling: the Mindlin spring holds the contact, it only stretches as the load is constant;
    // the contact point creeps by less than 1e-3 of the sphere's speed.
    EXPECT_LT(max_slip, 1e-3) << "tan th " << ic.tan_theta << " mu_r " << ic.mu_r;
    // The sphere stays on the wall (the overlap never opens).
    EXPECT_LT(max_gap, 0.0);
  }
}

// (c) Above tan th = 3.5 mu_s it slips: a = g (sin - mu_s cos), and the contact point slides with
// d(v - R w)/dt = g (sin - mu_s cos) - 5/2 g cos (mu_s - mu_r).
TEST_F(Incline, SlipsAboveCriticalAngle)
{
  for (const InclineCase ic :
       {InclineCase{1.5, 0.3, 0.0}, InclineCase{1.5, 0.3, 0.002}, InclineCase{2.0, 0.3, 0.002}}) {
    const double th = std::atan(ic.tan_theta);
    Sphere s;
    make_sphere_on_wall(s, th, 0.5, ic.mu_s, ic.mu_r, 0.0, 0.0);
    const Trace tr = run(s, 10e-3);
    const cftest::LineFit f = fit_window(tr.t, tr.vx, 2e-3, 10e-3);
    const cftest::LineFit fs = fit_window(tr.t, tr.slip, 2e-3, 10e-3);
    const double a_pred = kG * (std::sin(th) - ic.mu_s * std::cos(th));
    const double slip_pred = a_pred - 2.5 * kG * std::cos(th) * (ic.mu_s - ic.mu_r);
    std::printf(
        "tan th %.2f mu_s %.2f mu_r %.3f: a = %.5f m/s^2, predicted g (sin - mu_s cos) = "
        "%.5f, ratio %.5f; slip rate %.5f vs %.5f\n",
        ic.tan_theta, ic.mu_s, ic.mu_r, f.slope, a_pred, f.slope / a_pred, fs.slope, slip_pred);
    char key[64];
    std::snprintf(key, sizeof key, "slipping_ratio_tan%.2f_mur%.3f", ic.tan_theta, ic.mu_r);
    RecordProperty(key, std::to_string(f.slope / a_pred));
    // Sliding sits on the Coulomb limit mu_s f_el with f_el = m g cos on average: 1 % required.
    EXPECT_NEAR(f.slope / a_pred, 1.0, 1e-2) << "tan th " << ic.tan_theta << " mu_r " << ic.mu_r;
    // Spin-up from the friction torque minus the rolling torque: the slip grows at the predicted
    // rate (same force balance, same 1 %).
    EXPECT_NEAR(fs.slope / slip_pred, 1.0, 1e-2) << "tan th " << ic.tan_theta;
    EXPECT_GT(tr.slip.back(), 0.0);
  }
}

// (d) Rolling on a horizontal wall, v = 0.05 m/s with w = v / R: the constant rolling torque
// mu_r R m g decelerates it at a = -5/7 mu_r g until it stops.
TEST_F(Incline, RollingResistanceDeceleratesAtConstantRate)
{
  const double v0 = 0.05, mu_r = 0.05;
  Sphere s;
  make_sphere_on_wall(s, 0.0, 0.5, 0.3, mu_r, v0, v0 / kRadius);
  const double a_pred = -5.0 / 7.0 * mu_r * kG;
  const double t_stop_pred = v0 / -a_pred;  // 0.143 s
  const Trace tr = run(s, 1.1 * t_stop_pred);
  // The rolling phase ends when the spin first reverses.
  double t_stop = -1.0;
  for (std::size_t k = 1; k < tr.t.size(); ++k)
    if (tr.wy[k] <= 0.0 && tr.wy[k - 1] > 0.0) {
      t_stop = tr.t[k - 1] + (tr.t[k] - tr.t[k - 1]) * tr.wy[k - 1] / (tr.wy[k - 1] - tr.wy[k]);
      break;
    }
  ASSERT_GT(t_stop, 0.0) << "the sphere did not stop";
  const cftest::LineFit f = fit_window(tr.t, tr.vx, 2e-3, 0.9 * t_stop);
  double max_slip = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (tr.t[k] >= 2e-3 && tr.t[k] <= 0.9 * t_stop)
      max_slip = std::max(max_slip, std::fabs(tr.slip[k]) / std::fabs(tr.vx[k]));
  // After the stop: the residual speed (the constant torque flips sign with w each step).
  double v_after = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    if (tr.t[k] > t_stop + 2e-3) v_after = std::max(v_after, std::fabs(tr.vx[k]));
  std::printf(
      "rolling resistance mu_r %.3f: a = %.5f m/s^2, predicted -5/7 mu_r g = %.5f, ratio "
      "%.5f; stop at %.5f s (predicted %.5f s); max |v - R w|/v = %.2e; |v| after stop "
      "<= %.2e m/s\n",
      mu_r, f.slope, a_pred, f.slope / a_pred, t_stop, t_stop_pred, max_slip, v_after);
  RecordProperty("rolling_resistance_ratio", std::to_string(f.slope / a_pred));
  // The constant-torque model gives a constant deceleration: 1 % required.
  EXPECT_NEAR(f.slope / a_pred, 1.0, 1e-2);
  // Stopping time v0 / |a|, same 1 %.
  EXPECT_NEAR(t_stop / t_stop_pred, 1.0, 1e-2);
  // It rolls (does not skid) while it slows down.
  EXPECT_LT(max_slip, 1e-3);
  // Once stopped it stays (nearly) at rest: far below 1 % of the initial speed.
  EXPECT_LT(v_after, 1e-2 * v0);
}
