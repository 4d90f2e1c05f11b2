// host/experiment_collision.cpp -- a binary collision: sphere-wall or sphere-sphere, head-on or
// oblique, launched or (onto the wall) released from rest. Measures the normal restitution (ratio
// of the normal relative velocities just after and just before the contact), the contact duration
// (gap crossings interpolated inside the step) and writes the trajectory.
#include <cmath>
#include <filesystem>

#include "insertion.hpp"
#include "materials.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

struct PairState {
  double gap;     // surface-to-surface distance (negative: overlap) [m]
  double vn, vt;  // normal / tangential relative velocity of the centres [m/s]
  double w;       // angular speed of particle 0 [rad/s]
};

// The colliding pair: one sphere above the bottom wall approaching it (wall), or two spheres on
// the x axis approaching each other with zero total momentum (particle).
void place_pair(const Case& c, bool wall, ParticleSoA& p)
{
  const SpeciesSpec& s0 = c.species.front();
  const SpeciesSpec& s1 = c.species.back();
  const double r0 = 0.5 * s0.diameter, r1 = 0.5 * s1.diameter;
  const double v = c.experiment.impact_velocity;
  const double th = c.experiment.impact_angle * M_PI / 180.0;
  const double cx = 0.5 * c.domain.size[0], cy = 0.5 * c.domain.size[1],
               cz = 0.5 * c.domain.size[2];
  if (wall) {
    // Approach along -z onto the bottom wall; the oblique part along +x.
    // Launched at impact_velocity from initial_gap, or released from rest at release_height (the
    // case's gravity then sets the impact speed).
    const bool release = v <= 0.0;
    const double gap = release ? c.experiment.release_height : c.experiment.initial_gap;
    if (r0 + gap + r0 > c.domain.size[2])
      throw CaseError(c.file, "experiment.release_height", "above the domain");
    p.add(0, 0, cx, cy, r0 + gap, r0, s0.density);
    p.vx[0] = v * std::sin(th);
    p.vz[0] = -v * std::cos(th);
  } else {
    // Two spheres on the x axis approaching each other with relative speed v.
    if (v <= 0.0)
      throw CaseError(c.file, "experiment.impact_velocity",
                      "a sphere-sphere collision needs an impact velocity > 0");
    const double half = 0.5 * (r0 + r1 + c.experiment.initial_gap);
    if (2 * half + r0 + r1 > c.domain.size[0])
      throw CaseError(c.file, "domain.size", "too small for two spheres");
    p.add(0, 0, cx - half, cy, cz, r0, s0.density);
    p.add(1, static_cast<int>(c.species.size()) - 1, cx + half, cy, cz, r1, s1.density);
    const double m0 = p.mass[0], m1 = p.mass[1];
    // Zero total momentum: each sphere carries its share of the relative velocity.
    const double f0 = m1 / (m0 + m1), f1 = m0 / (m0 + m1);
    p.vx[0] = f0 * v * std::cos(th);
    p.vy[0] = f0 * v * std::sin(th);
    p.vx[1] = -f1 * v * std::cos(th);
    p.vy[1] = -f1 * v * std::sin(th);
  }
}

}  // namespace

ExperimentResult run_collision(const Case& c, const RunOptions& opt)
{
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  const bool wall = c.experiment.target == CollisionTarget::Wall;
  if (wall && !c.domain.bottom_wall)
    throw CaseError(c.file, "domain.bottom_wall",
                    "a collision with the wall needs the bottom wall");
  const SpeciesSpec& s0 = c.species.front();
  const SpeciesSpec& s1 = c.species.back();
  const double r0 = 0.5 * s0.diameter, r1 = 0.5 * s1.diameter;
  const double v = c.experiment.impact_velocity;
  ParticleSoA& p = dem.particles;
  place_pair(c, wall, p);
  const double g = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] +
                             c.domain.gravity[1] * c.domain.gravity[1] +
                             c.domain.gravity[2] * c.domain.gravity[2]);
  const double v_impact = v > 0.0 ? v : std::sqrt(2.0 * g * c.experiment.release_height);
  if (!(v_impact > 0.0))
    throw CaseError(c.file, "experiment.release_height",
                    "a release from rest needs gravity and a height > 0");
  check_time_step(c, v_impact, opt.force);
  dem.finalize();

  auto state = [&]() {
    dem.sync_host();
    PairState st{};
    const Index a = p.id[0] == 0 ? 0 : 1;  // the sort may have reordered the two
    if (wall) {
      st.gap = p.z[0] - p.radius[0];
      st.vn = p.vz[0];
      st.vt = p.vx[0];
    } else {
      const Index b = 1 - a;
      // Normal from a to b along the line of centres (x axis at contact for head-on).
      const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], dz = p.z[b] - p.z[a];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      st.gap = dist - p.radius[a] - p.radius[b];
      const double ux = dx / dist, uy = dy / dist, uz = dz / dist;
      const double rvx = p.vx[b] - p.vx[a], rvy = p.vy[b] - p.vy[a], rvz = p.vz[b] - p.vz[a];
      st.vn = rvx * ux + rvy * uy + rvz * uz;  // < 0 while approaching
      const double tx = rvx - st.vn * ux, ty = rvy - st.vn * uy, tz = rvz - st.vn * uz;
      st.vt = std::sqrt(tx * tx + ty * ty + tz * tz);
    }
    st.w = std::sqrt(p.wx[a] * p.wx[a] + p.wy[a] * p.wy[a] + p.wz[a] * p.wz[a]);
    return st;
  };

  std::filesystem::create_directories(opt.out_dir);
  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  out.snapshot(0.0, 0, p);

  Progress bar("collision", c.time.end, !opt.quiet);
  PairState prev = state();
  PairState before{}, after{};  // the states just before the first overlap and just after parting
  double t_start = -1.0, t_end = -1.0, max_overlap = 0.0;
  long after_steps = 0;
  double t_prev = dem.time();  // the time before the last step
  Observer obs;                // every DEM step
  obs.steps_to_next = [](long) { return 1L; };
  obs.after_batch = [&] {
    const PairState st = state();
    const double t = dem.time();
    // Gap zero crossings, interpolated linearly within the step.
    if (t_start < 0 && prev.gap > 0 && st.gap <= 0) {
      t_start = t_prev + c.time.dt * prev.gap / (prev.gap - st.gap);
      before = prev;
    }
    if (t_start >= 0 && t_end < 0 && prev.gap <= 0 && st.gap > 0) {
      t_end = t_prev + c.time.dt * (-prev.gap) / (st.gap - prev.gap);
      after = st;
    }
    max_overlap = std::max(max_overlap, -st.gap);
    out.series_row(t, {{"gap", st.gap},
                       {"normal_velocity", st.vn},
                       {"tangential_velocity", st.vt},
                       {"angular_velocity", st.w}});
    prev = st;
    t_prev = t;
    if (t_end >= 0 && ++after_steps > 20) return true;
    bar.update(t);
    return false;
  };
  sim.run(0.0, c.time.end, obs);
  out.snapshot(dem.time(), dem.steps_done(), p);
  out.close(opt.files);
  bar.finish();
  if (t_end < 0)
    throw CaseError(c.file, "time.end",
                    "the collision did not finish before time.end; increase it");

  ExperimentResult r;
  r.n_particles = p.size();
  r.steps = dem.steps_done();
  r.sim_time = dem.time();
  r.particle_steps = r.steps * r.n_particles;
  const double vn_in = std::fabs(before.vn);
  const double m_eff = wall ? p.mass[0] : p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
  const double r_eff = wall ? r0 : r0 * r1 / (r0 + r1);
  const double e_star =
      dem.table
          .at(0, wall ? static_cast<int>(c.species.size()) : static_cast<int>(c.species.size()) - 1)
          .e_star;
  r.summary.set("target", std::string(name_of(c.experiment.target)))
      .set("impact_velocity", vn_in)
      .set("impact_angle", c.experiment.impact_angle)
      .set("restitution", -after.vn / before.vn)
      .set("rebound_velocity", std::fabs(after.vn))
      .set("tangential_restitution", before.vt != 0.0 ? after.vt / before.vt : 0.0)
      .set("rebound_angular_velocity", after.w)
      .set("contact_duration", t_end - t_start)
      .set("hertz_duration", hertz_time(m_eff, r_eff, e_star, vn_in))
      .set("max_overlap_ratio", max_overlap / (2.0 * std::min(r0, wall ? r0 : r1)));
  return r;
}

}  // namespace cakeflow
