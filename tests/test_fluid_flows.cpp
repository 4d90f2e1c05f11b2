// Verification flows of the fluid solver (issue 3, acceptance (c), (d), (e)): plane Poiseuille flow
// between z walls, the decay of a 2-D Taylor-Green vortex, and uniform flow through a uniform
// porous medium against the Ergun pressure drop of Eq. 4.1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fluid.hpp"
#include "cakeflow/laws/drag.hpp"

using namespace cakeflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

FluidGrid grid(int nx, int ny, int nz, double h, ZBoundary bottom, ZBoundary top)
{
  FluidGrid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  for (double& x : g.h) x = h;
  g.bottom = bottom;
  g.top = top;
  return g;
}

// Mean pressure of the cell layer k.
double layer_pressure(const FluidSolver& fs, int k)
{
  double s = 0.0;
  for (int j = 0; j < fs.grid.ny; ++j)
    for (int i = 0; i < fs.grid.nx; ++i) s += fs.p[fs.grid.cell(i, j, k)];
  return s / (fs.grid.nx * fs.grid.ny);
}

}  // namespace

// (c) Body-force-driven plane Poiseuille flow between no-slip walls at z = 0 and z = H, 16 cells
// across: u(z) = g z (H - z) / (2 nu). Tolerance 1 % of the centre-line speed (the acceptance
// bound); the second-order MAC discretisation errs by O((h/H)^2) ~ 0.4 % near the walls. Run at
// eps = 1 and at a uniform eps = 0.6, where Model A's eps factors cancel and the profile is the same.
TEST(FluidFlows, PlanePoiseuilleMatchesTheParabola)
{
  for (double e : {1.0, 0.6}) {
    const int nz = 16;
    const double H = 1.6e-3, h = H / nz;
    FluidProps pr;
    pr.rho = 1000.0;
    pr.mu = 1e-3;
    pr.g[0] = 0.05;  // m/s^2 along x
    CgOptions o;
    FluidSolver fs(grid(4, 4, nz, h, ZBoundary::Wall, ZBoundary::Wall), pr, o);
    std::fill(fs.eps.begin(), fs.eps.end(), e);
    fs.eps_old = fs.eps;
    const double nu = pr.mu / pr.rho;
    const double dt = 0.5 * fs.stable_dt();
    // Ten viscous e-folding times of the slowest mode, H^2 / (pi^2 nu).
    const double t_end = 10.0 * H * H / (kPi * kPi * nu);
    for (double t = 0.0; t < t_end; t += dt) fs.step(dt);
    const double umax = pr.g[0] * H * H / (8.0 * nu);
    double worst = 0.0;
    for (int k = 0; k < nz; ++k) {
      const double z = (k + 0.5) * h;
      const double exact = pr.g[0] * z * (H - z) / (2.0 * nu);
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
          worst = std::max(worst, std::fabs(fs.u[fs.grid.cell(i, j, k)] - exact) / umax);
    }
    std::printf("Poiseuille eps %.1f: largest error %.4f %% of the centre-line speed\n", e,
                100 * worst);
    EXPECT_LT(worst, 0.01) << "eps " << e;
    EXPECT_LT(fs.max_speed(), 1.02 * umax);
  }
}

// (d) 2-D Taylor-Green vortex, 32^2 cells (periodic box), Re = U L / nu = 10: the kinetic energy
// decays as exp(-4 nu k^2 t) (velocity at the rate 2 nu k^2). Tolerance 2 % on the measured rate
// (the acceptance bound); the discrete Laplacian of the 32-point mode is low by (k h)^2 / 12 = 0.3 %
// and explicit Euler at dt = 0.1 of the viscous limit adds about 0.1 %.
TEST(FluidFlows, TaylorGreenVortexDecaysAtTheViscousRate)
{
  const int n = 32;
  const double L = 1e-3, h = L / n, k = 2.0 * kPi / L, U = 0.01;
  FluidProps pr;
  pr.rho = 1000.0;
  pr.mu = 1e-3;
  const double nu = pr.mu / pr.rho;
  CgOptions o;
  FluidSolver fs(grid(n, n, 1, h, ZBoundary::Periodic, ZBoundary::Periodic), pr, o);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Index c = fs.grid.cell(i, j, 0);
      const double x = i * h, y = j * h, xc = (i + 0.5) * h, yc = (j + 0.5) * h;
      fs.u[c] = U * std::sin(k * x) * std::cos(k * yc);   // x-face at (i h, (j+1/2) h)
      fs.v[c] = -U * std::cos(k * xc) * std::sin(k * y);  // y-face at ((i+1/2) h, j h)
    }
  auto energy = [&] {
    double s = 0.0;
    for (Index c = 0; c < fs.grid.ncell(); ++c) s += fs.u[c] * fs.u[c] + fs.v[c] * fs.v[c];
    return s;
  };
  const double e0 = energy();
  const double dt = 0.1 * fs.stable_dt();
  const double t_end = 0.5 / (2.0 * nu * k * k);  // velocity down to exp(-0.5)
  double t = 0.0;
  while (t < t_end) {
    fs.step(dt);
    t += dt;
  }
  const double rate = -std::log(energy() / e0) / (4.0 * t);  // measured nu k^2
  std::printf("Taylor-Green: decay rate / (nu k^2) = %.5f\n", rate / (nu * k * k));
  EXPECT_NEAR(rate / (nu * k * k), 1.0, 0.02);
  EXPECT_LT(fs.continuity_norm(dt) * dt, 1e-9 * U / h);
}

// (e) Uniform flow through a uniform porous medium: eps = 0.403, 250 um spheres, ethanol
// (rho 789, mu 1.1e-3), superficial U = 1e-3 m/s from a top inlet to a bottom outlet (Table 4.1,
// consolidation), gravity on. Ergun drag with the coefficients of Eq. 4.1 (182, 1.92). The modified
// pressure gradient dp/dz - rho g_z must match Eq. 4.1, 17,498 Pa/m, within 0.5 % (the acceptance
// bound; in uniform flow the discrete balance is exact, so the error is the steady-state residual).
TEST(FluidFlows, UniformPorousMediumGivesTheErgunPressureDrop)
{
  const double eps = 0.403, d = 250e-6, U = 1e-3;
  FluidProps pr;
  pr.rho = 789.0;
  pr.mu = 1.1e-3;
  pr.g[2] = -9.81;
  pr.inlet_velocity = U;
  CgOptions o;
  const int nz = 16;
  const double h = 3.0 * d;
  FluidSolver fs(grid(4, 4, nz, h, ZBoundary::Outlet, ZBoundary::Inlet), pr, o);
  std::fill(fs.eps.begin(), fs.eps.end(), eps);
  fs.eps_old = fs.eps;
  const double dt = 1e-4;
  for (int it = 0; it < 200; ++it) {
    // Drag coefficient from the current interstitial slip of each cell (particles at rest).
    for (int kk = 0; kk < nz; ++kk)
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          const Index c = fs.grid.cell(i, j, kk);
          const double w = 0.5 * (fs.w[c] + fs.w[c + 16]);
          fs.beta[c] = (1.0 - eps) * drag::ergun(eps, d, pr.mu, pr.rho, std::fabs(w), 182.0, 1.92);
        }
    fs.step(dt);
  }
  const double ergun = 182.0 * pr.mu * (1 - eps) * (1 - eps) * U / (eps * eps * eps * d * d) +
                       1.92 * (1 - eps) * pr.rho * U * U / (eps * eps * eps * d);
  EXPECT_NEAR(ergun, 17498.0, 1.0);  // the value of Eq. 4.1
  const double dpdz = (layer_pressure(fs, nz - 2) - layer_pressure(fs, 1)) / ((nz - 3) * h);
  const double measured = dpdz - pr.rho * pr.g[2];
  std::printf("Ergun: dp/H = %.2f Pa/m, Eq. 4.1 %.2f Pa/m (%+.4f %%)\n", measured, ergun,
              100 * (measured / ergun - 1));
  EXPECT_NEAR(measured / ergun, 1.0, 0.005) << measured;
  // The superficial velocity inside the bed is the inlet's.
  EXPECT_NEAR(-eps * fs.w[fs.grid.cell(1, 1, nz / 2)], U, 1e-9);
}
