// The self-induced velocity correction of the sampled liquid (issue 21, point 4 (a); docs/physics.md
// "Self-induced velocity"): the coefficients kSelfInduced* measured in this fluid solver (a fixed
// point force spread by the 29-point trilinear deposition, sampled back by its adjoint), the far
// field of the same force against the periodic Stokeslet (the independent analytic reference), the
// correction's closed form for one particle, its dilute weight (none in a bed), and the momentum
// the fluid and the particles exchange with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <complex>
#include <memory>
#include <random>
#include <vector>

#include "cakeflow/coupling_kernels.hpp"
#include "cakeflow/parallel.hpp"
#include "cakeflow/laws/sphere.hpp"
#include "coupling.hpp"
#include "dem.hpp"
#include "fluid.hpp"

using namespace cakeflow;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kN = 16;           // cells per axis of the periodic box
constexpr double kH = 1e-3;      // cell size [m]
constexpr double kMu = 1.0;      // viscosity [Pa s]
constexpr double kForce = 1e-9;  // point force [N]: Re of the disturbance ~ 1e-6 (Stokes flow)
constexpr double kRadius = 0.3e-3;

// Periodic velocity of a point force F e_z regularised by a Gaussian of width s (Fourier series,
// the k = 0 mode removed: the mean force is balanced by a uniform body force), at offset (x, y, z)
// from the force: u_z = (1/L^3) sum_k (1 - k_z^2/k^2) F exp(-k^2 s^2 / 2) e^{ik.x} / (mu k^2).
double periodic_stokeslet_uz(double x, double y, double z, double s)
{
  const double L = kN * kH, dk = 2.0 * kPi / L;
  const int m = static_cast<int>(std::ceil(7.0 / (s * dk)));  // exp(-k^2 s^2/2) < 1e-10 beyond
  double sum = 0.0;
  for (int a = -m; a <= m; ++a)
    for (int b = -m; b <= m; ++b)
      for (int c = -m; c <= m; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double kx = a * dk, ky = b * dk, kz = c * dk, k2 = kx * kx + ky * ky + kz * kz;
        sum += (1.0 - kz * kz / k2) * std::exp(-0.5 * k2 * s * s) *
               std::cos(kx * x + ky * y + kz * z) / k2;
      }
  return kForce * sum / (kMu * L * L * L);
}

// The exact steady Stokes solution of this MAC discretisation for a cell-centred force density
// f (along z, periodic, mean removed), by discrete Fourier series: the density goes to each z face
// as the mean of its two cells, the momentum balance mu lap_h w = -f_face + (G p)_face with the
// 7-point Laplacian's symbol lam = sum_d (2 - 2 cos k_d h) / h^2, the MAC projection, and the cell
// value the mean of its two faces. Returns w at the cell centres `targets`.
std::vector<double> mac_stokes_w(const FluidGrid& g, const std::vector<double>& f,
                                 const std::vector<Index>& targets)
{
  using C = std::complex<double>;
  std::vector<Index> src;
  for (Index c = 0; c < g.ncell(); ++c)
    if (f[c] != 0.0) src.push_back(c);
  std::vector<double> out(targets.size(), 0.0);
  const double tw = 2.0 * kPi / kN;
  for (int a = 0; a < kN; ++a)
    for (int b = 0; b < kN; ++b)
      for (int c = 0; c < kN; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double kx = tw * a, ky = tw * b, kz = tw * c;
        C fh = 0.0;
        for (Index q : src) {
          const int i = int(q % kN), j = int((q / kN) % kN), k = int(q / (kN * kN));
          fh += f[q] * std::exp(C(0.0, -(kx * i + ky * j + kz * k)));
        }
        const double lam = (6.0 - 2.0 * (std::cos(kx) + std::cos(ky) + std::cos(kz))) / (kH * kH);
        const C face = fh * (1.0 + std::exp(C(0.0, -kz))) * 0.5;  // face k: (f_k + f_k-1) / 2
        const C gz = (1.0 - std::exp(C(0.0, -kz))) / kH;          // face gradient
        const C dz = (std::exp(C(0.0, kz)) - 1.0) / kH;           // cell divergence
        const C p = -dz * face / lam;                             // D G = -lam
        const C wf = (face - gz * p) / (kMu * lam);
        const C wc = wf * (1.0 + std::exp(C(0.0, kz))) * 0.5;  // cell: (w_k + w_k+1) / 2
        for (std::size_t t = 0; t < targets.size(); ++t) {
          const Index q = targets[t];
          const int i = int(q % kN), j = int((q / kN) % kN), k = int(q / (kN * kN));
          out[t] += std::real(wc * std::exp(C(0.0, kx * i + ky * j + kz * k)));
        }
      }
  for (double& v : out) v /= double(kN) * kN * kN;
  return out;
}

// One sphere held at (x, y, z) in a fully periodic box of kN^3 cells, its 29-point deposition
// carrying the force F e_z (and -F / V_box everywhere: no net force), the fluid run to its steady
// Stokes flow unless `solve` is false (then only exact() and exact_sampled() have a flow to give);
// returns the fluid and the sphere (for sampling).
struct PointForce {
  // the deposition and the fluid kernels called here directly run on the host (as in
  // Coupling::deposit); first member, so it outlives every use
  cakeflow::device::HostScope host;
  DemSystem dem;
  FluidGrid g;
  std::unique_ptr<FluidSolver> fluid;
  int axis;
  PointForce(double x, double y, double z, bool solve = true, int force_axis = 2,
             double stream = 0.0, int nz = kN)
      : axis(force_axis)
  {
    for (int a = 0; a < 3; ++a) {
      dem.box.lo[a] = 0.0;
      dem.box.len[a] = dem.box.hi[a] = (a < 2 ? kN : nz) * kH;
      dem.box.periodic[a] = true;
    }
    dem.particles.add(0, 0, x, y, z, kRadius, 2500.0);
    g.nx = g.ny = kN;
    g.nz = nz;
    for (double& h : g.h) h = kH;
    g.bottom = g.top = ZBoundary::Periodic;
    FluidProps pr;
    pr.rho = 1000.0;
    pr.mu = kMu;
    CgOptions co;
    co.tolerance = 1e-12;
    fluid = std::make_unique<FluidSolver>(g, pr, co);
    const Index nc = g.ncell();
    std::vector<double> solid(nc), mass(nc), md(nc);
    std::vector<Index> start(nc + 1, 0), order(1, 0);
    const int cell = static_cast<int>(g.cell(int(x / kH), int(y / kH), int(z / kH)));
    kernels::counting_sort(&cell, 1, nc, start.data(), order.data());
    kernels::deposit_volume(dem.particles.view(), g, {start.data(), order.data()}, true,
                            solid.data(), mass.data(), md.data());
    const double vp = sphere_volume(kRadius), vbox = nc * g.volume();
    std::vector<double>& f = axis == 0 ? fluid->fx : (axis == 1 ? fluid->fy : fluid->fz);
    for (Index c = 0; c < nc; ++c) f[c] = kForce * (solid[c] / (vp * g.volume()) - 1.0 / vbox);
    share.assign(nc, 0.0);
    for (Index c = 0; c < nc; ++c) share[c] = solid[c] / vp;  // the particle's weight per cell
    if (!solve) return;
    // steady state: the slowest mode decays as exp(-nu (2 pi / L)^2 t); 10 e-folds (5e-5)
    std::fill(fluid->w.begin(), fluid->w.end(), stream);  // a uniform stream along z
    const double dt =
        std::min(fluid->viscous_dt(), stream != 0.0 ? 0.3 * kH / std::fabs(stream) : 1.0);
    const double nu = kMu / pr.rho;
    const double t_end = 10.0 / (nu * std::pow(2.0 * kPi / (kN * kH), 2));
    for (double t = 0.0; t < t_end; t += dt) fluid->step(dt);
    cux.assign(nc, 0.0);
    cuy = cuz = gx = gy = gz = cux;
    kernels::cell_fields(fluid->view(), fluid->props, cux.data(), cuy.data(), cuz.data(), gx.data(),
                         gy.data(), gz.data());
  }
  std::vector<double> cux, cuy, cuz, gx, gy, gz, share;
  // The exact discrete solution (mac_stokes_w, force along z) at the cells `t`.
  std::vector<double> exact(const std::vector<Index>& t) const
  {
    std::vector<double> f(g.ncell());
    for (Index c = 0; c < g.ncell(); ++c) f[c] = kForce * share[c] / g.volume();
    return mac_stokes_w(g, f, t);
  }
  // Its 29-point sample at the sphere: the cells weighted as the deposition weights them.
  double exact_sampled() const
  {
    std::vector<Index> t;
    for (Index c = 0; c < g.ncell(); ++c)
      if (share[c] > 0.0) t.push_back(c);
    const std::vector<double> w = exact(t);
    double u = 0.0;
    for (std::size_t q = 0; q < t.size(); ++q) u += share[t[q]] * w[q];
    return u;
  }
  // The 29-point sample of the cell-centred velocity at the sphere (kernels::sample_fluid).
  double sampled_uz()
  {
    std::vector<double> dmean(g.ncell(), 0.0);
    std::vector<double> ux(1), uy(1), uz(1), e(1), dm(1), fx(1), fy(1), fz(1), b(1);
    ParticleFluidView pf{ux.data(), uy.data(), uz.data(), e.data(), dm.data(),
                         fx.data(), fy.data(), fz.data(), b.data()};
    kernels::sample_fluid(dem.particles.view(), g, true, cux.data(), cuy.data(), cuz.data(),
                          fluid->eps.data(), dmean.data(), gx.data(), gy.data(), gz.data(), pf);
    return axis == 0 ? ux[0] : (axis == 1 ? uy[0] : uz[0]);
  }
  // The cell-centred w at the cell (i, j, k): the mean of its two faces.
  double cell_u(int i, int j, int k) const
  {
    return (axis == 0 ? cux : (axis == 1 ? cuy : cuz))[g.cell(i, j, k)];
  }
};

// The unbounded Stokes self-induced velocity in units of F / (mu h): the periodic box takes
// Hasimoto's (1959) image term, 1.7601 phi^(1/3) = 2.8373 a / L of the Stokes velocity, i.e.
// 2.8373 F / (6 pi mu L), off it (the series above reproduces it at its origin to 1e-4).
double unbounded_U(double u_periodic)
{
  const double L = kN * kH;
  return (u_periodic + 2.8373 * kForce / (6.0 * kPi * kMu * L)) * kMu * kH / kForce;
}

// The model's U_z at the sphere of pf (kernels::correct_self_induced in the Stokes limit: a unit
// coefficient and a slip of 1e-12 m/s give alpha = U beta / (mu h)).
double model_U(PointForce& f)
{
  std::vector<double> ux(1, 0.0), uy(1, 0.0), uz(1, 1e-12), e(1, 1.0), dm(1), fx(1), fy(1), fz(1),
      b(1, 1e-6), d0(1), d1(1), d2(1);
  ParticleFluidView pf{ux.data(), uy.data(), uz.data(), e.data(), dm.data(),
                       fx.data(), fy.data(), fz.data(), b.data()};
  DragParams dp;
  dp.mu = kMu;
  kernels::correct_self_induced(f.dem.particles.view(), f.g, true, dp, pf, d0.data(), d1.data(),
                                d2.data());
  const double alpha = d2[0] / (1e-12 + d2[0]);
  return alpha * kMu * kH / b[0];
}

}  // namespace

// kSelfInduced* are this measurement: the sphere's own steady Stokes disturbance, sampled at its 29
// points, at five positions in its cell (centre, z face, x-y edge, corner, a generic one): 0.092 to
// 0.056 F / (mu h) unbounded, 1.7 x more at the centre than at the edge. The coefficients are the least-squares
// fit of U_z = a O_x O_y + b O_z + c to these five (docs/physics.md). The disturbance is the exact
// discrete solution of the solver's MAC Stokes problem (mac_stokes_w), which the solver reproduces:
// SolverIsTheExactDiscreteStokeslet at the centre, and here at the generic position (the one
// solver run), within 0.5 % (its tolerance there). Tolerance 3 % per position: the fit's residuals
// are <= 2 % (three coefficients, five positions), and a 3 % error in U is a 0.3 % error of the
// settling velocity where the correction is 10 %.
TEST(SelfInduced, StokesSelfInducedVelocityMatchesTheModel)
{
  const double pos[][3] = {
      {0.5, 0.5, 0.5}, {0.5, 0.5, 0.0}, {0.0, 0.0, 0.5}, {0.0, 0.0, 0.0}, {0.31, 0.77, 0.12}};
  for (const auto& q : pos) {
    const double c = kN / 2;
    const bool generic = &q == &pos[4];
    PointForce pf((c + q[0]) * kH, (c + q[1]) * kH, (c + q[2]) * kH, /*solve=*/generic);
    const double exact = pf.exact_sampled();
    const double U = unbounded_U(exact), M = model_U(pf);
    std::printf(
        "position (%.2f, %.2f, %.2f) h in its cell: U_self %.5f F/(mu h) (unbounded), "
        "model %.5f (%+.2f %%)\n",
        q[0], q[1], q[2], U, M, 100.0 * (M / U - 1.0));
    EXPECT_NEAR(M / U, 1.0, 0.03);
    if (!generic) continue;
    const double solved = pf.sampled_uz();
    std::printf("  solver %.6e, exact discrete %.6e m/s (%+.3f %%)\n", solved, exact,
                100.0 * (solved / exact - 1.0));
    EXPECT_NEAR(solved / exact, 1.0, 0.005);
  }
}

// The fluid solver and the sampling against the exact discrete solution of the same MAC Stokes
// problem (mac_stokes_w): the sphere's own sampled velocity and the far field 3-6 cells along and
// across the force. Tolerance 0.5 % of the free Stokeslet's speed there: the steady state is
// reached to 5e-5 and the CG tolerance is 1e-12, so what is left is the run's convergence.
TEST(SelfInduced, SolverIsTheExactDiscreteStokeslet)
{
  const int c = kN / 2;
  PointForce pf((c + 0.5) * kH, (c + 0.5) * kH, (c + 0.5) * kH);
  const double self = pf.sampled_uz(), self_exact = pf.exact_sampled();
  std::printf("sampled at the sphere: solver %.6e, exact discrete %.6e m/s (%+.3f %%)\n", self,
              self_exact, 100.0 * (self / self_exact - 1.0));
  EXPECT_NEAR(self / self_exact, 1.0, 0.005);
  for (int r : {3, 4, 6}) {
    const std::vector<Index> t = {pf.g.cell(c, c, c + r), pf.g.cell(c + r, c, c)};
    const std::vector<double> e = pf.exact(t);
    const double free = kForce / (8.0 * kPi * kMu * r * kH);
    const double along = pf.cell_u(c, c, c + r), across = pf.cell_u(c + r, c, c);
    std::printf("r = %d h: along %.5e (exact %.5e), across %.5e (exact %.5e)\n", r, along, e[0],
                across, e[1]);
    EXPECT_NEAR((along - e[0]) / free, 0.0, 0.005);
    EXPECT_NEAR((across - e[1]) / free, 0.0, 0.005);
  }
}

// The independent reference: the continuum periodic Stokeslet (Fourier series above, regularised
// by a Gaussian of 0.44 h, the centre's equivalent width, one convolution). Deviations in units of
// the free Stokeslet's speed F / (8 pi mu r) (the periodic field crosses zero across the force near
// 4.5 h, so ratios to it mean nothing there). Across the force the solver is within 3 % of it from
// 3 cells out; along the force the 7-point MAC discretisation (the exact discrete solution does the
// same: it is the discrete Green's function, not the solver) runs 31 % of the free speed above it
// at 3 h, falling as ~1/r^2 (8 % at 6 h). Asserted: across within 4 % at 3, 4, 6 h; along falling
// to less than 0.35 x from 3 to 6 h (1/r^2: 0.25) and below 10 % at 6 h.
TEST(SelfInduced, FarFieldApproachesThePeriodicStokeslet)
{
  const int c = kN / 2;
  PointForce pf((c + 0.5) * kH, (c + 0.5) * kH, (c + 0.5) * kH);
  const double s = 0.44 * kH;
  double err_along[7] = {0};
  for (int r : {3, 4, 6}) {
    const double along = pf.cell_u(c, c, c + r), across = pf.cell_u(c + r, c, c);
    const double ref_along = periodic_stokeslet_uz(0, 0, r * kH, s);
    const double ref_across = periodic_stokeslet_uz(r * kH, 0, 0, s);
    const double free = kForce / (8.0 * kPi * kMu * r * kH);
    err_along[r] = (along - ref_along) / free;
    const double err_across = (across - ref_across) / free;
    std::printf(
        "r = %d h: along %.5e (Stokeslet %.5e, %+.2f %% of the free speed), across %.5e "
        "(%.5e, %+.2f %%)\n",
        r, along, ref_along, 100.0 * err_along[r], across, ref_across, 100.0 * err_across);
    EXPECT_NEAR(err_across, 0.0, 0.04);
  }
  EXPECT_LT(std::fabs(err_along[6]), 0.35 * std::fabs(err_along[3]));
  EXPECT_LT(std::fabs(err_along[6]), 0.10);
}

namespace {

// A 3 mm x 3 mm x 6 mm box (x, y periodic) on a 4 x 4 x 8 grid of 0.75 mm cells, the liquid
// streaming down at 1 cm/s, with n spheres of 250 um at random (n = 1: one sphere alone; n = 1500:
// 23 % solid, a loose bed).
struct Column {
  DemSystem dem;
  FluidGrid g;
  explicit Column(int n)
  {
    for (int a = 0; a < 3; ++a) {
      dem.box.lo[a] = 0.0;
      dem.box.len[a] = dem.box.hi[a] = a < 2 ? 3e-3 : 6e-3;
      dem.box.periodic[a] = a < 2;
    }
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> ux(0.0, 3e-3), uz(0.2e-3, 5.8e-3);
    for (int i = 0; i < n; ++i) dem.particles.add(i, 0, ux(rng), ux(rng), uz(rng), 125e-6, 2500.0);
    g.nx = g.ny = 4;
    g.nz = 8;
    for (double& h : g.h) h = 7.5e-4;
    g.bottom = ZBoundary::Wall;
    g.top = ZBoundary::Outlet;
  }
};

}  // namespace

// The momentum exchanged stays exact with the correction: the drag the fluid loses through its
// cell coefficients, sum_c beta_c V_c (<V>_c - u), is minus what the sphere gains at its corrected
// liquid, beta (u + delta - v), and the correction is there (the second deposit has a coefficient
// to correct with; one sphere alone: the full weight). Its law sees eps = 1 (its own volume, the
// 1 - eps it samples, taken out) while the cells keep it. Tolerance 1e-12 relative (summation
// order; the own fraction is summed over cells for eps and over weights for phi_own).
TEST(SelfInduced, FluidLosesWhatTheParticleGainsWithTheCorrection)
{
  Column s(1);
  FluidProps pr;
  FluidSolver fluid(s.g, pr, CgOptions{});
  std::fill(fluid.w.begin(), fluid.w.end(), -0.01);
  DragParams dp;
  dp.self_induced = true;
  dp.law = DragLaw::Gidaspow;
  Coupling c(s.dem, fluid, dp);
  c.deposit();
  EXPECT_EQ(c.self_u[2][0], 0.0);  // no coefficient yet: nothing to correct with
  c.deposit();
  EXPECT_LT(c.self_u[2][0], 0.0);     // the liquid it drags down is taken off: it sees more upflow
  EXPECT_NEAR(c.eps[0], 1.0, 1e-12);  // alone: the law at eps = 1
  EXPECT_GT(c.self_eps[0], 1e-4);     // its own volume (about 0.003 at h/d_p 3)
  EXPECT_LT(*std::min_element(fluid.eps.begin(), fluid.eps.end()), 1.0 - 1e-4);  // cells keep it
  double fluid_side = 0.0;
  for (Index k = 0; k < s.g.ncell(); ++k)
    fluid_side += fluid.beta[k] * s.g.volume() * (fluid.upz[k] - (-0.01));
  const double part = c.beta[0] * (c.uz[0] - s.dem.particles.vz[0]);
  std::printf("correction %.4e m/s (%.2f %% of the slip)\n", c.self_u[2][0],
              100.0 * c.self_u[2][0] / -0.01);
  EXPECT_NEAR(-fluid_side / part, 1.0, 1e-12);
}

// Dilute limit only: in a loose bed of 1500 spheres (23 % solid, far beyond the 1 % of others'
// solid where the weight reaches 0) no particle is corrected, and the coupling's cell fields are
// bitwise those of the uncorrected coupling. Tolerance: none.
TEST(SelfInduced, VanishesInABed)
{
  std::vector<double> beta[2], upz[2];
  for (int on = 0; on < 2; ++on) {
    Column s(1500);
    FluidProps pr;
    FluidSolver fluid(s.g, pr, CgOptions{});
    std::fill(fluid.w.begin(), fluid.w.end(), -0.01);
    DragParams dp;
    dp.self_induced = on == 1;
    Coupling c(s.dem, fluid, dp);
    c.deposit();
    c.deposit();
    for (Index i = 0; i < 1500; ++i) {
      EXPECT_EQ(c.self_u[2][i], 0.0) << "particle " << i;
      EXPECT_EQ(c.self_eps[i], 0.0) << "particle " << i;  // the law sees the sampled eps
    }
    beta[on] = fluid.beta;
    upz[on] = fluid.upz;
  }
  EXPECT_EQ(beta[0], beta[1]);
  EXPECT_EQ(upz[0], upz[1]);
}
