// The pressure operator and the projection (issue 3, acceptance (a), (b)): the matrix-free
// operator against an independently assembled Eigen matrix, its symmetry, the divergence left after
// a projection, and bitwise determinism of the CG solve across thread counts.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "fluid.hpp"
#include "fluid_reference.hpp"

using namespace cakeflow;

namespace {

FluidGrid make_grid(int nx, int ny, int nz, ZBoundary bottom, ZBoundary top, double h = 1e-3)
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

// A bed-like random field: eps in [0.36, 1), beta up to 5e7 kg/(m^3 s) (a 100 um bed in water).
void random_bed(std::mt19937_64& rng, Index n, std::vector<double>& eps, std::vector<double>& beta)
{
  std::uniform_real_distribution<double> ue(0.36, 1.0), ub(0.0, 5e7);
  eps.resize(n);
  beta.resize(n);
  for (Index c = 0; c < n; ++c) {
    eps[c] = ue(rng);
    beta[c] = ub(rng) * (1.0 - eps[c]);
  }
}

std::vector<double> random_vector(std::mt19937_64& rng, Index n)
{
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = u(rng);
  return x;
}

double norm(const std::vector<double>& x)
{
  double s = 0.0;
  for (double v : x) s += v * v;
  return std::sqrt(s);
}

double dot(const std::vector<double>& a, const std::vector<double>& b)
{
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

struct Operator {
  std::vector<double> eps, beta, kx, ky, kz;
  PressureSolver solver;
};

void build(Operator& op, const FluidGrid& g, double rho, double dt, Preconditioner pc)
{
  FluidSolver fs(g, FluidProps{}, CgOptions{});
  fs.eps = op.eps;
  fs.eps_old = op.eps;
  fs.beta = op.beta;
  FluidProps pr;
  pr.rho = rho;
  op.kx.assign(g.ncell(), 0.0);
  op.ky.assign(g.ncell(), 0.0);
  op.kz.assign(g.nzface(), 0.0);
  kernels::poisson_face_coefficients(fs.view(), pr, dt, op.kx.data(), op.ky.data(), op.kz.data());
  CgOptions o;
  o.precond = pc;
  op.solver.set_operator(g, op.kx.data(), op.ky.data(), op.kz.data(), o);
}

}  // namespace

// (a) Tolerance 1e-13 relative: both sides sum the same seven products, in a different order, so
// they agree to a few units of round-off (~1e-16 relative per term).
TEST(PressureOperator, MatrixFreeEqualsAssembledEigenMatrix)
{
  std::mt19937_64 rng(7);
  const double rho = 789.0, dt = 5e-5;
  for (auto [bottom, top] : {std::pair{ZBoundary::Outlet, ZBoundary::Inlet},
                             std::pair{ZBoundary::Wall, ZBoundary::Outlet},
                             std::pair{ZBoundary::Periodic, ZBoundary::Periodic}}) {
    const FluidGrid g = make_grid(6, 4, 10, bottom, top);
    Operator op;
    random_bed(rng, g.ncell(), op.eps, op.beta);
    build(op, g, rho, dt, Preconditioner::Multigrid);
    const cftest::SpMat A = cftest::assemble_pressure_operator(g, op.eps, op.beta, rho, dt);
    for (int trial = 0; trial < 3; ++trial) {
      const std::vector<double> x = random_vector(rng, g.ncell());
      std::vector<double> y(g.ncell());
      kernels::stencil_apply(op.solver.stencil(), x.data(), y.data());
      const Eigen::VectorXd ye = A * Eigen::Map<const Eigen::VectorXd>(x.data(), g.ncell());
      double diff = 0.0;
      for (Index c = 0; c < g.ncell(); ++c) diff += (y[c] - ye[c]) * (y[c] - ye[c]);
      std::printf("operator vs Eigen, bottom %d: relative difference %.2e\n", int(bottom),
                  std::sqrt(diff) / ye.norm());
      EXPECT_LT(std::sqrt(diff) / ye.norm(), 1e-13) << "bottom " << int(bottom);
    }
  }
}

// (a) Symmetry x.Ay = y.Ax to 1e-12 relative (round-off of two dot products of 240 terms), for the
// physical operator, the Jacobi-scaled one and every multigrid level (CG needs all of them).
TEST(PressureOperator, OperatorAndEveryMultigridLevelAreSymmetric)
{
  std::mt19937_64 rng(11);
  const FluidGrid g = make_grid(8, 8, 16, ZBoundary::Outlet, ZBoundary::Inlet);
  Operator op;
  random_bed(rng, g.ncell(), op.eps, op.beta);
  build(op, g, 1000.0, 1e-4, Preconditioner::Multigrid);
  ASSERT_GE(op.solver.levels(), 3);
  for (const StencilView& a : {op.solver.stencil(), op.solver.scaled_stencil()}) {
    const auto x = random_vector(rng, g.ncell()), y = random_vector(rng, g.ncell());
    std::vector<double> ax(g.ncell()), ay(g.ncell());
    kernels::stencil_apply(a, x.data(), ax.data());
    kernels::stencil_apply(a, y.data(), ay.data());
    const double xay = dot(x, ay), yax = dot(y, ax);
    std::printf("symmetry: |x.Ay - y.Ax| / |x.Ay| = %.2e\n", std::fabs(xay - yax) / std::fabs(xay));
    EXPECT_LT(std::fabs(xay - yax), 1e-12 * std::fabs(xay) + 1e-12 * norm(ax) * norm(y));
  }
}

// (a) The Jacobi-scaled operator is D^-1/2 A D^-1/2 of the assembled matrix (1e-13 as above).
TEST(PressureOperator, ScaledOperatorIsSymmetricJacobiScaling)
{
  std::mt19937_64 rng(3);
  const FluidGrid g = make_grid(4, 6, 8, ZBoundary::Wall, ZBoundary::Outlet);
  Operator op;
  random_bed(rng, g.ncell(), op.eps, op.beta);
  build(op, g, 1000.0, 1e-4, Preconditioner::Jacobi);
  const cftest::SpMat A = cftest::assemble_pressure_operator(g, op.eps, op.beta, 1000.0, 1e-4);
  const Eigen::VectorXd d = A.diagonal().cwiseSqrt().cwiseInverse();
  const auto x = random_vector(rng, g.ncell());
  const Eigen::VectorXd xe = Eigen::Map<const Eigen::VectorXd>(x.data(), g.ncell());
  const Eigen::VectorXd ye = d.asDiagonal() * (A * (d.asDiagonal() * xe));
  std::vector<double> y(g.ncell());
  kernels::stencil_apply(op.solver.scaled_stencil(), x.data(), y.data());
  double diff = 0.0;
  for (Index c = 0; c < g.ncell(); ++c) diff += (y[c] - ye[c]) * (y[c] - ye[c]);
  EXPECT_LT(std::sqrt(diff) / ye.norm(), 1e-13);
}

// (b) One projection step of a random velocity field through a random bed whose void fraction also
// changes: the divergence of eps u + d eps/dt left afterwards is below 1e-10 of the predicted
// field's. The CG tolerance is set to 1e-11: the CG residual is exactly that divergence (times -1).
TEST(Projection, RemovesTheDivergenceToTenDigits)
{
  std::mt19937_64 rng(5);
  for (Preconditioner pc : {Preconditioner::Jacobi, Preconditioner::Multigrid}) {
    for (auto [bottom, top] : {std::pair{ZBoundary::Wall, ZBoundary::Outlet},
                               std::pair{ZBoundary::Outlet, ZBoundary::Inlet},
                               std::pair{ZBoundary::Periodic, ZBoundary::Periodic}}) {
      for (int dims : {0, 1}) {
        // 8 x 8 x 16 halves down to 64 cells; 10 x 10 x 30 coarsens by 2, then 5 and 3 with Jacobi
        // smoothing on the odd periodic levels.
        const FluidGrid g = dims == 0 ? make_grid(8, 8, 16, bottom, top, 7.5e-4)
                                      : make_grid(10, 10, 30, bottom, top, 7.5e-4);
        CgOptions o;
        o.precond = pc;
        o.tolerance = 1e-11;
        FluidProps pr;
        pr.rho = 789.0;
        pr.mu = 1.1e-3;
        pr.g[2] = -9.81;
        pr.inlet_velocity = 1e-3;
        FluidSolver fs(g, pr, o);
        random_bed(rng, g.ncell(), fs.eps, fs.beta);
        fs.eps_old = fs.eps;
        std::uniform_real_distribution<double> de(-0.01, 0.01), uv(-0.01, 0.01);
        // The bed moved during the step; in a closed (periodic) box the total particle volume is
        // conserved, so the change has zero sum there.
        double mean = 0.0;
        std::vector<double> change(g.ncell());
        for (double& e : change) mean += (e = de(rng));
        mean /= static_cast<double>(g.ncell());
        for (Index c = 0; c < g.ncell(); ++c)
          fs.eps_old[c] += change[c] - (bottom == ZBoundary::Periodic ? mean : 0.0);
        for (auto* a : {&fs.u, &fs.v, &fs.w})
          for (double& x : *a) x = uv(rng);
        const double dt = 5e-5;
        const CgStats& st = fs.step(dt);
        EXPECT_TRUE(st.converged);
        const double after = fs.continuity_norm(dt);
        std::printf("projection pc %d bottom %d: divergence after/before %.2e (%d iterations)\n",
                    int(pc), int(bottom), after / fs.last_predictor_divergence(), st.iterations);
        EXPECT_LT(after, 1e-10 * fs.last_predictor_divergence())
            << "preconditioner " << int(pc) << " bottom " << int(bottom) << " iterations "
            << st.iterations;
      }
    }
  }
}

// Bitwise determinism (DESIGN sec. 3): the same solve on 1 and 2 threads, both preconditioners.
// Tolerance: none.
TEST(Projection, SolveIsBitwiseIdenticalForOneAndTwoThreads)
{
  for (Preconditioner pc : {Preconditioner::Jacobi, Preconditioner::Multigrid}) {
    std::vector<std::vector<double>> results;
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::mt19937_64 rng(9);
      const FluidGrid g = make_grid(16, 16, 32, ZBoundary::Outlet, ZBoundary::Inlet);
      Operator op;
      random_bed(rng, g.ncell(), op.eps, op.beta);
      build(op, g, 1000.0, 1e-4, pc);
      const auto b = random_vector(rng, g.ncell());
      std::vector<double> x(g.ncell(), 0.0);
      op.solver.solve(b.data(), x.data());
      results.push_back(x);
    }
    omp_set_num_threads(2);
    ASSERT_EQ(results[0].size(), results[1].size());
    for (std::size_t c = 0; c < results[0].size(); ++c)
      ASSERT_EQ(results[0][c], results[1][c]) << "cell " << c << " preconditioner " << int(pc);
  }
}

// The Jacobi path runs one streaming pass per iteration over z slabs whose boundary planes are
// recomputed by both neighbours (kernels/pressure_cg.cpp). Its solution must not depend on the slab
// count (bitwise, like the thread count) and must solve the assembled Eigen system. Grids cover odd
// and one-cell axes, slabs of two and three planes, a column of one plane, closed and periodic z.
// Tolerance on the Eigen residual: CG stops at 1e-12 of the scaled system's residual; the unscaled
// residual differs by at most the spread of sqrt(diag) (about 30 for this bed) -> 1e-9 leaves room.
TEST(Projection, OnePassJacobiCgIsIndependentOfTheSlabCount)
{
  struct Case {
    int nx, ny, nz;
    ZBoundary bottom, top;
  };
  const Case cases[] = {{5, 3, 7, ZBoundary::Outlet, ZBoundary::Inlet},
                        {4, 4, 6, ZBoundary::Periodic, ZBoundary::Periodic},
                        {1, 6, 9, ZBoundary::Wall, ZBoundary::Outlet},
                        {2, 2, 5, ZBoundary::Periodic, ZBoundary::Periodic},
                        {6, 1, 2, ZBoundary::Periodic, ZBoundary::Periodic},
                        {3, 2, 1, ZBoundary::Outlet, ZBoundary::Inlet}};
  std::mt19937_64 rng(21);
  const double rho = 789.0, dt = 5e-5;
  for (const Case& k : cases) {
    const FluidGrid g = make_grid(k.nx, k.ny, k.nz, k.bottom, k.top);
    Operator op;
    random_bed(rng, g.ncell(), op.eps, op.beta);
    build(op, g, rho, dt, Preconditioner::Jacobi);
    std::vector<double> b = random_vector(rng, g.ncell());
    if (op.solver.singular()) {  // the solver solves for the zero-mean part; compare with that
      double mean = 0.0;
      for (double v : b) mean += v;
      for (double& v : b) v -= mean / static_cast<double>(b.size());
    }
    std::vector<double> first;
    for (int slabs : {1, 2, 3, 4}) {
      CgOptions o;
      o.precond = Preconditioner::Jacobi;
      o.tolerance = 1e-12;
      o.slabs = slabs;
      op.solver.set_operator(g, op.kx.data(), op.ky.data(), op.kz.data(), o);
      std::vector<double> x(g.ncell(), 0.0);
      const CgStats st = op.solver.solve(b.data(), x.data());
      if (first.empty()) {
        first = x;
        const cftest::SpMat A = cftest::assemble_pressure_operator(g, op.eps, op.beta, rho, dt);
        const Eigen::VectorXd res = Eigen::Map<const Eigen::VectorXd>(b.data(), g.ncell()) -
                                    A * Eigen::Map<const Eigen::VectorXd>(x.data(), g.ncell());
        std::printf("grid %dx%dx%d bottom %d: %d iterations, |b - A x| / |b| = %.2e\n", k.nx, k.ny,
                    k.nz, int(k.bottom), st.iterations, res.norm() / norm(b));
        EXPECT_LT(res.norm() / norm(b), 1e-9) << k.nx << "x" << k.ny << "x" << k.nz;
        continue;
      }
      for (Index c = 0; c < g.ncell(); ++c)
        ASSERT_EQ(x[c], first[c]) << k.nx << "x" << k.ny << "x" << k.nz << " slabs " << slabs
                                  << " cell " << c;
    }
  }
}

// A solve that cannot reach its tolerance stops with the residual history (issue 3, bad input).
TEST(Projection, NonConvergenceStopsWithTheResidualHistory)
{
  std::mt19937_64 rng(13);
  const FluidGrid g = make_grid(16, 16, 16, ZBoundary::Outlet, ZBoundary::Inlet);
  Operator op;
  random_bed(rng, g.ncell(), op.eps, op.beta);
  FluidSolver fs(g, FluidProps{}, CgOptions{});
  fs.eps = op.eps;
  fs.beta = op.beta;
  op.kx.assign(g.ncell(), 0.0);
  op.ky.assign(g.ncell(), 0.0);
  op.kz.assign(g.nzface(), 0.0);
  kernels::poisson_face_coefficients(fs.view(), FluidProps{}, 1e-4, op.kx.data(), op.ky.data(),
                                     op.kz.data());
  CgOptions o;
  o.precond = Preconditioner::Jacobi;
  o.max_iterations = 5;
  o.tolerance = 1e-12;
  op.solver.set_operator(g, op.kx.data(), op.ky.data(), op.kz.data(), o);
  const auto b = random_vector(rng, g.ncell());
  std::vector<double> x(g.ncell(), 0.0);
  try {
    op.solver.solve(b.data(), x.data());
    FAIL() << "expected CgNotConverged";
  } catch (const CgNotConverged& e) {
    EXPECT_EQ(e.stats.iterations, 5);
    EXPECT_EQ(e.stats.history.size(), 5u);
    EXPECT_FALSE(e.stats.converged);
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos);
  }
}
