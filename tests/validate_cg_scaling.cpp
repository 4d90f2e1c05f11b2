// Issue 3, acceptance (f): CG iteration counts to 1e-8 relative residual on 32^3, 64^3 and 128^3
// for the Jacobi and the multigrid preconditioner, on the operator of a filter cake: the lower 40 %
// of the column is a packed bed of 250 um spheres in ethanol (eps 0.40 +- 0.03, Beetstra drag),
// clear liquid above; inlet on top, pressure outlet at the bottom (Table 4.1, consolidation). The
// domain is a fixed 6 mm cube, so refining the grid makes the bed-to-liquid contrast of K sharper
// and the problem harder, as in real runs. Writes the table to ARGV[1] (markdown) and fails if the
// multigrid count grows by 30 % or more per refinement (the acceptance bound).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "fluid.hpp"
#include "cakeflow/laws/drag.hpp"

using namespace cakeflow;

namespace {

struct Result {
  int n = 0, iterations = 0;
  double seconds = 0.0, residual = 0.0;
};

Result run(int n, Preconditioner pc)
{
  FluidGrid g;
  g.nx = g.ny = g.nz = n;
  for (double& h : g.h) h = 6e-3 / n;
  g.bottom = ZBoundary::Outlet;
  g.top = ZBoundary::Inlet;
  FluidProps pr;
  pr.rho = 789.0;
  pr.mu = 1.1e-3;
  CgOptions o;
  o.precond = pc;
  o.tolerance = 1e-8;
  o.max_iterations = 20000;
  FluidSolver fs(g, pr, o);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> noise(-0.03, 0.03);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Index c = g.cell(i, j, k);
        const bool bed = (k + 0.5) / n < 0.4;
        fs.eps[c] = bed ? 0.40 + noise(rng) : 1.0;
        fs.beta[c] =
            bed ? (1.0 - fs.eps[c]) * drag::beetstra_mono(fs.eps[c], 250e-6, pr.mu, pr.rho, 2.5e-3)
                : 0.0;
      }
  std::vector<double> kx(g.ncell()), ky(g.ncell()), kz(g.nzface());
  const double dt = 5e-5;
  kernels::poisson_face_coefficients(fs.view(), pr, dt, kx.data(), ky.data(), kz.data());
  PressureSolver& s = fs.pressure();
  s.set_operator(g, kx.data(), ky.data(), kz.data(), o);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> b(g.ncell()), x(g.ncell(), 0.0);
  for (double& v : b) v = u(rng);
  const auto t0 = std::chrono::steady_clock::now();
  const CgStats st = s.solve(b.data(), x.data());
  const auto t1 = std::chrono::steady_clock::now();
  Result r;
  r.n = n;
  r.iterations = st.iterations;
  r.residual = st.relative_residual;
  r.seconds = std::chrono::duration<double>(t1 - t0).count();
  return r;
}

}  // namespace

int main(int argc, char** argv)
{
  const std::string out = argc > 1 ? argv[1] : "cg_scaling.md";
  std::vector<Result> jac, mg;
  for (int n : {32, 64, 128}) {
    jac.push_back(run(n, Preconditioner::Jacobi));
    mg.push_back(run(n, Preconditioner::Multigrid));
    std::printf("%4d^3  Jacobi %5d it %8.2f s   multigrid %3d it %7.2f s\n", n,
                jac.back().iterations, jac.back().seconds, mg.back().iterations, mg.back().seconds);
    std::fflush(stdout);
  }
  std::ofstream f(out);
  f << "| grid | Jacobi-PCG iterations | time [s] | MG-PCG iterations | time [s] |\n"
       "|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < mg.size(); ++i)
    f << "| " << mg[i].n << "^3 | " << jac[i].iterations << " | " << jac[i].seconds << " | "
      << mg[i].iterations << " | " << mg[i].seconds << " |\n";
  bool ok = true;
  for (std::size_t i = 1; i < mg.size(); ++i) {
    const double growth = double(mg[i].iterations) / mg[i - 1].iterations - 1.0;
    std::printf("multigrid growth %d^3 -> %d^3: %+.1f %%\n", mg[i - 1].n, mg[i].n, 100.0 * growth);
    if (growth >= 0.30) ok = false;
  }
  std::printf("table written to %s\n", out.c_str());
  if (!ok) std::printf("FAIL: multigrid iteration count grows by 30 %% or more per refinement\n");
  return ok ? 0 : 1;
}
