// host/coupling.hpp -- the two-way DEM-CFD coupling schedule (sec. 2.3, 2.5, 2.6; DESIGN sec. 4).
//
// One coupling interval = one fluid step of length N_c dt (Eq. 2.65):
//  1. sort the particles by fluid cell and deposit their volume (29-point divided method,
//     Eqs. 2.71-2.73) -> eps^{n+1};
//  2. sample the fluid at the particles, evaluate each particle's drag coefficient, and deposit
//     sum beta_p and sum beta_p v_p -> the implicit coefficient and the mean particle velocity of
//     each cell (Eq. 2.75 split);
//  3. advance the fluid (FluidSolver::step);
//  4. sample the new fluid (velocity, void fraction, <d>, grad p - div tau) at the particles and
//     freeze it for the N_c DEM steps that follow, whose closing contact passes add the drag
//     (re-evaluated at every DEM step, DemSystem::fluid_forces) and the pressure / stress force
//     (Eqs. 2.8-2.10).
// The fluid receives -sum(drag) through the same coefficients the particles use.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "body_coupling.hpp"
#include "cakeflow/coupling_kernels.hpp"
#include "dem.hpp"
#include "fluid.hpp"

namespace cakeflow {

class Coupling {
 public:
  Coupling(DemSystem& dem, FluidSolver& fluid, const DragParams& drag);
  ~Coupling();
  Coupling(const Coupling&) = delete;
  Coupling& operator=(const Coupling&) = delete;

  // Steps 1-4 above for a fluid step dt_f; call before the N_c DEM steps of the interval.
  void fluid_step(double dt_f);
  // Steps 1-2 only (void fraction and drag coefficients), e.g. before the first fluid step.
  void deposit();
  // Step 4 only: sample the current fluid at the particles.
  void sample();

  DragParams drag;
  // drag.model = "lu_wei_wei": the law's constants and the deposited volumes (host/body_coupling.hpp);
  // set by Simulation::add_fluid, in place of the sphere drag kernel.
  std::unique_ptr<BodyCoupling> bodies;
  bool linear_weights = true;  // fluid.void_fraction = "divided_linear" (default) or "divided"
  // Per-particle state by id (see ParticleFluidView).
  std::vector<double> ux, uy, uz, eps, dmean, fx, fy, fz, beta;
  // The self-induced velocity correction by id (drag.self_induced; kernels::correct_self_induced):
  // u* above are the sampled liquid plus these, the estimate of the undisturbed liquid.
  std::vector<double> self_u[3];
  // ... and the particle's own volume taken out of the eps its law sees: eps above is the sampled
  // void fraction plus this (w phi_own; 0 in a bed).
  std::vector<double> self_eps;
  // Per-cell deposition results.
  std::vector<double> solid, mass, mass_over_d, cell_dmean, beta_v[3], beta_sum;
  // The per-particle state as kernels see it (device addresses outside a HostScope in an offload
  // run, host ones inside it).
  ParticleFluidView particle_view();
  // Copies the per-particle state to the device after a host-side change (a particle source calls
  // it); a no-op without a device. Counted (syncs()).
  void to_device();
  // Device path: copies the per-particle state (u*, eps, <d>, f*, beta, the self-induced
  // corrections) down if the device holds newer values; call before reading them on the host.
  // Counted (syncs()). A no-op on the host path.
  void sync_host() const;
  // The coupling's kernels run on the device: an offload device is in use and the DEM's particles
  // are resident there (DemSystem::resident()); else on the host copies as in a host build.
  bool on_device() const;
  struct SyncCounts {
    long samples_down = 0;  // sync_host copies
    long samples_up = 0;    // to_device copies
  };
  const SyncCounts& syncs() const { return syncs_; }
  // Total drag force on the particles at the current state [N] (diagnostic, host sum by id order).
  void total_fluid_force(double out[3]);

 private:
  void sort_by_cell();
  void correct_self_induced();
  void drag_coefficients();  // pf.beta by the case's law
  // cell_fields, sample_fluid, the self-induced correction and the drag coefficients at f.
  void sample_and_drag(const FluidView& f);
  // The arrays kernels use, by their device addresses (host ones on the host path).
  template <class T>
  static T* dev(std::vector<T>& a)
  {
    return device::device_ptr(a.data());
  }
  // Every array the coupling's kernels touch, entered (true) or released on the device.
  void map_arrays(bool enter);
  DemSystem& dem_;
  FluidSolver& fluid_;
  std::vector<int> cell_of_;
  std::vector<Index> cell_start_, order_, sort_scratch_;
  std::vector<double> cux_, cuy_, cuz_, gpx_, gpy_, gpz_;
  double r_max_ = 0.0;  // the largest particle radius (the deposition's colour blocks)
  bool first_ = true;
  mutable bool host_stale_ = false;  // the device holds newer per-particle state
  mutable SyncCounts syncs_;
};

}  // namespace cakeflow
