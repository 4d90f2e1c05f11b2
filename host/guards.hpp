// host/guards.hpp -- the run-time guards (host/guards.cpp): a numerical blow-up stops the run with a
// NumericalError (exit code 3) naming the particle or fluid cell, the quantity, the step and the
// time, before anything non-finite reaches an output; a contact overlap beyond the range of the
// Hertz law (Eq. 2.39) is a warning, given once per run on stderr and recorded in summary.json.
//
// Simulation::run calls check_particles and check_overlap at the end of every batch (every series
// row, check, snapshot and checkpoint of an experiment is one), and check_spin_damping there at
// most once per kSpinDampingCheckInterval; Simulation::fluid_step calls check_fluid after every
// fluid step. --force switches none of them off, except that check_spin_damping then only records.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "cakeflow/kernels.hpp"
#include "cakeflow/params.hpp"
#include "particles.hpp"

namespace cakeflow {

class FluidSolver;

// The run produced a non-finite or unphysical state (exit code 3).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Hertz (Eq. 2.39) is a small-strain law: above an overlap of 2 % of the smaller diameter (the
// reference's rule of thumb, sec. 4.3.3.2) a run is warned once.
constexpr double kOverlapWarnRatio = 0.02;
// At an overlap of a whole diameter two equal spheres' centres coincide (or a sphere is through a
// wall): the contact normal is meaningless and the run is stopped.
constexpr double kOverlapStopRatio = 1.0;
// Explicit advection is unstable when the fluid crosses more than a cell per fluid step: a face
// speed |u| dt_f / h above this stops the run (an unforced run stays below courant / kCflAxes).
constexpr double kFluidCourantStop = 1.0;

// The largest overlap of a state: delta / d, d the smaller diameter of the pair (a wall: the
// particle's own); `a` the particle's id, `b` the partner's id or wall_partner_id(w).
struct Overlap {
  double ratio = 0.0;
  Id a = -1, b = -1;
};

// The explicit step damps a spin stably only while rate * dt < 2, the rate of
// kernels::spin_damping_rate (the tangential dashpots of a particle's contacts, Eq. 2.49, at their
// present overlaps: gamma_t ~ delta^(1/4), so a heavily loaded bed can cross it at a time.dt that
// the impact-based check of Eqs. 2.68-2.70 allows). Beyond it the spins ring, the contacts slip
// and a bed compacts as if shaken (docs/validation.md, consolidation study and dry packing).
constexpr double kSpinDampingStop = 2.0;
// Simulation::check_particles evaluates it at the batch ends (every series row, check, snapshot,
// checkpoint or fluid step of an experiment), at most once per this many seconds of simulated
// time: a sampled maximum, as the overlap's, at a cost of one contact pass per evaluation.
constexpr double kSpinDampingCheckInterval = 1e-4;

// What the guards saw over a run (summary.json: overlap_warning, peak_overlap_ratio,
// peak_spin_damping_dt).
struct GuardRecord {
  double peak_overlap_ratio = 0.0;
  double peak_overlap_time = 0.0;
  bool overlap_warning = false;  // warned on stderr (once)
  // The largest spin_damping_rate x time.dt seen at the checks, the time and the particle's id.
  double peak_spin_damping_dt = 0.0;
  double peak_spin_damping_time = 0.0;
  Id peak_spin_damping_id = -1;
};

// Throws NumericalError for the first particle (array order) with a non-finite position,
// velocity, angular velocity, force or torque, or outside the box: on a non-periodic axis its
// centre beyond a wall by more than its radius (through the wall), or beyond a face of the box
// that has no wall (it left the domain). Periodic axes have no bound.
void check_particles(const ParticleSoA& p, const Box& box, const WallSet& walls, long step,
                     double t);
// The largest overlap over the pairs of the half neighbour list `nb` (which holds every touching
// pair) and the walls. The particles must be finite (check_particles first).
Overlap largest_overlap(const ParticleSoA& p, const NeighborView& nb, const Box& box,
                        const WallSet& walls);
// Records `o` in `rec`; above kOverlapStopRatio throws NumericalError, above kOverlapWarnRatio
// warns on stderr the first time in `rec`.
void check_overlap(const Overlap& o, GuardRecord& rec, long step, double t);
// `rate` the kernels::spin_damping_rate of every particle of `p`: records the largest rate x dt in
// `rec`; at kSpinDampingStop or above throws NumericalError naming the particle, its rate and the
// time.dt that would be stable, unless `force` (then it is only recorded).
void check_spin_damping(const std::vector<double>& rate, const ParticleSoA& p, double dt,
                        GuardRecord& rec, bool force, long step, double t);
// Throws NumericalError for the first fluid cell or face (k, j, i order) with a non-finite
// pressure, void fraction, drag coefficient or velocity (every field of DIR/fluid.h5), or a face
// speed above kFluidCourantStop h / dt_f.
void check_fluid(const FluidSolver& f, double dt_f, long step, double t);

// "run stopped at step S, t = T s: " -- the opening of every NumericalError message.
std::string blowup_prefix(long step, double t);

}  // namespace cakeflow
