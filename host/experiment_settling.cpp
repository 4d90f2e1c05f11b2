// host/experiment_settling.cpp -- case kind `settling`: one sphere released from rest in a quiescent
// liquid (sec. 4.3.1.1, Fig. 4.2): two-way coupled DEM-CFD, Table 4.1 sedimentation boundaries (top
// outlet, bottom wall, periodic sides). Reports the terminal velocity reached before the sphere
// comes within 10 d of the bottom, next to the Turton-Clark correlation (Eq. 3.4). A multisphere
// clump (sec. 4.4.1, Table 4.10) settles the same way with the Lu-Wei-Wei drag, released with its
// main axis at experiment.tilt from the horizontal; its velocity is compared with Eq. 2.28 and its
// orientation recorded (the projected-area diameters on the three coordinate planes, Figs.
// 4.16-4.17, and the main axis's angle from the horizontal).
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cakeflow/laws/lu_wei_wei.hpp"
#include "cakeflow/laws/settling.hpp"
#include "clump_properties.hpp"
#include "coupling.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

// The released clump: its shape and the quaternion of its main axis at `tilt` degrees from the
// horizontal x axis (a rotation about y; the main axis is body x, the smallest principal moment).
struct Clump {
  ClumpProperties cp;
  ShapeDescriptors shape;
  std::vector<ShapeDescriptors> shapes;  // per species, for result.h5 (body_records)
};

Clump add_clump(const SpeciesSpec& sp, DemSystem& dem, const double pos[3], double tilt_deg)
{
  Clump c;
  std::vector<SubSphere> sub;
  for (const auto& e : sp.spheres) sub.push_back({e[0], e[1], e[2], e[3]});
  c.cp = clump_properties(sub, sp.density);
  c.shape = shape_descriptors(sub);
  std::vector<std::array<double, 4>> offsets;
  for (const auto& b : c.cp.body) offsets.push_back({b.x, b.y, b.z, b.r});
  const double half = -0.5 * tilt_deg * M_PI / 180.0;
  const double q[4] = {std::cos(half), 0.0, std::sin(half), 0.0};
  Id next = 0;
  dem.bodies.add(dem.particles, next, 0, pos, q, c.cp.mass, c.cp.moments.data(), offsets);
  return c;
}

// The orientation of body 0: the projected-area diameters along x, y and z (on the yz, xz and xy
// planes), the main axis (R e_x) and its angle from the horizontal [degrees].
struct Orientation {
  double d_yz, d_xz, d_xy, axis[3], angle;
};

Orientation orientation_of(const BodySoA& b, const ClumpProperties& cp)
{
  const double q0 = b.q0[0], q1 = b.q1[0], q2 = b.q2[0], q3 = b.q3[0];
  const double R[3][3] = {
      {1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)},
      {2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)},
      {2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)}};
  std::vector<SubSphere> s;
  for (const auto& m : cp.body)
    s.push_back({R[0][0] * m.x + R[0][1] * m.y + R[0][2] * m.z,
                 R[1][0] * m.x + R[1][1] * m.y + R[1][2] * m.z,
                 R[2][0] * m.x + R[2][1] * m.y + R[2][2] * m.z, m.r});
  Orientation o;
  const double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
  o.d_yz = projected_diameter(s, ex);
  o.d_xz = projected_diameter(s, ey);
  o.d_xy = projected_diameter(s, ez);
  for (int a = 0; a < 3; ++a) o.axis[a] = R[a][0];
  o.angle = std::asin(std::min(1.0, std::fabs(o.axis[2]))) * 180.0 / M_PI;
  return o;
}

// The release: the sphere, or the clump (at experiment.tilt), at the centre of the cross-section
// at experiment.release_height (default 0.8 of the height), more than 10 d above the bottom.
Clump release(const Case& c, DemSystem& dem)
{
  const SpeciesSpec& sp = c.species.front();
  const double z0 =
      c.experiment.release_height > 0.0 ? c.experiment.release_height : 0.8 * c.domain.size[2];
  if (z0 + 0.5 * sp.diameter > c.domain.size[2] || z0 < 10.5 * sp.diameter)
    throw CaseError(c.file, "experiment.release_height",
                    "the sphere must start inside the domain, more than 10 d above the bottom");
  Clump cl;
  const double pos[3] = {0.5 * c.domain.size[0], 0.5 * c.domain.size[1], z0};
  if (sp.clump()) {
    cl = add_clump(sp, dem, pos, c.experiment.tilt);
    cl.shapes = species_shapes(c);
  } else {
    dem.particles.add(0, 0, pos[0], pos[1], pos[2], 0.5 * sp.diameter, sp.density);
  }
  dem.finalize();
  return cl;
}

// The expected terminal velocity: Turton-Clark (Eq. 3.4) for a sphere, Eq. 2.28 for a clump.
double expected_velocity(const SpeciesSpec& sp, const Clump& cl, const FluidProps& pr)
{
  const double g = std::fabs(pr.g[2]);
  if (!sp.clump()) return turton_clark_velocity(sp.diameter, sp.density, pr.rho, pr.mu, g);
  return lww::terminal_velocity(cl.shape.volume_diameter, cl.shape.sphericity, sp.density, pr.rho,
                                pr.mu, g);
}

// The orientation's columns of the series row.
Orientation orientation_row(const BodySoA& b, const ClumpProperties& cp,
                            std::vector<std::pair<std::string, double>>& row)
{
  const Orientation o = orientation_of(b, cp);
  row.insert(row.end(), {{"projected_diameter_yz", o.d_yz},
                         {"projected_diameter_xz", o.d_xz},
                         {"projected_diameter_xy", o.d_xy},
                         {"axis_angle", o.angle}});
  return o;
}

void clump_summary(ExperimentResult& r, const Clump& cl, const BodySoA& b, double u)
{
  const Orientation o = orientation_of(b, cl.cp);
  r.summary.set("eq_2_28_velocity", u)
      .set("sphericity", cl.shape.sphericity)
      .set("volume_diameter", cl.shape.volume_diameter)
      .set("axis_angle", o.angle)
      .set("projected_diameter_yz", o.d_yz)
      .set("projected_diameter_xz", o.d_xz)
      .set("projected_diameter_xy", o.d_xy);
}

}  // namespace

ExperimentResult run_settling(const Case& c, const RunOptions& opt)
{
  if (c.species.size() != 1 || c.species.front().count != 1)
    throw CaseError(c.file, "species", "a settling case takes one species with count = 1");
  const SpeciesSpec& sp = c.species.front();
  const bool clump = sp.clump();
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  check_time_step(c, 1.0, opt.force);
  const Clump cl = release(c, dem);

  FluidSolver& fluid = sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true);
  const FluidGrid& g = fluid.grid;
  const FluidProps& pr = fluid.props;
  const double dt_f = sim.schedule.fluid_dt, u_tc = expected_velocity(sp, cl, pr);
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
  Orientation ori{};
  double angle_prev = -1.0;
  Observer obs;  // once per coupling interval
  obs.after_batch = [&] {
    t = dem.time();
    dem.sync_host();
    const double vz = clump ? dem.bodies.vz[0] : dem.particles.vz[0];
    const double z = clump ? dem.bodies.z[0] : dem.particles.z[0];
    vmax = std::max(vmax, -vz);
    wsum += -vz;
    const Id id0 = dem.particles.id[0];
    sim.coupling->sync_host();  // the samples below (device path: counted, once per interval)
    esum += sim.coupling->eps[id0] - sim.coupling->self_eps[id0];
    lsum += sim.coupling->eps[id0];
    usum += sim.coupling->uz[dem.particles.id[0]];
    dsum += sim.coupling->self_u[2][dem.particles.id[0]];
    ++wn;
    std::vector<std::pair<std::string, double>> row = {
        {"velocity_z", vz}, {"z", z}, {"cg_iterations", double(fluid.last_cg().iterations)}};
    if (clump) ori = orientation_row(dem.bodies, cl.cp, row);
    out.series_row(t, row);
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
      // A clump has also stopped turning: its main axis moved less than 0.1 degree in the window.
      const bool turned = clump && std::fabs(ori.angle - angle_prev) > 0.1;
      angle_prev = ori.angle;
      if (prev_mean > 0.0 && std::fabs(mean - prev_mean) < 1e-3 * mean && !turned) {
        plateau = true;
        return true;
      }
      prev_mean = mean;
    }
    return z < 10.0 * sp.diameter;  // the wall would start to slow it down
  };
  auto snapshot = [&] {  // the start and the end state
    out.snapshot(dem.time(), dem.steps_done(), dem.particles);
    if (clump) out.bodies(body_records(cl.shapes, dem.particles, dem.bodies));
  };
  snapshot();
  sim.run(0.0, c.time.end, obs);
  snapshot();
  const long steps = dem.steps_done(), fluid_steps = sim.fluid_steps;
  if (terminal <= 0.0) terminal = clump ? -dem.bodies.vz[0] : -dem.particles.vz[0];
  bar.finish(plateau ? "terminal velocity reached" : "stopped before a plateau");
  write_fluid_output(opt.out_dir, t, fluid, opt.files);
  out.close(opt.files);

  ExperimentResult r;
  r.n_particles = static_cast<long>(dem.particles.size());
  r.steps = steps;
  r.sim_time = t;
  r.particle_steps = steps;
  const double re = pr.rho * terminal * sp.diameter / pr.mu;
  if (clump) clump_summary(r, cl, dem.bodies, u_tc);
  r.summary.set("terminal_velocity", terminal)
      .set("terminal_reached", plateau)
      .set("max_velocity", vmax)
      .set("turton_clark_velocity",
           turton_clark_velocity(sp.diameter, sp.density, pr.rho, pr.mu, std::fabs(pr.g[2])))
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
