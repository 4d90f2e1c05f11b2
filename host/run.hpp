// host/run.hpp -- running a case: set-up shared by all experiments, dispatch by kind, summary.json.
#pragma once

#include <string>

#include "case.hpp"
#include "cakeflow/coupling_kernels.hpp"
#include "dem.hpp"
#include "fluid.hpp"
#include "json.hpp"

namespace cakeflow {

struct RunOptions {
  std::string out_dir = "out";
  int threads = 0;          // 0: OpenMP default
  bool quiet = false;       // no progress bar
  bool force = false;       // run even if dt violates the stability criterion
  std::string restart;      // checkpoint file to resume from (packing)
};

// What an experiment hands back: its kind-specific summary keys and the cost of the run.
struct ExperimentResult {
  JsonObject summary;
  long n_particles = 0;
  long steps = 0;
  double sim_time = 0.0;
  long particle_steps = 0;
};

// Box, walls, contact table, dt, gravity and skin of a case (no particles yet).
void setup_dem(const Case& c, DemSystem& dem);
// Refuses dt > 0.4 min(t_Ray, t_Hertz) (Eqs. 2.68-2.70) unless forced; throws CaseError.
void check_time_step(const Case& c, double v_max, bool force);

ExperimentResult run_collision(const Case& c, const RunOptions& opt);
ExperimentResult run_packing(const Case& c, const RunOptions& opt);
ExperimentResult run_fixed_bed(const Case& c, const RunOptions& opt);
ExperimentResult run_settling(const Case& c, const RunOptions& opt);
ExperimentResult run_collision_liquid(const Case& c, const RunOptions& opt);
ExperimentResult run_suspension(const Case& c, const RunOptions& opt);
ExperimentResult run_consolidation(const Case& c, const RunOptions& opt);
// The first stage of fixed_bed (bed.source = "packing") and consolidation: the case as a dry
// packing (no fluid, no lubrication, restitution_model "constant" with the dry e_n).
Case dry_pour_case(const Case& c);
// The fluid of a case: the grid of domain.cell_size (Case::fluid_cells), [fluid] properties, the
// CG options, gravity, and the z boundaries given; with `hydrostatic` the pressure starts from the
// hydrostatic field of a column whose top face is at p = 0 (a top outlet).
FluidSolver make_fluid(const Case& c, ZBoundary bottom, ZBoundary top, bool hydrostatic);
// DIR/fluid.h5 + DIR/fluid.xdmf: pressure, void fraction, drag coefficient and the cell-centred
// velocity of the fluid's current state.
void write_fluid_output(const std::string& dir, double time, FluidSolver& fluid);
// The drag closure and fluid properties of a case ([drag], [fluid]).
DragParams drag_params(const Case& c);

// Measures a bed written by another code (LIGGGHTS `dump custom ... id type x y z radius ...`)
// with the same metrics as a packing run: the case gives the box and walls. Throws CaseError.
JsonObject measure_liggghts_dump(const Case& c, const std::string& dump_file);

// Loads nothing itself: runs `c`, writes DIR/summary.json atomically, returns the summary text.
std::string run_case(const Case& c, const RunOptions& opt);

}  // namespace cakeflow
