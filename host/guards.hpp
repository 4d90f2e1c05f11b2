// host/guards.hpp -- the run-time guards (host/guards.cpp): a numerical blow-up stops the run with a
// NumericalError (exit code 3) naming the particle or fluid cell, the quantity, the step and the
// time, before anything non-finite reaches an output; a contact overlap beyond the range of the
// Hertz law (Eq. 2.39) is a warning, given once per run on stderr and recorded in summary.json.
//
// Simulation::run calls check_particles and check_overlap at the end of every batch (every series
// row, check, snapshot and checkpoint of an experiment is one), Simulation::fluid_step calls
// check_fluid after every fluid step; --force switches none of them off.
#pragma once

#include <stdexcept>
#include <string>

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

// What the guards saw over a run (summary.json: overlap_warning, peak_overlap_ratio).
struct GuardRecord {
  double peak_overlap_ratio = 0.0;
  double peak_overlap_time = 0.0;
  bool overlap_warning = false;  // warned on stderr (once)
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
// Throws NumericalError for the first fluid cell or face (k, j, i order) with a non-finite
// pressure, void fraction, drag coefficient or velocity (every field of DIR/fluid.h5), or a face
// speed above kFluidCourantStop h / dt_f.
void check_fluid(const FluidSolver& f, double dt_f, long step, double t);

// "run stopped at step S, t = T s: " -- the opening of every NumericalError message.
std::string blowup_prefix(long step, double t);

}  // namespace cakeflow
