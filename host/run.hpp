// host/run.hpp -- running a case: options, what an experiment returns, dispatch by kind (the table
// in run.cpp), summary.json.
#pragma once

#include <string>

#include "case.hpp"
#include "fluid.hpp"
#include "json.hpp"

namespace cakeflow {

namespace io {
class FileSet;
}
struct GuardRecord;  // host/guards.hpp

struct RunOptions {
  std::string out_dir = "out";
  int threads = 0;      // 0: OpenMP default
  bool quiet = false;   // no progress bar
  bool force = false;   // run even if dt violates the stability criterion
  std::string restart;  // checkpoint file to resume from (packing)
  // The result set of DIR (run_case's): an experiment adds its finished files to it instead of
  // renaming them into place, and run_case commits them together with summary.json. Null (a
  // test or a stage calling an experiment directly): the experiment makes its files visible itself.
  io::FileSet* files = nullptr;
  // The bed pour of fixed_bed / consolidation: a restart at or past time.end reuses the bed as it
  // is (0 steps) instead of being refused.
  bool stage = false;
  // Where the run-time guards record what they saw (run_case sets it; null: each Simulation its own).
  GuardRecord* guards = nullptr;
};

// What an experiment hands back: its kind-specific summary keys and the cost of the run.
struct ExperimentResult {
  JsonObject summary;
  long n_particles = 0;
  long steps = 0;
  double sim_time = 0.0;
  long particle_steps = 0;
};

// DIR/fluid.h5 + DIR/fluid.xdmf: pressure, void fraction, drag coefficient and the cell-centred
// velocity of the fluid's current state.
// With a FileSet they are staged in it (see RunOptions::files).
void write_fluid_output(const std::string& dir, double time, FluidSolver& fluid,
                        io::FileSet* set = nullptr);

// Measures a bed written by another code (LIGGGHTS `dump custom ... id type x y z radius ...`)
// with the same metrics as a packing run: the case gives the box and walls. Throws CaseError.
JsonObject measure_liggghts_dump(const Case& c, const std::string& dump_file);

// The experiments, one per case kind (host/experiment_*.cpp); run_case picks one from the table in
// run.cpp by kind and medium (a collision in liquid is its own experiment).
using ExperimentFn = ExperimentResult (*)(const Case&, const RunOptions&);
ExperimentResult run_collision(const Case& c, const RunOptions& opt);
ExperimentResult run_collision_liquid(const Case& c, const RunOptions& opt);
ExperimentResult run_settling(const Case& c, const RunOptions& opt);
ExperimentResult run_packing(const Case& c, const RunOptions& opt);
ExperimentResult run_fixed_bed(const Case& c, const RunOptions& opt);
ExperimentResult run_consolidation(const Case& c, const RunOptions& opt);
ExperimentResult run_suspension(const Case& c, const RunOptions& opt);

// Loads nothing itself: runs `c`, writes DIR/summary.json atomically, returns the summary text.
std::string run_case(const Case& c, const RunOptions& opt);

}  // namespace cakeflow
