// host/simulation.hpp -- one run built from a Case, and the coupled time loop (sec. 2.3, 2.6, 2.8).
//
// A Simulation owns the DEM system, the fluid and their coupling, and the one coupling schedule:
// the fluid step (time.fluid_dt, default kDefaultCouplingSteps DEM steps) as a whole multiple N_c of
// the DEM step (Eq. 2.65), and its stability (Eq. 2.66, FluidSolver::stable_dt). Its loop is
//
//   every N_c DEM steps: fluid_step(dt_f)   (deposit, fluid step, sample; the runtime Eq. 2.66 check)
//   dem.advance(batch)                      (batches end where the observer wants to look)
//
// Experiments set up their particles and what is special to them, give an Observer (what they
// measure and when they stop) and read the results; none of them writes its own schedule.
#pragma once

#include <functional>
#include <memory>

#include "case.hpp"
#include "cakeflow/coupling_kernels.hpp"
#include "coupling.hpp"
#include "dem.hpp"
#include "fluid.hpp"
#include "guards.hpp"
#include "run.hpp"

namespace cakeflow {

// Eq. 2.65 default: the fluid advances once every this many DEM steps unless time.fluid_dt says.
constexpr long kDefaultCouplingSteps = 100;

// The coupling interval of a case: dt_f and N_c = dt_f / dt (Eq. 2.65).
struct CouplingSchedule {
  double fluid_dt = 0.0;  // s
  long n_c = 0;           // DEM steps per fluid step
};
// time.fluid_dt (default kDefaultCouplingSteps x time.dt); throws CaseError (time.fluid_dt) unless it
// is a whole multiple of time.dt.
CouplingSchedule coupling_schedule(const Case& c);

// Box, walls, contact table, dt, gravity and skin of a case (no particles yet).
void setup_dem(const Case& c, DemSystem& dem);
// Refuses dt > 0.4 min(t_Ray, t_Hertz) (Eqs. 2.68-2.70) unless forced; throws CaseError.
void check_time_step(const Case& c, double v_max, bool force);
// The first stage of fixed_bed (bed.source = "packing") and consolidation: the case as a dry
// packing (no fluid, no lubrication, restitution_model "constant" with the dry e_n).
Case dry_pour_case(const Case& c);
// The fluid of a case: the grid of domain.cell_size (Case::fluid_cells), [fluid] properties, the
// CG options, gravity, and the z boundaries given; with `hydrostatic` the pressure starts from the
// hydrostatic field of a column whose top face is at p = 0 (a top outlet).
FluidSolver make_fluid(const Case& c, ZBoundary bottom, ZBoundary top, bool hydrostatic);
// The drag closure and fluid properties of a case ([drag], [fluid]).
DragParams drag_params(const Case& c);
// Eq. 2.66 before a run: refuses dt_f above FluidSolver::stable_dt_at(courant, superficial_speed,
// void_fraction, margin) (CFL at margin x the interstitial speed, and the explicit viscous limit)
// unless forced; throws CaseError naming time.fluid_dt, with `speed_what` naming the speed.
void check_fluid_step(const Case& c, const FluidSolver& fluid, double dt_f,
                      double superficial_speed, double void_fraction, double margin,
                      const char* speed_what, bool force);

// The step of a fluid marched alone through a frozen bed (fixed_bed, no DEM sub-steps):
// time.fluid_dt, or half the Eq. 2.66 limit of check_fluid_step at the speed given; checked by it.
double frozen_bed_fluid_dt(const Case& c, const FluidSolver& fluid, double superficial_speed,
                           double void_fraction, double margin, const char* speed_what, bool force);

// Eq. 2.66 during a run, on the velocity field the last fluid step produced: throws
// NumericalError naming the time t unless forced (host/guards.hpp check_fluid stops a forced run
// whose fluid crosses more than a cell per step).
void check_fluid_field(const FluidSolver& fluid, double dt_f, double courant, double t, bool force);

// How often a run checks, writes snapshots, checkpoints and series rows, in DEM steps
// (experiment.check_interval, [output]; the series defaults to a tenth of the snapshot interval).
struct Cadence {
  explicit Cadence(const Case& c);
  // DEM steps from step k to the next multiple of any of the four.
  long steps_to_next(long k) const;
  long check = 1, snapshot = 1, checkpoint = 1, series = 1;
};

// What an experiment watches while the loop runs. Every member is optional.
struct Observer {
  // DEM steps from step `k` (DemSystem::steps_done) to the next step the observer wants to see;
  // the loop ends its batch there. Unset: one batch per coupling interval (dry: to the end).
  std::function<long(long k)> steps_to_next;
  // After each batch; true stops the loop.
  std::function<bool()> after_batch;
  // After each fluid step (before the DEM steps of its interval).
  std::function<void()> after_fluid_step;
};

class Simulation {
 public:
  // The DEM system of the case (setup_dem); particles come from the experiment.
  Simulation(const Case& c, const RunOptions& opt);
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // The case's fluid (make_fluid) coupled to the particles, which must be in place (the coupling
  // sizes its arrays by particle id): drag of the case, the void-fraction method of the case.
  FluidSolver& add_fluid(ZBoundary bottom, ZBoundary top, bool hydrostatic);

  // One coupling interval's fluid part: deposit (void fraction, drag coefficients), the fluid's
  // own source (fluid_source), FluidSolver::step, check_fluid (host/guards.hpp), sampling at the
  // particles, the particles' extra source (particle_source); then check_fluid_field.
  void fluid_step();

  // The guards of host/guards.hpp on the particles (synced to the host): finite, in the box, the
  // largest overlap recorded, warned or stopped on; the spin-damping limit (check_spin_damping)
  // at most once per kSpinDampingCheckInterval. Simulation::run calls it after every batch,
  // before the observer looks, so no output ever sees a state it refused.
  void check_particles();
  // What the guards saw: RunOptions::guards (shared by the stages of a run), or this run's own.
  GuardRecord& guard_record() { return opt.guards ? *opt.guards : own_record_; }

  // The loop above from the current state until `duration` seconds after `t_origin` (within half a
  // DEM step) or until the observer stops it; a coupled run steps the fluid whenever the DEM steps
  // since the start of this call are a multiple of N_c. Returns true when the observer stopped it.
  bool run(double t_origin, double duration, const Observer& obs);

  const Case& c;
  const RunOptions& opt;
  DemSystem dem;
  CouplingSchedule schedule;  // of the case (checked when the fluid is added)
  std::unique_ptr<FluidSolver> fluid;
  std::unique_ptr<Coupling> coupling;
  long fluid_steps = 0;  // fluid steps taken by fluid_step()
  // Extra sources of a kind (suspension: the imposed mean pressure gradient on both phases).
  std::function<void()> fluid_source, particle_source;

 private:
  GuardRecord own_record_;
  long last_spin_check_ = -(1L << 40);  // the step of the last spin-damping check
  std::vector<double> spin_rate_;
};

}  // namespace cakeflow
