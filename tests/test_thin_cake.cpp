// A cake thinner than a fluid cell (issue 21, point 2): the fluid force on a frozen bed (drag +
// pressure-gradient force - buoyancy, Eqs. 2.8-2.10) against the pressure drop across the column
// times its area, dP A, for beds from one particle layer up to ten fluid cells, at h/d_p = 3 and 5.
// The reference is independent of any drag law: in steady flow through a bed at rest the liquid's
// momentum balance over the column says that the particles take dP A, less the difference of the
// momentum fluxes through inlet and outlet. The table in docs/validation.md is this test's output
// (`build/release/bin/test_thin_cake`).
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "cakeflow/coupling_kernels.hpp"
#include "coupling.hpp"
#include "dem.hpp"
#include "fluid.hpp"
#include "packing_metrics.hpp"

using namespace cakeflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Balance {
  double ratio = 0.0;   // fluid force on the particles / (dP A)
  double height = 0.0;  // bed height (top of the top sphere) [m]
  double eps = 0.0;     // void fraction of the bed, 1 - V_p / (A H)
  // The drag the fluid's z-faces exchange (the interior faces and the outlet's half cell) and the
  // drag the particles take [N].
  double drag_fluid = 0.0, drag_particles = 0.0;
  int n = 0, steps = 0;
  bool steady = false;
};

// `layers` layers of 250 um spheres on a body-centred lattice (per_side x per_side spheres per
// layer, every other layer shifted by half a spacing a, layers a/2 apart), each sphere moved at
// random within the lattice's gap, the bottom layer on the filter, in a periodic column of
// cells x cells fluid cells of h = cell_over_d d with three clear layers above the cell of the bed
// top (the linear points reach one layer up; modified_pressure_at extrapolates from the top two).
// Glycerin-water (sec. 4.3.3.4), top inlet at u_in, bottom p = 0 outlet; Beetstra. The fluid is
// marched with the bed frozen until the force ratio is steady to 1e-9 over 10 fluid steps.
Balance frozen_bed(double cell_over_d, int cells, int per_side, int layers, double u_in)
{
  const double d = 250e-6, r = 0.5 * d, h = cell_over_d * d, width = cells * h;
  const double a = width / per_side;
  const double gap = std::sqrt(0.75) * a - d;  // body-centred nearest neighbours: sqrt(3)/2 a
  const double jitter = 0.45 * std::min(gap, a - d);
  const double bed_top = d + (layers - 1) * 0.5 * a + 2.0 * jitter;
  const int nz = static_cast<int>(std::ceil(bed_top / h)) + 3;
  DemSystem dem;
  for (int ax = 0; ax < 3; ++ax) {
    dem.box.lo[ax] = 0.0;
    dem.box.len[ax] = ax < 2 ? width : nz * h;
    dem.box.hi[ax] = dem.box.len[ax];
    dem.box.periodic[ax] = ax < 2;
  }
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Balance b;
  double vp = 0.0;
  for (int l = 0; l < layers; ++l)
    for (int j = 0; j < per_side; ++j)
      for (int i = 0; i < per_side; ++i) {
        const double s = l % 2 ? 0.5 : 0.0;
        double ox, oy, oz;
        do {
          ox = u(rng), oy = u(rng), oz = u(rng);
        } while (ox * ox + oy * oy + oz * oz > 1.0);
        const double z = r + jitter + l * 0.5 * a + jitter * oz;  // >= r: on the filter
        dem.particles.add(b.n, 0, (i + s + 0.5) * a + jitter * ox, (j + s + 0.5) * a + jitter * oy,
                          z, r, 2500.0);
        b.height = std::max(b.height, z + r);
        vp += 4.0 / 3.0 * kPi * r * r * r;
        ++b.n;
      }
  FluidGrid g;
  g.nx = g.ny = cells;
  g.nz = nz;
  for (double& x : g.h) x = h;
  g.bottom = ZBoundary::Outlet;
  g.top = ZBoundary::Inlet;
  FluidProps pr;
  pr.rho = 1010.0;
  pr.mu = 1.03e-3;
  pr.g[2] = -9.81;
  pr.inlet_velocity = u_in;
  FluidSolver fluid(g, pr, CgOptions{});
  std::fill(fluid.w.begin(), fluid.w.end(), -u_in);
  DragParams dp;
  dp.rho = pr.rho;
  dp.mu = pr.mu;
  Coupling c(dem, fluid, dp);
  const double area = width * width, buoyancy = -pr.rho * pr.g[2] * vp;
  b.eps = 1.0 - vp / (area * b.height);
  double prev = 0.0;
  int calm = 0;
  for (b.steps = 1; b.steps <= 4000 && calm < 10; ++b.steps) {
    c.fluid_step(1e-4);  // the fluid step of cases/consolidation.toml
    double f[3];
    c.total_fluid_force(f);
    b.ratio = -(f[2] - buoyancy) / (modified_pressure_at(fluid, g.nz * h) * area);
    calm = std::fabs(b.ratio - prev) < 1e-9 ? calm + 1 : 0;
    prev = b.ratio;
  }
  b.steady = calm >= 10;
  // The drag exchange face by face: interior z-face k sees the mean beta of cells k-1 and k over a
  // cell volume (fluid_predictor.cpp), the outlet face cell 0's beta over the half cell below its
  // centre. (The z-face below cell k has the cell's index.)
  const double vc = g.volume();
  const Index nl = static_cast<Index>(cells) * cells;
  for (int k = 0; k < nz; ++k)
    for (Index a2 = 0; a2 < nl; ++a2) {
      const Index c0 = a2 + nl * k;
      const double beta_f =
          k == 0 ? 0.5 * fluid.beta[c0] : 0.5 * (fluid.beta[c0] + fluid.beta[c0 - nl]);
      b.drag_fluid += beta_f * fluid.w[c0] * vc;
    }
  for (Index i = 0; i < dem.particles.size(); ++i) {
    const Id id = dem.particles.id[i];
    b.drag_particles += c.beta[id] * (c.uz[id] - dem.particles.vz[i]);
  }
  return b;
}

}  // namespace

// The sweep: one layer (a third of a cell at h = 3 d, a fifth at 5 d) to ten cells of cake.
// Bounds, against the exact global balance: at U = 1e-3 m/s (Re 0.25, validate_consolidation's)
// 0.1 %: what separates the particles' force from dP A is the momentum-flux difference
// rho U^2 (1/eps_0 - 1) A (< 0.05 % of dP A on the one-layer bed) and the CG tolerance (1e-10);
// measured at most 0.02 %. At U = 1e-2 m/s (Re 2.45, cases/consolidation.toml) the flux term is ten
// times larger relative to the drop (up to 0.45 % on the thinnest beds; measured -0.41 %): the issue's
// 1 %. Before the outlet face carried its half cell's momentum balance the one-layer beds took -68 %
// (h = 3 d) and -74 % (5 d) of dP A. The drag exchange itself (the fluid's faces against
// the particles' drag) holds to the change of the coefficients over the last fluid step: 1e-8.
TEST(ThinCake, ForceBalanceFromOneLayerToTenCells)
{
  struct Row {
    double cell_over_d;
    int cells, per_side, layers;
  };
  const Row rows[] = {{3, 3, 7, 1},  {3, 3, 7, 2},  {3, 3, 7, 3},  {3, 3, 7, 4},  {3, 3, 7, 6},
                      {3, 3, 7, 10}, {3, 3, 7, 20}, {3, 3, 7, 46}, {5, 2, 8, 1},  {5, 2, 8, 2},
                      {5, 2, 8, 3},  {5, 2, 8, 5},  {5, 2, 8, 8},  {5, 2, 8, 16}, {5, 2, 8, 80}};
  omp_set_num_threads(1);  // 2 s in all on one thread; a small grid gains nothing from more
  std::printf("| h/d_p | layers | spheres | H/h | eps | U = 1e-3 m/s | U = 1e-2 m/s |\n");
  for (const Row& w : rows) {
    const Balance lo = frozen_bed(w.cell_over_d, w.cells, w.per_side, w.layers, 1e-3);
    const Balance hi = frozen_bed(w.cell_over_d, w.cells, w.per_side, w.layers, 1e-2);
    std::printf("| %.0f | %d | %d | %.3f | %.3f | %+.3f %% | %+.3f %% |\n", w.cell_over_d, w.layers,
                lo.n, lo.height / (w.cell_over_d * 250e-6), lo.eps, 100 * (lo.ratio - 1),
                100 * (hi.ratio - 1));
    EXPECT_TRUE(lo.steady && hi.steady) << w.layers;
    EXPECT_NEAR(lo.ratio, 1.0, 1e-3) << w.cell_over_d << " " << w.layers;
    EXPECT_NEAR(hi.ratio, 1.0, 1e-2) << w.cell_over_d << " " << w.layers;
    for (const Balance& b : {lo, hi}) {
      EXPECT_NEAR(b.drag_particles / b.drag_fluid, 1.0, 1e-8);
    }
  }
}
