// tests/test_support.hpp -- shared helpers of the physics unit tests (collision, incline,
// adhesion, momentum): building a small DemSystem by hand, finding particles after the bin sort,
// least-squares fits, and an independent reference integrator of the normal contact law.
//
// The reference integrator deliberately does NOT call the engine's hertz_mindlin(): it re-derives
// the normal force from Eqs. 2.39 and 2.43 of the reference, so a test comparing the two checks the
// kernel, the mixing (Eqs. 2.40, 2.41, 2.44) and the velocity-Verlet time integration together.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <omp.h>

#include "dem.hpp"
#include "cakeflow/params.hpp"
#include "case.hpp"
#include "materials.hpp"

namespace cftest {

inline constexpr double kPi = 3.14159265358979323846;

// ---- material helpers (written out from the equations, not taken from the engine) ------------

// Eq. 2.40 for two bodies of the same material (a wall of the particle's material included).
inline double e_star_same(double youngs, double poisson)
{
  return 1.0 / (2.0 * (1.0 - poisson * poisson) / youngs);
}

inline double sphere_mass(double radius, double density)
{
  return density * 4.0 / 3.0 * kPi * radius * radius * radius;
}

// Eq. 2.70 with the exact Hertz coefficient: 2.868 (m*^2 / (R* E*^2 v))^(1/5).
inline double hertz_duration(double m_eff, double r_eff, double e_star, double v)
{
  return 2.868 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2);
}

// Fixture for tests of one or two spheres: they run on one thread (more threads only add
// overhead), and the thread count is restored afterwards.
class SingleThreadTest : public ::testing::Test {
 protected:
  void SetUp() override
  {
    saved_threads_ = omp_get_max_threads();
    omp_set_num_threads(1);
  }
  void TearDown() override { omp_set_num_threads(saved_threads_); }

 private:
  int saved_threads_ = 1;
};

// Scratch output folder of one test.
inline std::string out_dir(const std::string& name)
{
  const std::string d = std::string(CAKEFLOW_TEST_OUT) + "/" + name;
  std::filesystem::create_directories(d);
  return d;
}

// ---- hand-built DEM systems -----------------------------------------------------------------

// Box [0, L] per axis with the given periodic flags; no walls yet.
inline void set_box(cakeflow::DemSystem& dem, double lx, double ly, double lz, int px, int py,
                    int pz)
{
  const double len[3] = {lx, ly, lz};
  const int per[3] = {px, py, pz};
  for (int d = 0; d < 3; ++d) {
    dem.box.lo[d] = 0.0;
    dem.box.hi[d] = len[d];
    dem.box.len[d] = len[d];
    dem.box.periodic[d] = per[d];
  }
  dem.walls.n = 0;
}

// A plane wall through (ox, oy, oz) with inward unit normal (nx, ny, nz).
inline int add_wall(cakeflow::DemSystem& dem, double ox, double oy, double oz, double nx, double ny,
                    double nz, int material)
{
  const int w = dem.walls.n++;
  dem.walls.ox[w] = ox;
  dem.walls.oy[w] = oy;
  dem.walls.oz[w] = oz;
  dem.walls.nx[w] = nx;
  dem.walls.ny[w] = ny;
  dem.walls.nz[w] = nz;
  dem.walls.material[w] = material;
  return w;
}

// One particle species plus the wall (material index 1), all of one material and one interaction.
inline void single_material_table(cakeflow::DemSystem& dem, double youngs, double poisson,
                                  const cakeflow::InteractionSpec& s)
{
  dem.table = cakeflow::ContactTable{};
  dem.table.n_mat = 2;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      dem.table.at(a, b) = cakeflow::mix_pair(youngs, poisson, youngs, poisson, s);
}

inline cakeflow::InteractionSpec interaction(double e_n, double mu_s, double mu_r,
                                             double w_adh = 0.0)
{
  cakeflow::InteractionSpec s;
  s.restitution = e_n;
  s.sliding_friction = mu_s;
  s.rolling_friction = mu_r;
  s.work_of_adhesion = w_adh;
  return s;
}

// Index of the particle with persistent id `pid` (the bin sort reorders the arrays).
inline cakeflow::Index find_id(const cakeflow::ParticleSoA& p, cakeflow::Id pid)
{
  for (cakeflow::Index k = 0; k < p.size(); ++k)
    if (p.id[static_cast<std::size_t>(k)] == pid) return k;
  ADD_FAILURE() << "particle id " << pid << " not found";
  return 0;
}

// ---- least squares ----------------------------------------------------------------------------

struct LineFit {
  double slope = 0.0;
  double intercept = 0.0;
  double rms_residual = 0.0;
};

inline LineFit fit_line(const std::vector<double>& x, const std::vector<double>& y)
{
  LineFit f;
  const std::size_t n = x.size();
  if (n < 2) return f;
  // Centred sums (well conditioned even when x starts far from zero).
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = y[i] - (f.intercept + f.slope * x[i]);
    ss += r * r;
  }
  f.rms_residual = std::sqrt(ss / static_cast<double>(n));
  return f;
}

// ---- independent reference: the normal impact ODE ---------------------------------------------
//
//   m* d'' = -( 4/3 E* sqrt(R*) d^(3/2) + gamma(d) d' ),   d(0) = 0, d'(0) = v0,
//   gamma(d) = -2 ln(e) sqrt(5 E* m* / (3 (ln(e)^2 + pi^2))) (R* d)^(1/4)       (Eq. 2.43)
//
// d is the overlap, d' the approach speed. The force is NOT clamped at zero while d > 0 (the
// engine's documented convention). Classical RK4 with a fixed step of t_c / steps_per_tc; the
// exit through d = 0 is located by linear interpolation inside the last step.
struct ImpactSolution {
  double rebound_velocity = 0.0;  // |d'| when d returns to zero
  double duration = 0.0;          // time with d > 0
  double max_overlap = 0.0;
};

inline ImpactSolution reference_impact(double m_eff, double r_eff, double e_star, double e_n,
                                       double v0, double steps_per_tc = 1e5)
{
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r_eff);
  const double le = std::log(e_n);
  const double g0 = -2.0 * le * std::sqrt(5.0 * e_star * m_eff / (3.0 * (le * le + kPi * kPi))) *
                    std::pow(r_eff, 0.25);
  auto accel = [&](double d, double u) {
    if (d <= 0.0) return 0.0;  // out of contact (only reached inside an RK stage at the exit)
    return -(k * d * std::sqrt(d) + g0 * std::pow(d, 0.25) * u) / m_eff;
  };
  const double h = hertz_duration(m_eff, r_eff, e_star, v0) / steps_per_tc;
  double d = 0.0, u = v0, t = 0.0;
  ImpactSolution s;
  for (long it = 0; it < static_cast<long>(20 * steps_per_tc); ++it) {
    const double k1d = u, k1u = accel(d, u);
    const double k2d = u + 0.5 * h * k1u, k2u = accel(d + 0.5 * h * k1d, u + 0.5 * h * k1u);
    const double k3d = u + 0.5 * h * k2u, k3u = accel(d + 0.5 * h * k2d, u + 0.5 * h * k2u);
    const double k4d = u + h * k3u, k4u = accel(d + h * k3d, u + h * k3u);
    const double dn = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double un = u + h / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (dn <= 0.0 && it > 0) {
      const double f = d / (d - dn);  // fraction of the step at which d crosses zero
      s.duration = t + f * h;
      s.rebound_velocity = -(u + f * (un - u));
      return s;
    }
    d = dn;
    u = un;
    t += h;
    s.max_overlap = std::max(s.max_overlap, d);
  }
  ADD_FAILURE() << "reference impact did not end";
  return s;
}

}  // namespace cftest
