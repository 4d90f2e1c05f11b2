// cakeflow/fluid.hpp -- the host-side fluid solver: owns the MAC-grid fields and advances Model A
// by one projection step (sec. 2.3, 2.7; DESIGN sec. 4). The pressure step is a matrix-free
// preconditioned conjugate-gradient solve (host/projection.cpp).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cakeflow/fluid_kernels.hpp"
#include "cakeflow/grid.hpp"

namespace cakeflow {

enum class Preconditioner { Jacobi, Multigrid };

struct CgOptions {
  Preconditioner precond = Preconditioner::Multigrid;
  double tolerance = 1e-10;  // on ||r|| / ||b||
  int max_iterations = 1000;
  int pre_smooth = 2, post_smooth = 2;  // smoothing sweeps per V-cycle level (red-black Gauss-Seidel)
  int coarse_sweeps = 30;               // symmetric sweep pairs on the coarsest level
  int slabs = 0;  // Jacobi path: z slabs of the one-pass CG (0: one per thread); results do not depend on it
};

struct CgStats {
  int iterations = 0;
  double relative_residual = 0.0;
  bool converged = false;
  std::vector<double> history;  // ||r|| / ||b|| after each iteration
};

// CG that did not reach its tolerance: the run stops with the residual history (issue 3).
class CgNotConverged : public std::runtime_error {
 public:
  CgNotConverged(const std::string& what, CgStats s) : std::runtime_error(what), stats(std::move(s)) {}
  CgStats stats;
};

// Matrix-free PCG on a 7-point stencil with a Jacobi or geometric-multigrid (V-cycle) preconditioner.
class PressureSolver {
 public:
  // Sets the operator -div(K grad .) from face coefficients K (kernels::poisson_face_coefficients)
  // and builds the multigrid hierarchy.
  void set_operator(const FluidGrid& g, const double* kx, const double* ky, const double* kz,
                    const CgOptions& opt);
  // Solves A x = b from the initial guess in x. Throws CgNotConverged.
  CgStats solve(const double* b, double* x);
  // The physical operator of the finest level (for tests and benchmarks).
  StencilView stencil() const { return level_view(0); }
  StencilView scaled_stencil() const;
  int levels() const { return static_cast<int>(levels_.size()); }
  const CgOptions& options() const { return opt_; }
  // True when the operator has a null space (no outlet face): solutions are fixed to zero mean.
  bool singular() const { return singular_; }

 private:
  struct Level {
    FluidGrid g;
    int f[3] = {1, 1, 1};  // coarsening factors from the level above to this one
    bool rb = true;        // red-black smoothing possible (even counts along periodic axes)
    std::vector<double> ax, ay, az, diag, x, b, r;
  };
  StencilView level_view(int l) const;
  void vcycle(int l);
  double sum_blocks(const std::vector<double>& blocks, Index n) const;
  void remove_mean(Index n, double* x);
  CgStats solve_jacobi(const double* b, double* x);
  CgStats solve_multigrid(const double* b, double* x);

  CgOptions opt_;
  bool singular_ = false;
  std::vector<Level> levels_;
  std::vector<double> sx_, sy_, sz_, sqrt_d_;  // Jacobi-scaled operator
  std::vector<double> r_, z_, p0_, p1_, q_, blocks_;
  std::vector<double> pub_, scratch_, plane_sums_;  // one-pass CG (kernels/pressure_cg.cpp)
};

// Model A fluid on one MAC grid. Fields are public so the coupling (and tests) can fill eps, beta,
// the mean particle velocity and explicit forces; step() advances u, v, w, p by dt.
class FluidSolver {
 public:
  FluidSolver(const FluidGrid& g, const FluidProps& props, const CgOptions& cg);

  FluidGrid grid;
  FluidProps props;
  std::vector<double> u, v, w, p;                // face velocities, cell pressure
  std::vector<double> eps, eps_old, beta;        // cell fields (eps_old: at the previous step)
  std::vector<double> upx, upy, upz, fx, fy, fz;  // mean particle velocity, explicit forces

  // One projection step of length dt: predictor (Eq. 2.75 split), pressure solve, correction.
  // eps holds the void fraction at the end of the step, eps_old at its start. Throws
  // CgNotConverged if the pressure solve fails.
  const CgStats& step(double dt);
  // Largest stable dt: advective CFL (Eq. 2.66) with Courant number `courant`, and the explicit
  // viscous limit.
  double stable_dt(double courant = 0.5) const;
  // The same limit before a run, at `margin` x the interstitial speed U / eps of a superficial
  // speed U through a void fraction eps on every axis (Eq. 2.66), and the explicit viscous limit.
  double stable_dt_at(double courant, double superficial_speed, double void_fraction, double margin) const;
  // The explicit viscous limit alone: dt nu sum(2/h^2) <= kViscousSafety.
  double viscous_dt() const;
  // Eq. 2.66 safety factors: the CFL rates of the three axes are bounded by kCflAxes x the largest;
  // the explicit viscous step keeps kViscousSafety of its limit.
  static constexpr double kCflAxes = 3.0;
  static constexpr double kViscousSafety = 0.8;
  // Divergence residual of the current velocity, ||div(eps u) + d eps/dt||_2, for dt.
  double continuity_norm(double dt) const;
  // Norm of the same quantity for the predicted velocity of the last step (before projection).
  double last_predictor_divergence() const { return pre_div_; }
  const CgStats& last_cg() const { return cg_stats_; }
  double max_speed() const;
  FluidView view();
  PressureSolver& pressure() { return solver_; }

 private:
  PressureSolver solver_;
  CgOptions cg_opt_;
  CgStats cg_stats_;
  double pre_div_ = 0.0;
  std::vector<double> us_, vs_, ws_, kx_, ky_, kz_, rhs_;
};

}  // namespace cakeflow
