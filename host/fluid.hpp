// host/fluid.hpp -- the host-side fluid solver (host/fluid.cpp): owns the MAC-grid fields and
// advances Model A by one projection step (sec. 2.3, 2.7; DESIGN sec. 4). The pressure step is a
// matrix-free preconditioned conjugate-gradient solve (host/projection.hpp).
//
// Device path (use_device; the Coupling turns it on with CAKEFLOW_DEVICE=gpu in an offload build):
// from the first step every field and scratch array is resident on the device and step() runs its
// kernels in target regions there. The fields the deposition writes (eps, eps_old, beta, upx, upy,
// upz, fx, fy, fz: the inputs) are copied up at the start of a step, unless the coupling wrote them
// on the device (inputs_written_on_device); the host reads any field only after sync_host(), which
// copies down what the device has newer. Every such copy is counted (syncs()).
#pragma once

#include <vector>

#include "cakeflow/fluid_kernels.hpp"
#include "cakeflow/grid.hpp"
#include "projection.hpp"

namespace cakeflow {

// Why the host copied fluid fields from the device.
enum class FluidSync { Coupling = 0, Output = 1, Check = 2 };

// The host <-> device copies of fluid data of one FluidSolver (device path only; all 0 on the host).
struct FluidSyncCounts {
  long map = 0;         // target enter data of every array (the first step)
  long inputs_up = 0;   // the inputs up (host-written), or u, v, w, p after a host step
  long down[3] = {};    // u, v, w, p and the device-written inputs down, by FluidSync
  long reductions = 0;  // block partials of a reduction down (CG inner products, the checks)
};

// Model A fluid on one MAC grid. Fields are public so the coupling (and tests) can fill eps, beta,
// the mean particle velocity and explicit forces; step() advances u, v, w, p by dt.
class FluidSolver {
 public:
  FluidSolver(const FluidGrid& g, const FluidProps& props, const CgOptions& cg);
  ~FluidSolver();
  FluidSolver(FluidSolver&&) = default;
  FluidSolver(const FluidSolver&) = default;
  FluidSolver& operator=(const FluidSolver&) = delete;
  FluidSolver& operator=(FluidSolver&&) = delete;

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

  // The device path (see the top of this file); a no-op without a device (device::present()).
  void use_device();
  // The fields are resident on the device (from the first step on) and kernels called now run there.
  bool on_device() const { return use_device_ && !mirror_.empty() && device::active(); }
  // Copies u, v, w, p and the inputs to the host where the device holds newer ones (counted under
  // `why`).
  void sync_host(FluidSync why) const;
  // Device path: maps every array (with its host values) on the first call, later brings the
  // device's u, v, w, p up to date after a host step; returns true when it mapped. A no-op (false)
  // on the host path.
  bool make_resident();
  // The coupling wrote this step's inputs on the device (the host's copies are behind), or the
  // host wrote them (copied up at the next step; call after sync_host).
  void inputs_written_on_device();
  void inputs_written_on_host();
  // The fields by their device addresses (make_resident first); kernels called now run there.
  FluidView device_view();
  const FluidSyncCounts& syncs() const { return syncs_; }
  // Device path: true if a field has a non-finite entry or a face speed above limit h / dt_f (the
  // test of check_fluid, host/guards.cpp), from per-block flags; the fields stay on the device.
  bool fields_flagged(double dt_f, double limit) const;

 private:
  PressureSolver solver_;
  CgOptions cg_opt_;
  CgStats cg_stats_;
  double pre_div_ = 0.0;
  std::vector<double> us_, vs_, ws_, kx_, ky_, kz_, rhs_;
  // Device path.
  std::vector<std::vector<double>*> fields();  // u, v, w, p
  std::vector<std::vector<double>*> inputs();  // eps .. fz (see the top of this file)
  double* dev(std::vector<double>& a) const;
  double blocks_max(const std::vector<double>& a, double h) const;
  const CgStats& step_device(double dt);
  bool use_device_ = false;
  mutable bool host_stale_ = false;         // the device holds newer u, v, w, p
  mutable bool inputs_host_stale_ = false;  // ... and newer inputs (written there)
  bool inputs_on_device_ = false;           // this step's inputs are current on the device
  bool device_fields_stale_ = false;        // the host holds newer u, v, w, p (a host step)
  mutable FluidSyncCounts syncs_;
  mutable std::vector<double> red_;  // reduction block partials (resident)
  DeviceMirror mirror_;              // last: released before the arrays
};

}  // namespace cakeflow
