// host/experiment_collision_liquid.cpp -- case kind `collision` with fluid.enabled: one sphere
// approaching the bottom wall, or two spheres approaching each other head-on, through a liquid
// (sec. 4.3.2, Fig. 4.3): two-way coupled DEM-CFD (Table 4.1 sedimentation boundaries) with, when
// enabled, the lubrication force of Eqs. 2.34-2.35. The sphere is released from rest at
// experiment.release_height (gap to the wall), or launched at experiment.impact_velocity from just
// outside the lubrication range (a pair: relative speed, zero total momentum).
//
// The effective restitution of Eq. 4.2 is the rebound speed over the approach speed, both taken at
// the contact (docs/validation.md, "Restitution in liquid"):
//  - approach: the largest normal approach speed inside the lubrication region (gap < range x R)
//    before the surfaces touch. For a sphere that enters the region at its terminal speed and is
//    slowed by lubrication this is the speed on entering it (Eq. 4.2's u_bl); a sphere released
//    below its terminal speed keeps accelerating over the region (by 25 % over a gap of R for
//    500 um ZrO2 in ethanol released 0.6 mm up), and its entry speed would then overstate e.
//  - rebound: the largest normal separation speed after the surfaces have parted (gap > 0 again).
//    Inside the contact the speed peaks before the surfaces part (the unclamped dashpot pulls at the
//    end of the contact, Eq. 2.43), so a maximum taken there would read e_dry x 1.005 for a dry
//    contact. Under gravity a sphere of St < ~100 does not climb back through a gap of R (a 500 um
//    ZrO2 sphere leaving the wall at 0.06 m/s rises 0.2 mm < R), so the rebound speed is not taken
//    on leaving the region: it is the speed leaving the contact and the roughness layer, as a
//    high-speed camera near the wall measures it (sec. 3.2).
// The speed on entering the region (Eq. 4.2 read literally) is reported too (`entry_velocity`).
#include <cmath>
#include <cstdio>

#include "cakeflow/laws/lubrication.hpp"
#include "coupling.hpp"
#include "impact.hpp"
#include "materials.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

// The sphere above the wall (launched down, or released), or the two spheres on the x axis at mid
// height approaching each other; `gap0` is the initial surface gap.
void place_impact(const Case& c, bool wall, double gap0, ParticleSoA& p)
{
  const SpeciesSpec& s0 = c.species.front();
  const SpeciesSpec& s1 = c.species.back();
  const double r0 = 0.5 * s0.diameter, r1 = 0.5 * s1.diameter;
  const double cx = 0.5 * c.domain.size[0], cy = 0.5 * c.domain.size[1];
  const double v = c.experiment.impact_velocity;
  if (wall) {
    if (r0 + gap0 + 10.0 * r0 > c.domain.size[2])
      throw CaseError(c.file, "domain.size", "the column must reach 10 R above the release point");
    p.add(0, 0, cx, cy, r0 + gap0, r0, s0.density);
    p.vz[0] = -v;
    return;
  }
  const double half = 0.5 * (r0 + r1 + gap0), cz = 0.5 * c.domain.size[2];
  if (2.0 * half + r0 + r1 > c.domain.size[0] || cz < 10.0 * std::max(r0, r1))
    throw CaseError(c.file, "domain.size", "too small for two spheres 10 R from the walls");
  p.add(0, 0, cx - half, cy, cz, r0, s0.density);
  p.add(1, static_cast<int>(c.species.size()) - 1, cx + half, cy, cz, r1, s1.density);
  const double m0 = p.mass[0], m1 = p.mass[1];
  p.vx[0] = m1 / (m0 + m1) * v;  // zero total momentum
  p.vx[1] = -m0 / (m0 + m1) * v;
}

Approach approach_of(const ParticleSoA& p, bool wall)
{
  if (wall) return {p.z[0] - p.radius[0], p.vz[0]};
  // By id (the DEM re-sorts its arrays): 0 on the left, 1 on the right, head-on along x.
  const Index a = p.id[0] == 0 ? 0 : 1, b = 1 - a;
  return {p.x[b] - p.x[a] - p.radius[a] - p.radius[b], p.vx[b] - p.vx[a]};
}

ExperimentResult run_collision_liquid(const Case& c, const RunOptions& opt)
{
  const bool wall = c.experiment.target == CollisionTarget::Wall;
  if (c.species.size() > (wall ? 1u : 2u))
    throw CaseError(c.file, "experiment.target",
                    "a collision in liquid takes one species (wall) or two (particle)");
  const SpeciesSpec& sp = c.species.front();
  const double R = 0.5 * sp.diameter;
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  const double range = (c.lubrication.enabled ? dem.lubrication.range : 1.0) * R;  // Eq. 4.2 region
  const bool launched = c.experiment.impact_velocity > 0.0 && c.experiment.release_height <= 0.0;
  if (!wall && !launched)
    throw CaseError(c.file, "experiment.impact_velocity",
                    "a sphere-sphere collision in liquid is launched (impact_velocity > 0)");
  const double gap0 = launched ? 1.05 * range : c.experiment.release_height;
  if (gap0 <= range)
    throw CaseError(c.file, "experiment.release_height",
                    "must be above the lubrication region (> " + std::to_string(range) + " m)");
  check_time_step(c, std::max(c.experiment.impact_velocity, 1.0), opt.force);
  place_impact(c, wall, gap0, dem.particles);
  dem.finalize();

  const FluidProps& pr = sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true).props;

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("collision in liquid", c.time.end, !opt.quiet);
  ImpactTrack track{range};
  Observer obs;  // every DEM step
  obs.steps_to_next = [](long) { return 1L; };
  obs.after_batch = [&] {
    const Approach a = approach_of(dem.particles, wall);
    const bool done = track.see(a);
    if (dem.steps_done() % 200 == 0) {
      out.series_row(dem.time(), {{"z", dem.particles.z[0]}, {"velocity_n", a.vn}, {"gap", a.gap}});
      char extra[96];
      std::snprintf(extra, sizeof extra, "gap %.3e m, v %.4f m/s", a.gap, a.vn);
      bar.update(dem.time(), extra);
    }
    return done;
  };
  out.snapshot(dem.time(), dem.steps_done(), dem.particles);  // the start and the end state
  sim.run(0.0, c.time.end, obs);
  dem.sync_host();
  out.snapshot(dem.time(), dem.steps_done(), dem.particles);
  const long steps = dem.steps_done();
  bar.finish(track.phase == 3 ? "rebounded" : "no rebound");
  out.close(opt.files);

  // Eq. 3.1 with the pair's reduced mass and radius (m* / (6 pi mu R*^2) v; for the wall m* = m,
  // R* = R, which is rho_p d v / (9 mu)).
  const ParticleSoA& p = dem.particles;
  const double m_eff = wall ? p.mass[0] : p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
  const double r_eff = wall ? R : p.radius[0] * p.radius[1] / (p.radius[0] + p.radius[1]);
  const double st = m_eff * track.u_in / (6.0 * M_PI * pr.mu * r_eff * r_eff);
  const double e_dry = pair_spec(c, 0, wall ? static_cast<int>(c.species.size()) : 0).restitution;
  ExperimentResult r;
  r.n_particles = p.size();
  r.steps = steps;
  r.sim_time = dem.time();
  r.particle_steps = steps * static_cast<long>(p.size());
  r.summary.set("restitution", track.u_in > 0.0 ? track.u_out / track.u_in : 0.0)
      .set("impact_velocity", track.u_in)
      .set("entry_velocity", track.u_entry)
      .set("rebound_velocity", track.u_out)
      .set("stokes_number", st)
      .set("rebound_height", track.rebound)
      .set("stokes_restitution", lubrication::stokes_restitution(e_dry, st))
      .set("touched_wall", track.phase >= 2)
      .set("min_gap", track.min_gap)
      .set("lubrication", c.lubrication.enabled);
  return r;
}

}  // namespace cakeflow
