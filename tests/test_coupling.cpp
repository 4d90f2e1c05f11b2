// The particle-fluid coupling (issue 4, unit acceptance): the divided 29-point deposition conserves
// particle volume exactly, the drag laws against hand-computed values, Beetstra's poly-disperse
// factor, momentum exchanged consistently, and bitwise determinism across thread counts.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "cakeflow/laws/drag.hpp"
#include "cakeflow/coupling_kernels.hpp"
#include "dem.hpp"
#include "fluid.hpp"
#include "coupling.hpp"
#include "run.hpp"

using namespace cakeflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A periodic 3 mm x 3 mm x 6 mm box of 400 random spheres (two sizes, 100-250 um), some straddling
// the periodic faces and some overlapping the bottom and top planes, on a 4 x 4 x 8 fluid grid.
struct Bed {
  DemSystem dem;
  FluidGrid g;
  Bed()
  {
    for (int a = 0; a < 3; ++a) {
      dem.box.lo[a] = 0.0;
      dem.box.len[a] = a < 2 ? 3e-3 : 6e-3;
      dem.box.hi[a] = dem.box.len[a];
      dem.box.periodic[a] = a < 2;
    }
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> ux(0.0, 3e-3), uz(0.0, 6e-3);
    for (int i = 0; i < 400; ++i) {
      const int sp = i % 3 == 0 ? 0 : 1;
      const double r = sp == 0 ? 125e-6 : 50e-6;
      double x = ux(rng), y = ux(rng), z = uz(rng);
      if (i < 20) x = 3e-3 - 0.3 * r;  // straddles the x face
      if (i >= 20 && i < 40) y = 0.2 * r;
      if (i >= 40 && i < 50) z = 0.5 * r;         // pokes through the bottom plane
      if (i >= 50 && i < 60) z = 6e-3 - 0.5 * r;  // and the top plane
      dem.particles.add(i, sp, x, y, z, r, 2500.0 + 3000.0 * sp);
    }
    g.nx = g.ny = 4;
    g.nz = 8;
    for (double& h : g.h) h = 7.5e-4;
    g.bottom = ZBoundary::Wall;
    g.top = ZBoundary::Outlet;
  }
};

struct Deposit {
  std::vector<double> solid, mass, md;
  std::vector<Index> start, order;
};

Deposit deposit(Bed& s, bool linear = false)
{
  const Index n = s.dem.particles.size(), nc = s.g.ncell();
  std::vector<int> cell(n);
  for (Index i = 0; i < n; ++i) {
    const auto& p = s.dem.particles;
    const int ci = std::min(3, int(p.x[i] / s.g.h[0])), cj = std::min(3, int(p.y[i] / s.g.h[1]));
    const int ck = std::min(7, int(p.z[i] / s.g.h[2]));
    cell[i] = int(s.g.cell(ci, cj, ck));
  }
  Deposit d;
  d.start.assign(nc + 1, 0);
  d.order.assign(n, 0);
  kernels::counting_sort(cell.data(), n, nc, d.start.data(), d.order.data());
  for (auto* v : {&d.solid, &d.mass, &d.md}) v->assign(nc, 0.0);
  kernels::deposit_volume(s.dem.particles.view(), s.g, {d.start.data(), d.order.data()}, linear,
                          d.solid.data(), d.mass.data(), d.md.data());
  return d;
}

}  // namespace

// Eq. 2.71: the cells together hold exactly the particles' volume (each particle's 29 weights sum to
// one; points across a periodic face wrap, points outside in z are kept in the boundary cell).
// Tolerance 1e-14 relative: the two sums differ only in the order of 400 additions.
TEST(Deposition, ConservesParticleVolumeIncludingPeriodicWrap)
{
  device::HostScope host;  // the deposition kernels run on the host (Coupling::deposit)
  for (bool linear : {false, true}) {
    Bed s;
    const Deposit d = deposit(s, linear);
    double vp = 0.0, vc = 0.0, m = 0.0, mc = 0.0;
    const auto& p = s.dem.particles;
    for (Index i = 0; i < p.size(); ++i) {
      const double v = 4.0 / 3.0 * kPi * std::pow(p.radius[i], 3);
      vp += v;
      m += p.mass[i];
    }
    for (Index c = 0; c < s.g.ncell(); ++c) {
      vc += d.solid[c];
      mc += d.mass[c];
    }
    EXPECT_NEAR(vc / vp, 1.0, 1e-14);
    EXPECT_NEAR(mc / m, 1.0, 1e-14);
    // A straddling particle really is split: the cells of the x = 0 and x = L columns both hold parts.
    double left = 0.0, right = 0.0;
    for (int k = 0; k < s.g.nz; ++k)
      for (int j = 0; j < s.g.ny; ++j) {
        left += d.solid[s.g.cell(0, j, k)];
        right += d.solid[s.g.cell(3, j, k)];
      }
    EXPECT_GT(left, 0.0);
    EXPECT_GT(right, 0.0);
  }
}

// The coloured scatter visits every particle exactly once and puts each point where an independent
// serial transcription of sec. 2.6.2 puts it (nearest cell: x, y wrapped, z clamped), on grids whose
// periodic axes have odd block counts (the third colour), a single block, or cells of unequal sides;
// and it gives the same bits on 1 and 2 threads. Tolerance 1e-12 relative per cell (the two sides
// add the same 29-point parts in different orders).
TEST(Deposition, ColouredScatterMatchesSerialSumOnAwkwardGrids)
{
  device::HostScope host;  // the deposition kernels run on the host (Coupling::deposit)
  const int dims[][3] = {{5, 3, 7}, {7, 6, 3}, {2, 9, 4}, {6, 7, 8}};
  for (const auto& n : dims) {
    Bed s;
    s.g.nx = n[0];
    s.g.ny = n[1];
    s.g.nz = n[2];
    s.g.h[0] = 3e-3 / n[0];
    s.g.h[1] = 3e-3 / n[1];
    s.g.h[2] = 6e-3 / n[2];
    auto& p = s.dem.particles;
    const Index np = p.size(), nc = s.g.ncell();
    std::vector<int> cell(np);
    auto wrap = [](int i, int m) { return ((i % m) + m) % m; };
    for (Index i = 0; i < np; ++i)
      cell[i] = int(s.g.cell(wrap(int(std::floor(p.x[i] / s.g.h[0])), n[0]),
                             wrap(int(std::floor(p.y[i] / s.g.h[1])), n[1]),
                             std::clamp(int(std::floor(p.z[i] / s.g.h[2])), 0, n[2] - 1)));
    std::vector<Index> start(nc + 1), order(np);
    kernels::counting_sort(cell.data(), np, nc, start.data(), order.data());
    std::vector<double> expect(nc, 0.0);
    const double diag = 1.0 / std::sqrt(3.0);
    const double dirs[14][3] = {{1, 0, 0},
                                {-1, 0, 0},
                                {0, 1, 0},
                                {0, -1, 0},
                                {0, 0, 1},
                                {0, 0, -1},
                                {diag, diag, diag},
                                {-diag, diag, diag},
                                {diag, -diag, diag},
                                {-diag, -diag, diag},
                                {diag, diag, -diag},
                                {-diag, diag, -diag},
                                {diag, -diag, -diag},
                                {-diag, -diag, -diag}};
    for (Index i = 0; i < np; ++i) {
      const double r = p.radius[i], v = 4.0 / 3.0 * kPi * r * r * r / 29.0;
      auto put = [&](double x, double y, double z) {
        expect[s.g.cell(wrap(int(std::floor(x / s.g.h[0])), n[0]),
                        wrap(int(std::floor(y / s.g.h[1])), n[1]),
                        std::clamp(int(std::floor(z / s.g.h[2])), 0, n[2] - 1))] += v;
      };
      put(p.x[i], p.y[i], p.z[i]);
      for (double rad : {0.62761 * r, 0.90853 * r})
        for (const auto& d : dirs)
          put(p.x[i] + rad * d[0], p.y[i] + rad * d[1], p.z[i] + rad * d[2]);
    }
    std::vector<double> got[2];
    for (int t = 0; t < 2; ++t) {
      omp_set_num_threads(t + 1);
      std::vector<double> mass(nc), md(nc);
      got[t].assign(nc, -1.0);  // every cell must be written, touched or not
      kernels::deposit_volume(p.view(), s.g, {start.data(), order.data()}, false, got[t].data(),
                              mass.data(), md.data());
    }
    omp_set_num_threads(2);
    for (Index c = 0; c < nc; ++c) {
      EXPECT_NEAR(got[0][c], expect[c], 1e-12 * std::max(expect[c], 1e-12))
          << "grid " << n[0] << "x" << n[1] << "x" << n[2] << ", cell " << c;
      EXPECT_EQ(got[0][c], got[1][c]) << "cell " << c;
    }
  }
}

// A sphere inside one cell deposits all of its volume there; one centred on the common corner of 8
// cells spreads its 29 points over all 8 (the diagonal points reach every octant) and the parts add
// up to its volume. Tolerance 1e-12 relative (sum of up to 29 equal parts).
TEST(Deposition, SingleSphereInsideAndOnACorner)
{
  device::HostScope host;  // the deposition kernels run on the host (Coupling::deposit)
  Bed s;
  s.dem.particles.clear();
  s.dem.particles.add(0, 0, 3.75e-4, 3.75e-4, 3.75e-4, 1e-4, 2500.0);  // centre of cell (0,0,0)
  s.dem.particles.add(1, 0, 1.5e-3, 1.5e-3, 3e-3, 1e-4, 2500.0);       // a corner of 8 cells
  const Deposit d = deposit(s);
  const double v = 4.0 / 3.0 * kPi * 1e-12;
  EXPECT_NEAR(d.solid[s.g.cell(0, 0, 0)], v, 1e-12 * v);
  int touched = 0;
  double sum = 0.0;
  for (Index c = 1; c < s.g.ncell(); ++c) {
    if (d.solid[c] > 0.0) ++touched;
    sum += d.solid[c];
  }
  EXPECT_EQ(touched, 8);
  EXPECT_NEAR(sum, v, 1e-12 * v);
}

// Drag laws against values computed by hand (an independent Python transcription of Eqs. 2.10-2.14,
// 2.31 corrected, Di Felice and Gidaspow: tests/drag_values.py, which prints them and, as the ctest
// DragLaws.HandValuesScript, checks this table) at three (eps, slip) points for 250 um spheres in ethanol:
// Re = 0.072, 2.15, 16.1. Tolerance 1e-12 relative (round-off of pow/exp/log).
TEST(DragLaws, MatchHandComputedValues)
{
  const double mu = 1.1e-3, rho = 789.0, d = 250e-6;
  struct P {
    double eps, slip, beetstra, ergun, di_felice, gidaspow;
  } pts[] = {
      {0.4, 1e-3, 4795837.062739481, 3965523.0, 3798931.7950389716, 3964657.6883143648},
      {0.6, 2e-2, 2270582.1561078653, 1870460.0000000002, 1452172.9730564682, 1868444.6157051174},
      {0.9, 0.1, 1043791.8521945296, 845633.3333333333, 882943.9020439385, 843420.9569698912},
  };
  for (const P& p : pts) {
    EXPECT_NEAR(drag::beetstra_mono(p.eps, d, mu, rho, p.slip) / p.beetstra, 1.0, 1e-12);
    EXPECT_NEAR(drag::ergun(p.eps, d, mu, rho, p.slip, 150.0, 1.75) / p.ergun, 1.0, 1e-12);
    EXPECT_NEAR(drag::di_felice(p.eps, d, mu, rho, p.slip) / p.di_felice, 1.0, 1e-12);
    EXPECT_NEAR(drag::gidaspow(p.eps, d, mu, rho, p.slip) / p.gidaspow, 1.0, 1e-12);
  }
  // Fand ranges quoted with Eq. 2.31.
  double A, B;
  drag::fand_coefficients(2.0, A, B);
  EXPECT_EQ(A, 150.0);
  drag::fand_coefficients(40.0, A, B);
  EXPECT_EQ(B, 1.92);
  drag::fand_coefficients(200.0, A, B);
  EXPECT_EQ(A, 225.0);
}

// One size (y = 1) is the monodisperse Beetstra law exactly in both poly-disperse forms; for y = 2
// at eps = 0.5 (same <d>, so the same F, and k scales as p / d^2) the Model A factor is p = y = 2
// and the seed's Eq. 2.11 0.5 * 2 + 0.5 * 4 + 0.022 * 0.5 * 2 = 3.022 (by hand). Tolerance 1e-14:
// a few roundings of exact decimals.
TEST(DragLaws, BeetstraReducesToMonodisperseForOneSize)
{
  const double mu = 1e-3, rho = 1000.0;
  for (double eps : {0.4, 0.7, 0.95})
    for (bool seed : {false, true})
      EXPECT_EQ(drag::beetstra(eps, 2e-4, 2e-4, mu, rho, 0.01, seed),
                drag::beetstra_mono(eps, 2e-4, mu, rho, 0.01));
  const double k1 = drag::beetstra(0.5, 1e-4, 1e-4, mu, rho, 0.01);
  EXPECT_NEAR(drag::beetstra(0.5, 2e-4, 1e-4, mu, rho, 0.01) / k1, 2.0 / 4.0, 1e-14);
  EXPECT_NEAR(drag::beetstra(0.5, 2e-4, 1e-4, mu, rho, 0.01, true) / k1, 3.022 / 4.0, 1e-14);
}

// The poly-disperse factor of Beetstra et al. (AIChE J. 53 (2007) 489 and its erratum, 3020) in a
// Model A solver, p = y, against hand values for the 4:1 glass mixture of Table 4.7 at m_b : m_s =
// 0.5 : 0.5 (d 160 / 40 um): the Sauter mean of Eq. 2.15 is 1 / (0.5 / 160 + 0.5 / 40) = 64 um, so
// y = 2.5 and 0.625; at eps = 0.45 the seed's Eq. 2.11 gives 1.125 + 3.4375 + 0.045375 = 4.607875
// and 0.28125 + 0.21484375 - 0.0028359375 = 0.4932578125 (exact decimals, by hand). k is then
// 18 mu eps p F / d^2 with F of Eq. 2.13 at <d> (checked by MatchHandComputedValues). Both forms
// give the mixture the drag of a mono bed of <d> (sum over species of x_i k_i = k(<d>): sum x_i /
// y_i = 1 for the Sauter mean), and differ by 1.022 (1 - eps) y (y - 1), the share of the mean
// pressure gradient (plus the seed's 0.022 term) that Model A applies separately. Tolerance 1e-13
// relative: roundings of a dozen operations, far below the 37 % between the two forms here.
TEST(DragLaws, BeetstraPolydisperseFactorMatchesHandValues)
{
  const double db = 160e-6, ds = 40e-6, xb = 0.5, eps = 0.45, mu = 1.4e-3, rho = 1010.0;
  const double dm = 1.0 / (xb / db + (1.0 - xb) / ds);
  EXPECT_NEAR(dm / 64e-6, 1.0, 1e-14);
  EXPECT_NEAR(drag::beetstra_poly_model_a(db / dm), 2.5, 1e-14);
  EXPECT_NEAR(drag::beetstra_poly_model_a(ds / dm), 0.625, 1e-14);
  EXPECT_NEAR(drag::beetstra_poly_seed(eps, db / dm) / 4.607875, 1.0, 1e-14);
  EXPECT_NEAR(drag::beetstra_poly_seed(eps, ds / dm) / 0.4932578125, 1.0, 1e-14);
  for (double y : {0.25, 0.625, 1.0, 2.5, 4.0})
    EXPECT_NEAR(drag::beetstra_poly_seed(eps, y) - drag::beetstra_poly_model_a(y),
                1.022 * (1.0 - eps) * y * (y - 1.0), 1e-14);
  const double slip = 1e-3;
  const double F = drag::beetstra_F(eps, drag::reynolds(eps, rho, slip, dm, mu));
  for (bool seed : {false, true}) {
    double mix = 0.0;
    for (auto [d, x] : {std::pair{db, xb}, std::pair{ds, 1.0 - xb}}) {
      const double p = seed ? drag::beetstra_poly_seed(eps, d / dm) : d / dm;
      const double k = drag::beetstra(eps, d, dm, mu, rho, slip, seed);
      EXPECT_NEAR(k / (18.0 * mu * eps * p * F / (d * d)), 1.0, 1e-13);
      mix += x * k;
    }
    EXPECT_NEAR(mix / drag::beetstra_mono(eps, dm, mu, rho, slip), 1.0, 1e-13);
  }
  // The two forms share the mixture's drag but not its split: on the big spheres the seed's is
  // 4.607875 / 2.5 = 1.843 times the Model A drag, on the small ones 0.789 times.
  EXPECT_NEAR(
      drag::beetstra(eps, db, dm, mu, rho, slip, true) / drag::beetstra(eps, db, dm, mu, rho, slip),
      4.607875 / 2.5, 1e-13);
}

// The calibration switches of the drag: Francis's wall factor ((1 - 0.475 l) / (1 - l))^n at
// l = d / D = 0.1, n = 4: (0.9525 / 0.9)^4 = 1.2545556 by hand; 1 without a column. Di Felice with a
// fixed chi: in the Stokes limit the ratio to chi = 3.7 is eps^(3.7 - chi) exactly. Tolerance 1e-12.
TEST(DragLaws, WallFactorAndFixedVoidageExponent)
{
  EXPECT_NEAR(drag::wall_factor(1e-4, 1e-3, 4.0), std::pow(0.9525 / 0.9, 4.0), 1e-12);
  EXPECT_NEAR(drag::wall_factor(1e-4, 1e-3, 4.0), 1.2545556, 1e-6);
  EXPECT_EQ(drag::wall_factor(1e-4, 0.0, 4.0), 1.0);
  const double mu = 1e-3, rho = 1000.0, d = 1e-4;
  for (double eps : {0.5, 0.8}) {
    const double k37 = drag::di_felice(eps, d, mu, rho, 0.0);
    const double k48 = drag::di_felice(eps, d, mu, rho, 0.0, 4.8);
    EXPECT_NEAR(k48 / k37, std::pow(eps, 3.7 - 4.8), 1e-12);
  }
}

// Momentum is exchanged consistently: with the particles at rest in a uniform flow, the drag the
// fluid loses through its cell coefficients (sum_c beta_c V_c (<V> - u)) is minus what the particles
// gain (sum_p beta_p (u - v_p)). Tolerance 1e-12 relative (different summation orders).
TEST(Coupling, FluidLosesWhatTheParticlesGain)
{
  Bed s;  // the DEM is not stepped: the coupling reads the particles only
  FluidProps pr;
  pr.rho = 1000.0;
  pr.mu = 1e-3;
  FluidSolver fluid(s.g, pr, CgOptions{});
  std::fill(fluid.w.begin(), fluid.w.end(), -0.01);
  std::fill(fluid.u.begin(), fluid.u.end(), 0.004);
  DragParams dp;
  dp.rho = pr.rho;
  dp.mu = pr.mu;
  Coupling c(s.dem, fluid, dp);
  c.deposit();
  double fluid_side[3] = {0, 0, 0};
  const double vc = s.g.volume();
  for (Index k = 0; k < s.g.ncell(); ++k) {
    fluid_side[0] += fluid.beta[k] * vc * (fluid.upx[k] - 0.004);
    fluid_side[2] += fluid.beta[k] * vc * (fluid.upz[k] - (-0.01));
  }
  double part[3] = {0, 0, 0};
  const auto& p = s.dem.particles;
  for (Index i = 0; i < p.size(); ++i) {
    const Id id = p.id[i];
    part[0] += c.beta[id] * (c.ux[id] - p.vx[i]);
    part[2] += c.beta[id] * (c.uz[id] - p.vz[i]);
  }
  EXPECT_NEAR(c.ux[0], 0.004, 1e-15);  // a uniform field samples to itself
  EXPECT_NEAR(-fluid_side[0] / part[0], 1.0, 1e-12);
  EXPECT_NEAR(-fluid_side[2] / part[2], 1.0, 1e-12);
}

// Bitwise identical coupled results for 1 and 2 threads (DESIGN sec. 3): 10 ms of the settling case
// (200 fluid steps, 20,000 DEM steps). Tolerance: none.
TEST(Coupling, SettlingIsBitwiseIdenticalForOneAndTwoThreads)
{
  std::vector<std::string> out;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const Case c =
        load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/settling.toml", {"time.end=0.01"});
    RunOptions o;
    o.quiet = true;
    o.out_dir = std::string(CAKEFLOW_TEST_OUT) + "/coupling_threads_" + std::to_string(threads);
    std::string s = run_case(c, o);
    // Drop the keys that legitimately differ (timing, thread count).
    for (const char* k : {"\"wall_time\"", "\"threads\"", "\"particle_steps_per_second\""}) {
      const auto a = s.find(k);
      s.erase(a, s.find('\n', a) - a);
    }
    out.push_back(s);
  }
  omp_set_num_threads(2);
  EXPECT_EQ(out[0], out[1]);
  EXPECT_NE(out[0].find("\"terminal_velocity\""), std::string::npos);
}
