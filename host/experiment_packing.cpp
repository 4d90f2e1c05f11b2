// host/experiment_packing.cpp -- dry pouring into a periodic box with a bottom wall (sec. 4.3.3):
// insertion at rest (sec. 4.2.2), fall under gravity, run until the kinetic energy has decayed,
// then measure the bed: void fraction from the top-particle height (as the reference does, sec.
// 4.3.1.2), void fraction of a bulk slab, coordination numbers and the largest overlap.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "coupling.hpp"
#include "guards.hpp"
#include "insertion.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "progress.hpp"
#include "restart.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

// Where a run starts: inserted particles at t = 0, or a checkpoint (--restart) with its time,
// step, run id, the series so far and the running values.
struct Start {
  double t0 = 0.0;
  long s0 = 0;
  io::CheckpointMeta meta;
  double state(const char* name) const
  {
    for (const auto& kv : meta.state)
      if (kv.first == name) return kv.second;
    return 0.0;
  }
};

// The largest particle and fluid speeds: over the whole run (a resumed run starts from the
// checkpoint's) and over this process's part of it.
struct Maxima {
  double particle = 0.0, fluid = 0.0, particle_here = 0.0, fluid_here = 0.0;
  void particle_speed(double v)
  {
    particle = std::max(particle, v);
    particle_here = std::max(particle_here, v);
  }
  void fluid_speed(double v)
  {
    fluid = std::max(fluid, v);
    fluid_here = std::max(fluid_here, v);
  }
};

// Particles from the case's insertion, or from a checkpoint (--restart) that was written for the
// same case (restart_identity; else CaseError naming the key) at a time not after time.end.
Start insert_or_restart(const Case& c, const RunOptions& opt, DemSystem& dem)
{
  Start st;
  if (!opt.restart.empty()) {
    try {
      io::read_checkpoint(opt.restart, st.t0, st.s0, dem.particles, &st.meta, &dem.bodies);
    } catch (const std::runtime_error& e) {
      // A bad restart file is bad input (exit code 2), like a bad case file.
      throw CaseError(opt.restart, "--restart", e.what());
    }
    check_restart_identity(c, opt.restart, st.meta.identity);
    // A checkpoint that holds a blown-up state (written by an older cakeflow) is bad input: it
    // would put a non-finite number into the first snapshot of the resumed run.
    try {
      check_particles(dem.particles, dem.box, dem.walls, st.s0, st.t0);
    } catch (const NumericalError& e) {
      throw CaseError(opt.restart, "--restart", std::string("unusable state: ") + e.what());
    }
    // A bed pour (opt.stage) past its end is reused as it is.
    // Equal: a run killed after its last checkpoint, finished with 0 steps.
    if (!opt.stage && c.time.end < st.t0 - 0.5 * c.time.dt) {
      char msg[256];
      std::snprintf(msg, sizeof msg, "%.9g s is before the time of the checkpoint %s (%.9g s)",
                    c.time.end, opt.restart.c_str(), st.t0);
      throw CaseError(c.file, "time.end", msg);
    }
  } else {
    insert_particles(c, dem.box, dem.particles, &dem.bodies);
    st.meta.run_id = new_run_id();
  }
  st.meta.identity = restart_identity(c);
  if (dem.particles.size() == 0)
    throw CaseError(c.file, "species", "the case inserts no particles");
  return st;
}

// A resumed run's result.h5 takes over the run so far: the series rows from the checkpoint and
// the snapshots before the restart time from the earlier result file of the same run (a killed
// run's result.h5.part or a finished result.h5; restart.hpp), so that it describes the whole run.
void take_over_earlier(const RunOptions& opt, const Start& st, const std::string& earlier,
                       io::ResultWriter& out)
{
  out.attribute("run_id", st.meta.run_id);
  if (opt.restart.empty()) return;
  char from[512];
  std::snprintf(from, sizeof from, "%s at t = %.9g s, step %ld", opt.restart.c_str(), st.t0, st.s0);
  out.attribute("restarted_from", from);
  out.preload_series(st.meta.series);
  if (earlier.empty()) {
    std::fprintf(stderr,
                 "cakeflow: restart from %s: no result file of this run beside it; result.h5 "
                 "holds the snapshots from t = %.9g s on\n",
                 opt.restart.c_str(), st.t0);
    return;
  }
  std::string problem;
  const std::size_t k = out.copy_snapshots(earlier, st.t0, problem);
  if (!problem.empty())
    std::fprintf(stderr, "cakeflow: restart: kept %zu snapshots of %s (%s)\n", k, earlier.c_str(),
                 problem.c_str());
  // A killed run's partial file, moved aside by earlier_result, has served.
  if (std::filesystem::path(earlier).filename() == "result.h5.prev")
    std::filesystem::remove(earlier);
}

// The clock at the start; a restart with the dt of the run that wrote the checkpoint takes over
// that run's clock, so that the times match an uninterrupted run's to the bit.
void start_clock(DemSystem& dem, const RunOptions& opt, const Start& st)
{
  dem.set_time(st.t0, st.s0);
  if (!opt.restart.empty() && st.state("clock.dt") == dem.dt) {
    dem.set_clock(st.state("clock.time_origin"), std::lround(st.state("clock.step_origin")), st.s0);
    if (dem.time() != st.t0) dem.set_time(st.t0, st.s0);  // not that run's clock after all
  }
}

// What a checkpoint stores besides the particles (io::CheckpointMeta). The neighbour list is
// rebuilt first, as a run resumed from the checkpoint does: so it continues bit for bit.
io::CheckpointMeta checkpoint_state(DemSystem& dem, const Start& st, const io::ResultWriter& out,
                                    const Maxima& mx)
{
  dem.rebuild_neighbors();
  dem.pack_history();
  io::CheckpointMeta m = st.meta;
  m.state = {{"max_particle_speed", mx.particle},
             {"max_fluid_speed", mx.fluid},
             {"clock.dt", dem.dt},
             {"clock.time_origin", dem.time_origin()},
             {"clock.step_origin", static_cast<double>(dem.step_origin())}};
  m.series = out.series();
  return m;
}

// The void fraction over height (result.h5 /profiles) and in the cake's cells; a dry run's cells
// are those of the grid the case would give the fluid (domain.cell_size, else about 3 d_max). The
// solid of a clump is the union of its sub-spheres (BodyOverlaps).
CakeVoid packing_cake(const Case& c, const DemSystem& dem, const FluidSolver* fluid,
                      const BodyOverlaps& overlaps)
{
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  return cake_void(dem.particles, dem.box, dmax, fluid,
                   c.domain.cell_size > 0 ? c.domain.cell_size : 3.0 * dmax, &overlaps);
}

// The bed's measures (sec. 4.3.1.2: void fraction from the top-particle height; bulk slab;
// coordination) and the run's own.
ExperimentResult packing_summary(Simulation& sim, const std::vector<int>& coord,
                                 const std::vector<double>& ovl, const RunOptions& opt,
                                 const Start& st, bool settled, const StepStats& last_e,
                                 const Maxima& mx, const CakeVoid& cv, const BodyOverlaps& overlaps)
{
  const Case& c = sim.c;
  const DemSystem& dem = sim.dem;
  const ParticleSoA& p = dem.particles;
  const Index n = p.size();
  const FluidSolver* fluid = sim.fluid.get();
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  const BedMetrics m = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax, &overlaps);

  ExperimentResult r;
  r.n_particles = n;
  // The whole run's steps (a resumed run's too); the speed from the steps this process ran.
  r.steps = dem.steps_done();
  r.sim_time = dem.time();
  r.particle_steps = (dem.steps_done() - st.s0) * n;
  if (!opt.restart.empty())
    r.summary.set("restarted_from", JsonObject()
                                        .set("checkpoint", opt.restart)
                                        .set("time", st.t0)
                                        .set("step", st.s0)
                                        .set("steps_run", dem.steps_done() - st.s0)
                                        .set("max_particle_speed", mx.particle_here)
                                        .set("max_fluid_speed", mx.fluid_here));
  r.summary.set("settled", settled)
      .set("kinetic_energy", last_e.ke_trans)
      .set("rotational_energy", last_e.ke_rot)
      .set("bed_height", m.bed_height)
      .set("void_fraction_top", m.void_fraction_top)
      .set("void_fraction_bulk", m.void_fraction_bulk)
      .set("bulk_slab", std::vector<double>{m.slab_lo, m.slab_hi})
      .set("coordination_mean", m.coordination_mean)
      .set("coordination_mean_bulk", m.coordination_mean_bulk)
      .set("coordination_histogram", m.coordination_histogram)
      .set("max_overlap_ratio", m.max_overlap_ratio)
      .set("neighbor_builds", dem.neighbor_builds())
      .set("max_particle_speed", mx.particle);
  if (dem.bodies.size() > 0)  // n_particles counts the sub-spheres, the contact elements
    r.summary.set("n_bodies", static_cast<long>(dem.bodies.size()))
        .set("n_lone_spheres", static_cast<long>(n - dem.bodies.member_offset.back()));
  cake_void_keys(r.summary, cv);
  if (fluid) {
    r.summary.set("max_fluid_speed", mx.fluid)
        .set("fluid_dt", sim.schedule.fluid_dt)
        .set("coupling_interval", sim.schedule.n_c)
        .set("fluid_cells", static_cast<long>(fluid->grid.ncell()))
        .set("drag_model", std::string(name_of(c.drag.model)));
  }
  return r;
}

// The mass of the lone spheres and the bodies (a sub-sphere carries its body's mass for the contact
// law, Eq. 2.44, so it is not summed).
double solid_mass(const DemSystem& dem)
{
  double m = 0.0;
  const ParticleSoA& p = dem.particles;
  for (Index i = 0; i < p.size(); ++i)
    if (p.body[i] < 0) m += p.mass[i];
  for (double im : dem.bodies.inv_mass) m += 1.0 / im;
  return m;
}

}  // namespace

ExperimentResult run_packing(const Case& c, const RunOptions& opt)
{
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  if (!c.domain.bottom_wall)
    throw CaseError(c.file, "domain.bottom_wall", "a packing needs the bottom wall");
  ParticleSoA& p = dem.particles;
  const Start st = insert_or_restart(c, opt, dem);

  // Largest expected impact speed: free fall over the domain height (Eq. 2.70 needs it).
  const double g = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] +
                             c.domain.gravity[1] * c.domain.gravity[1] +
                             c.domain.gravity[2] * c.domain.gravity[2]);
  const double v_max =
      c.time.max_velocity > 0 ? c.time.max_velocity : std::sqrt(2.0 * g * c.domain.size[2]);
  check_time_step(c, std::max(v_max, 1e-6), opt.force);
  start_clock(dem, opt, st);
  dem.finalize(/*forces_known=*/!opt.restart.empty());

  const Index n = p.size();
  const double mass_sum = solid_mass(dem);
  // Settled when the kinetic energy is below that of all particles moving at settle_velocity. By
  // default the translational energy: the model has no twisting resistance (Eq. 2.51 acts on the
  // rolling part), so a lone sphere on the wall may keep spinning about the normal forever without
  // changing the bed; experiment.settle_rotation = true counts the rotational energy too.
  const double ke_threshold =
      0.5 * mass_sum * c.experiment.settle_velocity * c.experiment.settle_velocity;
  const double min_time = c.experiment.min_time >= 0
                              ? c.experiment.min_time
                              : (g > 0 ? std::sqrt(2.0 * c.domain.size[2] / g) : 0.0);

  std::filesystem::create_directories(opt.out_dir);
  // Before the writer truncates DIR/result.h5.part (a killed run's, the earlier part of this one).
  const std::string earlier =
      opt.restart.empty() ? "" : earlier_result(opt.restart, st.meta.run_id, opt.out_dir);
  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  take_over_earlier(opt, st, earlier, out);
  std::vector<int> coord;
  std::vector<double> ovl;
  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord, &dem.bodies);

  const Cadence every(c);
  // Mid-run checkpoints go to DIR/checkpoint.partial.h5 (each write atomic); DIR/checkpoint.h5
  // is replaced only with the rest of the result set at a successful end (docs/cases.md).
  const std::string partial =
      (std::filesystem::path(opt.out_dir) / "checkpoint.partial.h5").string();

  // Sedimentation in a liquid (Table 4.1: top outlet, bottom wall): the coupled fluid advances one
  // step every N_c DEM steps (Eq. 2.65).
  FluidSolver* fluid =
      c.fluid.enabled ? &sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true) : nullptr;
  Maxima mx{st.state("max_particle_speed"), st.state("max_fluid_speed")};

  Progress bar("packing", c.time.end, !opt.quiet);
  bool settled = false;
  double ke = 0.0;
  StepStats last_e;
  char info[128] = "";
  Observer obs;
  obs.after_fluid_step = [&] { mx.fluid_speed(fluid->max_speed()); };
  // Batches end at the next series row, settling check, snapshot or checkpoint.
  obs.steps_to_next = [&](long k0) { return every.steps_to_next(k0); };
  obs.after_batch = [&] {
    const long k = dem.steps_done();
    if (k % every.series == 0 || k % every.check == 0) {
      const StepStats e = dem.energies();
      last_e = e;
      ke = e.ke_trans + (c.experiment.settle_rotation ? e.ke_rot : 0.0);
      dem.sync_host();
      double zmax = 0.0, v2max = 0.0;
      for (Index i = 0; i < n; ++i) {
        zmax = std::max(zmax, p.z[i]);
        v2max = std::max(v2max, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      }
      mx.particle_speed(std::sqrt(v2max));
      if (k % every.series == 0)
        out.series_row(
            dem.time(),
            {{"kinetic_energy", e.ke_trans}, {"rotational_energy", e.ke_rot}, {"z_top", zmax}});
      if (k % every.check == 0) {
        if (dem.history_overflowed())
          throw CaseError(c.file, "particles.contact_capacity",
                          "a particle has more contacts than history slots; increase it");
        std::snprintf(info, sizeof info, "KE %.2e J (settled below %.2e)", ke, ke_threshold);
        if (dem.time() >= min_time && ke < ke_threshold) {
          settled = true;
          return true;
        }
      }
    }
    if (k % every.snapshot == 0) {
      dem.contact_stats(coord, ovl);
      out.snapshot(dem.time(), k, p, &coord, &dem.bodies);
    }
    if (k % every.checkpoint == 0) {
      const io::CheckpointMeta m = checkpoint_state(dem, st, out, mx);
      io::write_checkpoint(partial, dem.time(), k, p, &m, &dem.bodies);
    }
    bar.update(dem.time(), info);
    return false;
  };
  sim.run(0.0, c.time.end, obs);
  bar.finish(settled ? "settled" : "NOT settled by time.end");

  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord, &dem.bodies);
  if (fluid) write_fluid_output(opt.out_dir, dem.time(), *fluid, opt.files);
  const io::CheckpointMeta m = checkpoint_state(dem, st, out, mx);
  const BodyOverlaps overlaps = body_overlaps(p, dem.bodies);
  const CakeVoid cv = packing_cake(c, dem, fluid, overlaps);
  write_void_profiles(out, cv);
  out.close(opt.files);
  write_final_checkpoint(opt, dem.time(), dem.steps_done(), p, m, &dem.bodies);
  // Without a result set (a stage, a test) the mid-run checkpoint is superseded now.
  if (!opt.files) std::filesystem::remove(partial);

  return packing_summary(sim, coord, ovl, opt, st, settled, last_e, mx, cv, overlaps);
}

}  // namespace cakeflow
