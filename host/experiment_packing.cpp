// host/experiment_packing.cpp -- dry pouring into a periodic box with a bottom wall (sec. 4.3.3):
// insertion at rest (sec. 4.2.2), fall under gravity, run until the kinetic energy has decayed,
// then measure the bed: void fraction from the top-particle height (as the reference does, sec.
// 4.3.1.2), void fraction of a bulk slab, coordination numbers and the largest overlap.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <memory>

#include "coupling.hpp"
#include "insertion.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "progress.hpp"
#include "run.hpp"

namespace cakeflow {

ExperimentResult run_packing(const Case& c, const RunOptions& opt)
{
  DemSystem dem;
  setup_dem(c, dem);
  if (!c.bottom_wall) throw CaseError(c.file, "domain.bottom_wall", "a packing needs the bottom wall");
  ParticleSoA& p = dem.particles;
  double t0 = 0.0;
  long s0 = 0;
  if (!opt.restart.empty()) {
    try {
      io::read_checkpoint(opt.restart, t0, s0, p);
    } catch (const std::runtime_error& e) {
      // A bad restart file is bad input (exit code 2), like a bad case file.
      throw CaseError(opt.restart, "--restart", e.what());
    }
  } else {
    insert_particles(c, dem.box, p);
  }
  if (p.size() == 0) throw CaseError(c.file, "species", "the case inserts no particles");

  // Largest expected impact speed: free fall over the domain height (Eq. 2.70 needs it).
  const double g = std::sqrt(c.gravity[0] * c.gravity[0] + c.gravity[1] * c.gravity[1] +
                             c.gravity[2] * c.gravity[2]);
  const double v_max = c.max_velocity > 0 ? c.max_velocity : std::sqrt(2.0 * g * c.size[2]);
  check_time_step(c, std::max(v_max, 1e-6), opt.force);
  dem.set_time(t0, s0);
  dem.finalize(/*forces_known=*/!opt.restart.empty());

  const Index n = p.size();
  double mass_sum = 0.0;
  for (Index i = 0; i < n; ++i) mass_sum += p.mass[i];
  // Settled when the kinetic energy is below that of all particles moving at settle_velocity. By
  // default the translational energy: the model has no twisting resistance (Eq. 2.51 acts on the
  // rolling part), so a lone sphere on the wall may keep spinning about the normal forever without
  // changing the bed; experiment.settle_rotation = true counts the rotational energy too.
  const double ke_threshold = 0.5 * mass_sum * c.settle_velocity * c.settle_velocity;
  const double min_time = c.min_time >= 0 ? c.min_time : (g > 0 ? std::sqrt(2.0 * c.size[2] / g) : 0.0);

  std::filesystem::create_directories(opt.out_dir);
  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", c.kind);
  std::vector<int> coord;
  std::vector<double> ovl;
  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);

  const long check_every = std::max(1L, std::lround(c.check_interval / c.dt));
  const long snap_every = std::max(1L, std::lround(c.snapshot_interval / c.dt));
  const long ckpt_every = std::max(1L, std::lround(c.checkpoint_interval / c.dt));
  const double series_dt = c.series_interval > 0 ? c.series_interval : c.snapshot_interval / 10.0;
  const long series_every = std::max(1L, std::lround(series_dt / c.dt));
  const std::string ckpt = (std::filesystem::path(opt.out_dir) / "checkpoint.h5").string();

  // Sedimentation in a liquid (Table 4.1: top outlet, bottom wall): the coupled fluid advances one
  // step every N_c DEM steps (Eq. 2.65).
  std::unique_ptr<FluidSolver> fluid;
  std::unique_ptr<Coupling> coupling;
  long n_c = 0;
  double dt_f = 0.0, max_fluid_speed = 0.0, max_particle_speed = 0.0;
  if (c.fluid_enabled) {
    fluid = std::make_unique<FluidSolver>(make_fluid(c, ZBoundary::Wall, ZBoundary::Outlet, true));
    coupling = std::make_unique<Coupling>(dem, *fluid, drag_params(c));
    coupling->linear_weights = c.void_fraction == "divided_linear";
    dt_f = c.fluid_dt > 0.0 ? c.fluid_dt : 100.0 * c.dt;
    n_c = std::max(1L, std::lround(dt_f / c.dt));
    if (std::fabs(n_c * c.dt - dt_f) > 1e-9 * dt_f)
      throw CaseError(c.file, "time.fluid_dt", "must be a whole multiple of time.dt (Eq. 2.65)");
  }

  Progress bar("packing", c.end, !opt.quiet);
  bool settled = false;
  double ke = 0.0;
  StepStats last_e;
  char info[128] = "";
  while (dem.time() < c.end - 0.5 * c.dt) {
    if (coupling && (dem.steps_done() - s0) % n_c == 0) {
      coupling->fluid_step(dt_f);
      max_fluid_speed = std::max(max_fluid_speed, fluid->max_speed());
      if (dt_f > fluid->stable_dt(c.courant) && !opt.force)
        throw std::runtime_error("fluid step " + std::to_string(dt_f) + " s exceeds the CFL limit " +
                                 std::to_string(fluid->stable_dt(c.courant)) + " s at t = " +
                                 std::to_string(dem.time()) + " s (Eq. 2.66); reduce time.fluid_dt");
    }
    // The steps up to the next fluid step, output, check or the end in one batch (advance fuses
    // the end of each step with the opening of the next).
    const long k0 = dem.steps_done();
    long batch = std::min({series_every - k0 % series_every, check_every - k0 % check_every,
                           snap_every - k0 % snap_every, ckpt_every - k0 % ckpt_every});
    if (coupling) batch = std::min(batch, n_c - (k0 - s0) % n_c);
    batch = std::max(1L, std::min(batch, std::lround((c.end - dem.time()) / c.dt)));
    dem.advance(batch);
    const long k = dem.steps_done();
    if (k % series_every == 0 || k % check_every == 0) {
      const StepStats e = dem.energies();
      last_e = e;
      ke = e.ke_trans + (c.settle_rotation ? e.ke_rot : 0.0);
      dem.sync_host();
      double zmax = 0.0, v2max = 0.0;
      for (Index i = 0; i < n; ++i) {
        zmax = std::max(zmax, p.z[i]);
        v2max = std::max(v2max, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      }
      max_particle_speed = std::max(max_particle_speed, std::sqrt(v2max));
      if (k % series_every == 0)
        out.series_row(dem.time(), {{"kinetic_energy", e.ke_trans}, {"rotational_energy", e.ke_rot},
                                    {"z_top", zmax}});
      if (k % check_every == 0) {
        if (dem.history_overflowed())
          throw CaseError(c.file, "particles.contact_capacity",
                          "a particle has more contacts than history slots; increase it");
        std::snprintf(info, sizeof info, "KE %.2e J (settled below %.2e)", ke, ke_threshold);
        if (dem.time() >= min_time && ke < ke_threshold) {
          settled = true;
          break;
        }
      }
    }
    if (k % snap_every == 0) {
      dem.contact_stats(coord, ovl);
      out.snapshot(dem.time(), k, p, &coord);
    }
    if (k % ckpt_every == 0) {
      dem.pack_history();
      io::write_checkpoint(ckpt, dem.time(), k, p);
    }
    bar.update(dem.time(), info);
  }
  bar.finish(settled ? "settled" : "NOT settled by time.end");

  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);
  if (fluid) write_fluid_output(opt.out_dir, dem.time(), *fluid);
  out.close();
  dem.pack_history();
  io::write_checkpoint(ckpt, dem.time(), dem.steps_done(), p);

  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  const BedMetrics m = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax);

  ExperimentResult r;
  r.n_particles = n;
  r.steps = dem.steps_done() - s0;
  r.sim_time = dem.time();
  r.particle_steps = r.steps * n;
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
      .set("max_particle_speed", max_particle_speed);
  if (fluid) {
    r.summary.set("max_fluid_speed", max_fluid_speed)
        .set("fluid_dt", dt_f)
        .set("coupling_interval", n_c)
        .set("fluid_cells", static_cast<long>(fluid->grid.ncell()))
        .set("drag_model", c.drag_model);
  }
  return r;
}

}  // namespace cakeflow
