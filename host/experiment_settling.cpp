// host/experiment_settling.cpp -- case kind `settling`: one sphere released from rest in a quiescent
// liquid (sec. 4.3.1.1, Fig. 4.2): two-way coupled DEM-CFD, Table 4.1 sedimentation boundaries (top
// outlet, bottom wall, periodic sides). Reports the terminal velocity reached before the sphere
// comes within 10 d of the bottom, next to the Turton-Clark correlation (Eq. 3.4).
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cakeflow/laws/settling.hpp"
#include "coupling.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

ExperimentResult run_settling(const Case& c, const RunOptions& opt)
{
  if (c.species.size() != 1 || c.species.front().count != 1)
    throw CaseError(c.file, "species", "a settling case takes one species with count = 1");
  const SpeciesSpec& sp = c.species.front();
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  check_time_step(c, 1.0, opt.force);
  const double z0 =
      c.experiment.release_height > 0.0 ? c.experiment.release_height : 0.8 * c.domain.size[2];
  if (z0 + 0.5 * sp.diameter > c.domain.size[2] || z0 < 10.5 * sp.diameter)
    throw CaseError(c.file, "experiment.release_height",
                    "the sphere must start inside the domain, more than 10 d above the bottom");
  dem.particles.add(0, 0, 0.5 * c.domain.size[0], 0.5 * c.domain.size[1], z0, 0.5 * sp.diameter,
                    sp.density);
  dem.finalize();

  FluidSolver& fluid = sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true);
  const FluidGrid& g = fluid.grid;
  const FluidProps& pr = fluid.props;
  const double dt_f = sim.schedule.fluid_dt;
  const double u_tc =
      turton_clark_velocity(sp.diameter, sp.density, pr.rho, pr.mu, std::fabs(pr.g[2]));
  check_fluid_step(c, fluid, dt_f, u_tc, 1.0, 1.5, "1.5 x the expected terminal velocity",
                   opt.force);

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("settling", c.time.end, !opt.quiet);
  // Terminal velocity: the mean speed over windows of two cell crossings (the speed ripples by a
  // few 0.1 % as the sphere crosses cell faces); reached when two consecutive window means agree
  // within 0.1 %. u_tc only sets the window length.
  const double window = std::max(2.0 * g.h[2] / u_tc, 10.0 * dt_f);
  // The void fraction and the vertical liquid velocity the sphere samples at its 29 points (its own
  // volume in its cells, sec. 2.6, and the liquid its own drag sets moving there) are averaged over
  // the same windows: what separates the coupled velocity from the closure's isolated limit. With
  // drag.self_induced the velocity is the corrected one (the estimate of the undisturbed liquid),
  // and the correction itself (kernels::correct_self_induced) is averaged as well, as is the void
  // fraction its law sees (the sampled one with its own volume taken out, w phi_own).
  double t = 0.0, vmax = 0.0, terminal = 0.0, prev_mean = -1.0, wsum = 0.0, next_check = window;
  double esum = 0.0, eps_seen = 1.0, lsum = 0.0, eps_law = 1.0, usum = 0.0, u_seen = 0.0,
         dsum = 0.0, u_self = 0.0;
  long wn = 0;
  bool plateau = false;
  Observer obs;  // once per coupling interval
  obs.after_batch = [&] {
    t = dem.time();
    dem.sync_host();
    const double vz = dem.particles.vz[0], z = dem.particles.z[0];
    vmax = std::max(vmax, -vz);
    wsum += -vz;
    const Id id0 = dem.particles.id[0];
    sim.coupling->sync_host();  // the samples below (device path: counted, once per interval)
    esum += sim.coupling->eps[id0] - sim.coupling->self_eps[id0];
    lsum += sim.coupling->eps[id0];
    usum += sim.coupling->uz[dem.particles.id[0]];
    dsum += sim.coupling->self_u[2][dem.particles.id[0]];
    ++wn;
    out.series_row(
        t, {{"velocity_z", vz}, {"z", z}, {"cg_iterations", double(fluid.last_cg().iterations)}});
    char extra[96];
    std::snprintf(extra, sizeof extra, "v %.5f m/s, z %.4f m", -vz, z);
    bar.update(t, extra);
    if (t >= next_check) {
      next_check += window;
      const double mean = wsum / static_cast<double>(wn);
      eps_seen = esum / static_cast<double>(wn);
      eps_law = lsum / static_cast<double>(wn);
      lsum = 0.0;
      u_seen = usum / static_cast<double>(wn);
      u_self = dsum / static_cast<double>(wn);
      dsum = 0.0;
      wsum = 0.0;
      esum = 0.0;
      usum = 0.0;
      wn = 0;
      terminal = mean;
      if (prev_mean > 0.0 && std::fabs(mean - prev_mean) < 1e-3 * mean) {
        plateau = true;
        return true;
      }
      prev_mean = mean;
    }
    return z < 10.0 * sp.diameter;  // the wall would start to slow it down
  };
  out.snapshot(dem.time(), dem.steps_done(), dem.particles);  // the start and the end state
  sim.run(0.0, c.time.end, obs);
  out.snapshot(dem.time(), dem.steps_done(), dem.particles);
  const long steps = dem.steps_done(), fluid_steps = sim.fluid_steps;
  if (terminal <= 0.0) terminal = -dem.particles.vz[0];
  bar.finish(plateau ? "terminal velocity reached" : "stopped before a plateau");
  write_fluid_output(opt.out_dir, t, fluid, opt.files);
  out.close(opt.files);

  ExperimentResult r;
  r.n_particles = 1;
  r.steps = steps;
  r.sim_time = t;
  r.particle_steps = steps;
  const double re = pr.rho * terminal * sp.diameter / pr.mu;
  r.summary.set("terminal_velocity", terminal)
      .set("terminal_reached", plateau)
      .set("max_velocity", vmax)
      .set("turton_clark_velocity", u_tc)
      .set("reynolds_number", re)
      .set("cell_size_ratio", g.h[2] / sp.diameter)
      .set("particle_void_fraction", eps_seen)
      .set("particle_law_void_fraction", eps_law)
      .set("particle_fluid_velocity", u_seen)
      .set("particle_self_induced_correction", u_self)
      .set("fluid_dt", dt_f)
      .set("fluid_steps", fluid_steps)
      .set("coupling_interval", sim.schedule.n_c)
      .set("drag_model", std::string(name_of(c.drag.model)));
  return r;
}

}  // namespace cakeflow
