// host/experiment_collision_liquid.cpp -- case kind `collision` with fluid.enabled: one sphere
// approaching the bottom wall through a liquid (sec. 4.3.2, Fig. 4.3): two-way coupled DEM-CFD
// (Table 4.1 sedimentation boundaries) with, when enabled, the lubrication force of Eqs. 2.34-2.35.
// The sphere is released from rest at experiment.release_height (gap to the wall), or launched
// downwards at experiment.impact_velocity from just outside the lubrication range. The effective
// restitution follows Eq. 4.2: the rebound speed over the speed on entering the lubrication region
// (gap = R). Eq. 4.2 takes the rebound speed where the sphere leaves the region again; under gravity
// a sphere of St < ~100 does not climb back through a gap of R (a 500 um ZrO2 sphere in ethanol
// leaving the wall at 0.06 m/s rises 0.2 mm < R), so the rebound speed is taken as the largest
// upward speed after the contact -- the speed at which it leaves the contact and the roughness
// layer, as a high-speed camera near the wall measures it (sec. 3.2).
#include <cmath>
#include <cstdio>

#include "cakeflow/laws/lubrication.hpp"
#include "coupling.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

ExperimentResult run_collision_liquid(const Case& c, const RunOptions& opt)
{
  if (c.species.size() != 1 || c.experiment.target != CollisionTarget::Wall)
    throw CaseError(c.file, "experiment.target",
                    "a collision in liquid takes one species against the wall");
  const SpeciesSpec& sp = c.species.front();
  const double R = 0.5 * sp.diameter;
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  const double range = (c.lubrication.enabled ? dem.lubrication.range : 1.0) * R;  // Eq. 4.2 region
  const bool launched = c.experiment.impact_velocity > 0.0 && c.experiment.release_height <= 0.0;
  const double gap0 = launched ? 1.05 * range : c.experiment.release_height;
  if (gap0 <= range)
    throw CaseError(c.file, "experiment.release_height",
                    "must be above the lubrication region (> " + std::to_string(range) + " m)");
  if (R + gap0 + 10.0 * R > c.domain.size[2])
    throw CaseError(c.file, "domain.size", "the column must reach 10 R above the release point");
  check_time_step(c, std::max(c.experiment.impact_velocity, 1.0), opt.force);
  dem.particles.add(0, 0, 0.5 * c.domain.size[0], 0.5 * c.domain.size[1], R + gap0, R, sp.density);
  if (launched) dem.particles.vz[0] = -c.experiment.impact_velocity;
  dem.finalize();

  const FluidProps& pr = sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true).props;

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("collision in liquid", c.time.end, !opt.quiet);
  // Phases: 0 approaching, 1 inside the lubrication region, 2 left it after the impact.
  int phase = 0;
  bool touched = false;
  double u_in = 0.0, u_out = 0.0, rebound = 0.0, min_gap = 1e300;
  Observer obs;  // every DEM step
  obs.steps_to_next = [](long) { return 1L; };
  obs.after_batch = [&] {
    const long steps = dem.steps_done();
    const double z = dem.particles.z[0], vz = dem.particles.vz[0];
    const double gap = z - R;
    min_gap = std::min(min_gap, gap);
    if (gap < 0.0) touched = true;
    if (phase == 0 && gap <= range) {
      phase = 1;
      u_in = std::fabs(vz);
    }
    if (phase >= 1 && touched && vz > 0.0) {
      u_out = std::max(u_out, vz);
      rebound = std::max(rebound, gap);
      if (gap > 0.0) phase = 2;  // off the wall, rising
    }
    if (steps % 200 == 0) {
      out.series_row(dem.time(), {{"z", z}, {"velocity_z", vz}, {"gap", gap}});
      char extra[96];
      std::snprintf(extra, sizeof extra, "gap %.3e m, v %.4f m/s", gap, vz);
      bar.update(dem.time(), extra);
    }
    // Done once the sphere is on its way down again after the rebound (or came to rest on the wall).
    if (phase == 2 && vz < 0.0) return true;
    return phase == 1 && touched && std::fabs(vz) < 1e-6 * std::max(u_in, 1e-9) && gap < 0.01 * R;
  };
  sim.run(0.0, c.time.end, obs);
  const long steps = dem.steps_done();
  bar.finish(phase == 2 ? "rebounded" : "no rebound");
  out.close();

  const double st = lubrication::stokes_number(sp.density, sp.diameter, u_in, pr.mu);
  ExperimentResult r;
  r.n_particles = 1;
  r.steps = steps;
  r.sim_time = dem.time();
  r.particle_steps = steps;
  r.summary.set("restitution", u_in > 0.0 ? u_out / u_in : 0.0)
      .set("impact_velocity", u_in)
      .set("rebound_velocity", u_out)
      .set("stokes_number", st)
      .set("rebound_height", rebound)
      .set("stokes_restitution", lubrication::stokes_restitution(c.interaction.restitution, st))
      .set("touched_wall", touched)
      .set("min_gap", min_gap)
      .set("lubrication", c.lubrication.enabled);
  return r;
}

}  // namespace cakeflow
