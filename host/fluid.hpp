// host/fluid.hpp -- the host-side fluid solver (host/fluid.cpp): owns the MAC-grid fields and
// advances Model A by one projection step (sec. 2.3, 2.7; DESIGN sec. 4). The pressure step is a
// matrix-free preconditioned conjugate-gradient solve (host/projection.hpp).
#pragma once

#include <vector>

#include "cakeflow/fluid_kernels.hpp"
#include "cakeflow/grid.hpp"
#include "projection.hpp"

namespace cakeflow {

// Model A fluid on one MAC grid. Fields are public so the coupling (and tests) can fill eps, beta,
// the mean particle velocity and explicit forces; step() advances u, v, w, p by dt.
class FluidSolver {
 public:
  FluidSolver(const FluidGrid& g, const FluidProps& props, const CgOptions& cg);

  FluidGrid grid;
  FluidProps props;
  std::vector<double> u, v, w, p;                 // face velocities, cell pressure
  std::vector<double> eps, eps_old, beta;         // cell fields (eps_old: at the previous step)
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
  double stable_dt_at(double courant, double superficial_speed, double void_fraction,
                      double margin) const;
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
