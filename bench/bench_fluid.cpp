// Pressure CG throughput (issue 3): the matrix-free PCG of host/projection.cpp against
// Eigen::ConjugateGradient on the same assembled operator, plus a STREAM triad as the bandwidth
// reference of the machine. One executable run gives all numbers (see docs/performance.md).
//
// The operator is the filter-cake problem of tests/validate_cg_scaling.cpp: n^3 cells in a fixed
// 6 mm cube, pressure outlet at the bottom, inlet on top, the lower 40 % a packed bed of 250 um
// spheres in ethanol (eps 0.40 +- 0.03, Beetstra drag), clear liquid above, dt = 5e-5 s.
//
// Per-iteration cost: each solve runs a fixed number of iterations (tolerance 1e-30 is never
// reached; the solver stops at max_iterations and reports it), from x = 0 every repetition. The
// time per iteration includes each solve's set-up (initial residual, a few vector passes),
// amortized over the iterations, for both solvers alike.
//
// items    = cell-updates (cells x CG iterations)
// bytes    = streamed bytes per cell (row) per iteration as counted below, times cells x iterations
//            (Google Benchmark prints bytes_per_second in binary units: Gi/s = 2^30 B/s)
#include <benchmark/benchmark.h>

#include <omp.h>

#include <Eigen/IterativeLinearSolvers>

#include <chrono>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "fluid.hpp"
#include "cakeflow/laws/drag.hpp"
#include "../tests/fluid_reference.hpp"

using namespace cakeflow;

namespace {

constexpr double kDt = 5e-5;
constexpr int kFixedIterations = 50;    // Jacobi-PCG and Eigen CG per solve
constexpr int kFixedIterationsMg = 10;  // MG-PCG per solve (well above 1e-16 after 10)

// The bed operator of validate_cg_scaling.cpp, built once per grid size.
struct Problem {
  FluidGrid g;
  FluidProps props;
  std::vector<double> eps, beta, kx, ky, kz, b;
};

const Problem& problem(int n)
{
  static std::map<int, std::unique_ptr<Problem>> cache;
  auto& slot = cache[n];
  if (slot) return *slot;
  auto P = std::make_unique<Problem>();
  FluidGrid& g = P->g;
  g.nx = g.ny = g.nz = n;
  for (double& h : g.h) h = 6e-3 / n;
  g.bottom = ZBoundary::Outlet;
  g.top = ZBoundary::Inlet;
  P->props.rho = 789.0;
  P->props.mu = 1.1e-3;
  FluidSolver fs(g, P->props, CgOptions{});
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> noise(-0.03, 0.03);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Index c = g.cell(i, j, k);
        const bool bed = (k + 0.5) / n < 0.4;
        fs.eps[c] = bed ? 0.40 + noise(rng) : 1.0;
        fs.beta[c] = bed ? (1.0 - fs.eps[c]) * drag::beetstra_mono(fs.eps[c], 250e-6, P->props.mu,
                                                                   P->props.rho, 2.5e-3)
                         : 0.0;
      }
  P->kx.assign(g.ncell(), 0.0);
  P->ky.assign(g.ncell(), 0.0);
  P->kz.assign(g.nzface(), 0.0);
  kernels::poisson_face_coefficients(fs.view(), P->props, kDt, P->kx.data(), P->ky.data(),
                                     P->kz.data());
  P->eps = fs.eps;
  P->beta = fs.beta;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  P->b.resize(g.ncell());
  for (double& v : P->b) v = u(rng);
  slot = std::move(P);
  return *slot;
}

// Streamed bytes per iteration of the matrix-free Jacobi path (PressureSolver::solve_jacobi: CG on
// the unit-diagonal scaled operator, one pass per iteration, kernels/pressure_cg.cpp; no diagonal
// array is read):
//   r and p:            read and written once (32 B/cell)
//   y:                  read and written every second iteration (8 B/cell on average)
//   face weights:       sx, sy (8 + 8 B/cell), sz (8 B per z-face, nx ny (nz+1))
// = 56 B/cell + 8 nzface B = 64 B/cell (+ 8 B per z-face of one layer). Both stencil applications
// (A p and A r) read their neighbours from cache; the boundary planes a slab publishes for its
// neighbours (8 planes per slab and pass), the per-solve set-up passes and write-allocate traffic
// are not counted (STREAM does not count the latter either).
double matrix_free_jacobi_bytes(const FluidGrid& g) { return 56.0 * g.ncell() + 8.0 * g.nzface(); }

// Streamed bytes per iteration of Eigen's conjugate_gradient (Eigen 3.4,
// IterativeLinearSolvers/ConjugateGradient.h), CSR RowMajor, int indices, Lower|Upper:
//   tmp = A p:          values 8 B + inner index 4 B per nonzero, outer index 4 B per row (n + 1),
//                       p read 8 B (neighbours from cache), tmp written 8 B per row
//   p.dot(tmp)          16      x += alpha p          24      r -= alpha tmp        24
//   r.squaredNorm()      8      z = invdiag .* r      24      r.dot(z)              16
//   p = z + beta p      24
// = 12 nnz + 4 (n + 1) + 152 n bytes (about 240 B per row at 6.97 nonzeros per row). Every
// statement is its own pass over the vectors: Eigen does not fuse them across statements.
double eigen_cg_bytes(const cftest::SpMat& A)
{
  const double n = static_cast<double>(A.rows());
  return 12.0 * static_cast<double>(A.nonZeros()) + 4.0 * (n + 1.0) + 152.0 * n;
}

void report(benchmark::State& state, double ncell, double bytes_per_iter, long iterations,
            double seconds)
{
  state.SetItemsProcessed(static_cast<int64_t>(ncell * iterations));
  state.SetBytesProcessed(static_cast<int64_t>(bytes_per_iter * iterations));
  state.counters["cg_iterations"] =
      benchmark::Counter(static_cast<double>(iterations) / state.iterations());
  state.counters["ms_per_iteration"] = benchmark::Counter(1e3 * seconds / iterations);
  state.counters["bytes_per_cell_iter"] = benchmark::Counter(bytes_per_iter / ncell);
  state.counters["threads"] = omp_get_max_threads();
}

// Fixed-iteration solve of the matrix-free PCG; returns the iterations done.
int fixed_solve(PressureSolver& s, const double* b, double* x)
{
  try {
    return s.solve(b, x).iterations;
  } catch (const CgNotConverged& e) {
    return e.stats.iterations;
  }
}

void matrix_free_fixed(benchmark::State& state, Preconditioner pc, int iters, bool count_bytes)
{
  const Problem& P = problem(static_cast<int>(state.range(0)));
  CgOptions o;
  o.precond = pc;
  o.tolerance = 1e-30;
  o.max_iterations = iters;
  PressureSolver s;
  s.set_operator(P.g, P.kx.data(), P.ky.data(), P.kz.data(), o);
  std::vector<double> x(P.g.ncell(), 0.0);
  long total = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    std::fill(x.begin(), x.end(), 0.0);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    total += fixed_solve(s, P.b.data(), x.data());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(x.data());
  }
  report(state, static_cast<double>(P.g.ncell()), count_bytes ? matrix_free_jacobi_bytes(P.g) : 0.0,
         total, seconds);
}

void BM_CgMatrixFreeJacobi(benchmark::State& state)
{
  matrix_free_fixed(state, Preconditioner::Jacobi, kFixedIterations, true);
}
// 256^3 (6 arrays of 134 MB) does not fit this machine's caches: the row that measures DRAM efficiency.
BENCHMARK(BM_CgMatrixFreeJacobi)
    ->Arg(64)
    ->Arg(128)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_CgEigenJacobi(benchmark::State& state)
{
  const Problem& P = problem(static_cast<int>(state.range(0)));
  const cftest::SpMat A = cftest::assemble_pressure_operator(P.g, P.eps, P.beta, P.props.rho, kDt);
  // Lower|Upper on a RowMajor matrix: the full matrix in one parallel (OpenMP) CSR product per
  // iteration, Eigen's fastest CG configuration; DiagonalPreconditioner (default) = Jacobi.
  Eigen::ConjugateGradient<cftest::SpMat, Eigen::Lower | Eigen::Upper> cg;
  cg.setMaxIterations(kFixedIterations);
  cg.setTolerance(1e-30);
  cg.compute(A);
  const Eigen::Map<const Eigen::VectorXd> b(P.b.data(), static_cast<Eigen::Index>(P.b.size()));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(b.size());
  long total = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    x = cg.solve(b);  // from x = 0 (Eigen zeroes x inside solve)
    total += static_cast<long>(cg.iterations());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(x.data());
  }
  report(state, static_cast<double>(A.rows()), eigen_cg_bytes(A), total, seconds);
  state.counters["nnz_per_row"] = static_cast<double>(A.nonZeros()) / A.rows();
}
BENCHMARK(BM_CgEigenJacobi)
    ->Arg(64)
    ->Arg(128)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Eigen's default configuration, what `Eigen::ConjugateGradient<Eigen::SparseMatrix<double>>` gives
// a user: column-major storage, Lower (a self-adjoint view: the product is single-threaded).
void BM_CgEigenDefault(benchmark::State& state)
{
  const Problem& P = problem(static_cast<int>(state.range(0)));
  const Eigen::SparseMatrix<double> A =
      cftest::assemble_pressure_operator(P.g, P.eps, P.beta, P.props.rho, kDt);
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>> cg;
  cg.setMaxIterations(kFixedIterations);
  cg.setTolerance(1e-30);
  cg.compute(A);
  const Eigen::Map<const Eigen::VectorXd> b(P.b.data(), static_cast<Eigen::Index>(P.b.size()));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(b.size());
  long total = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    x = cg.solve(b);
    total += static_cast<long>(cg.iterations());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(x.data());
  }
  report(state, static_cast<double>(A.rows()), 0.0, total, seconds);
}
BENCHMARK(BM_CgEigenDefault)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond)->UseRealTime();

// MG-PCG per iteration (one V-cycle + the CG passes); items = cell-updates, no byte count.
void BM_CgMatrixFreeMultigrid(benchmark::State& state)
{
  matrix_free_fixed(state, Preconditioner::Multigrid, kFixedIterationsMg, false);
}
BENCHMARK(BM_CgMatrixFreeMultigrid)
    ->Arg(64)
    ->Arg(128)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// MG-PCG as a whole solve to a relative residual of 1e-8 (the time is the benchmark's time).
void BM_CgMatrixFreeMultigridSolve(benchmark::State& state)
{
  const Problem& P = problem(static_cast<int>(state.range(0)));
  CgOptions o;
  o.precond = Preconditioner::Multigrid;
  o.tolerance = 1e-8;
  o.max_iterations = 1000;
  PressureSolver s;
  s.set_operator(P.g, P.kx.data(), P.ky.data(), P.kz.data(), o);
  std::vector<double> x(P.g.ncell(), 0.0);
  long total = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    std::fill(x.begin(), x.end(), 0.0);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    total += s.solve(P.b.data(), x.data()).iterations;  // throws if it does not converge
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(x.data());
  }
  report(state, static_cast<double>(P.g.ncell()), 0.0, total, seconds);
}
BENCHMARK(BM_CgMatrixFreeMultigridSolve)
    ->Arg(64)
    ->Arg(128)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// STREAM triad a = b + s c over three arrays of range(0) MiB each; bytes = 3 x 8 per element
// (2 reads + 1 write, write-allocate not counted, as STREAM counts). First touch in the same
// static schedule, so each thread's pages are its own.
void BM_StreamTriad(benchmark::State& state)
{
  const Index n = static_cast<Index>(state.range(0)) * (1 << 20) / 8;
  std::unique_ptr<double[]> pa(new double[n]), pb(new double[n]), pc(new double[n]);
  double* __restrict a = pa.get();
  double* __restrict b = pb.get();
  double* __restrict c = pc.get();
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < n; ++i) {
    a[i] = 0.0;
    b[i] = 1.0;
    c[i] = 2.0;
  }
  const double s = 3.0;
  for (auto _ : state) {
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(a[n / 2]);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * n * 24));
  state.counters["MiB_per_array"] = static_cast<double>(state.range(0));
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_StreamTriad)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
