// host/restart.hpp -- what a checkpoint must agree on with the case that resumes it, and how a
// resumed run takes over the earlier part of its run (docs/cases.md, "Killed runs, checkpoints
// and restarts").
#pragma once

#include <string>

#include "case.hpp"
#include "output.hpp"
#include "run.hpp"

namespace cakeflow {

// The case keys a restart must keep, as "key = value" lines (values at full precision): the kind,
// the seed, the species (names in order, counts, diameter, density, elastic constants), the
// contact capacity, the box (size, periodic axes, walls, gravity), the wall material and every
// interaction (and pair) of the contact law. Everything else (time.end, time.dt, output
// intervals, stop criteria, the medium: fluid.*, drag.*, lubrication.*, the restitution model;
// solver settings, insertion region, ...) may change on a restart.
std::string restart_identity(const Case& c);

// Refuses (CaseError naming the key, exit code 2) a checkpoint whose stored identity differs from
// `c`'s: "CASE: species.particle.diameter: the checkpoint CKPT has 0.00025, the case has 0.0003
// ...". A checkpoint without one (an older cakeflow's) is refused too.
void check_restart_identity(const Case& c, const std::string& checkpoint,
                            const std::string& stored);

// A new run's id (16 hex digits, from std::random_device); a resumed run keeps its checkpoint's.
std::string new_run_id();

// The result file of the run a checkpoint belongs to, for its snapshots before the restart: of
// result.h5.part (a killed run's), result.h5.prev (the same, moved aside by a resume that was
// killed in turn) and result.h5 beside the checkpoint, the one with the checkpoint's run_id that
// has the most snapshots; "" if none. If it lies in `out_dir` and is result.h5.part it is first
// renamed to result.h5.prev (the new run's ResultWriter creates a fresh result.h5.part).
std::string earlier_result(const std::string& checkpoint, const std::string& run_id,
                           const std::string& out_dir);

// The final checkpoint of a run, DIR/checkpoint.h5: staged in opt.files (visible with the rest of
// the result set) or, without one, written in place atomically; with multisphere `bodies` too.
void write_final_checkpoint(const RunOptions& opt, double time, long step, const ParticleSoA& p,
                            const io::CheckpointMeta& meta, const BodySoA* bodies = nullptr);

}  // namespace cakeflow
