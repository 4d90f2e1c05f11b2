// host/simulation.cpp -- a run built from a Case and the coupled time loop (host/simulation.hpp).
#include "simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include "materials.hpp"

namespace cakeflow {

CouplingSchedule coupling_schedule(const Case& c)
{
  CouplingSchedule s;
  s.fluid_dt = c.time.fluid_dt > 0.0 ? c.time.fluid_dt
                                     : static_cast<double>(kDefaultCouplingSteps) * c.time.dt;
  s.n_c = std::max(1L, std::lround(s.fluid_dt / c.time.dt));
  if (std::fabs(s.n_c * c.time.dt - s.fluid_dt) > 1e-9 * s.fluid_dt)
    throw CaseError(c.file, "time.fluid_dt", "must be a whole multiple of time.dt (Eq. 2.65)");
  return s;
}

void setup_dem(const Case& c, DemSystem& dem)
{
  // CAKEFLOW_CONTACT_BLOCK=N: N particles per contact block, e.g. 64 so that a host run sums the
  // forces in the order of the device's blocks (tests/test_device.cpp).
  if (const char* e = std::getenv("CAKEFLOW_CONTACT_BLOCK")) {
    char* end = nullptr;
    const long b = std::strtol(e, &end, 10);
    if (end == e || *end != '\0' || b <= 0)
      throw CaseError("environment", "CAKEFLOW_CONTACT_BLOCK",
                      std::string("'") + e + "' is not a positive whole number of particles");
    dem.contact_block = b;
  }
  for (int d = 0; d < 3; ++d) {
    dem.box.lo[d] = 0.0;
    dem.box.hi[d] = c.domain.size[d];
    dem.box.len[d] = c.domain.size[d];
    dem.box.periodic[d] = c.domain.periodic[d] ? 1 : 0;
  }
  const int wall_mat = static_cast<int>(c.species.size());
  dem.walls.n = 0;
  auto add_wall = [&](double oz, double nz) {
    const int w = dem.walls.n++;
    dem.walls.ox[w] = 0.0;
    dem.walls.oy[w] = 0.0;
    dem.walls.oz[w] = oz;
    dem.walls.nx[w] = 0.0;
    dem.walls.ny[w] = 0.0;
    dem.walls.nz[w] = nz;
    dem.walls.material[w] = wall_mat;
  };
  if (c.domain.bottom_wall) add_wall(0.0, 1.0);
  if (c.domain.top_wall) add_wall(c.domain.size[2], -1.0);
  // Side walls where x or y is not periodic.
  for (int d = 0; d < 2; ++d)
    if (!c.domain.periodic[d])
      for (int side = 0; side < 2; ++side) {
        const int w = dem.walls.n++;
        dem.walls.ox[w] = dem.walls.oy[w] = dem.walls.oz[w] = 0.0;
        dem.walls.nx[w] = dem.walls.ny[w] = dem.walls.nz[w] = 0.0;
        (d == 0 ? dem.walls.ox : dem.walls.oy)[w] = side ? c.domain.size[d] : 0.0;
        (d == 0 ? dem.walls.nx : dem.walls.ny)[w] = side ? -1.0 : 1.0;
        dem.walls.material[w] = wall_mat;
      }
  dem.table = build_contact_table(c);
  dem.dt = c.time.dt;
  for (int d = 0; d < 3; ++d) dem.gravity[d] = c.domain.gravity[d];
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  dem.skin = c.particles.skin * dmax;
  if (c.lubrication.enabled) {
    // Eqs. 2.34-2.35 in the case's liquid; the neighbour list must reach gaps of range x R.
    dem.lubrication.enabled = 1;
    dem.lubrication.mu = c.fluid.viscosity;
    dem.lubrication.cutoff = c.lubrication.cutoff;
    dem.lubrication.roughness = c.lubrication.roughness;
    dem.lubrication.amplification = c.lubrication.amplification ? 1 : 0;
    dem.skin += dem.lubrication.range * 0.5 * dmax;
  }
  dem.particles = ParticleSoA(c.particles.contact_capacity);
}

void check_time_step(const Case& c, double v_max, bool force)
{
  const StepLimits s = step_limits(c, v_max);
  if (c.time.dt > s.allowed() && !force) {
    char msg[512];
    std::snprintf(msg, sizeof msg,
                  "%.3g s exceeds 0.4 x min(t_Rayleigh = %.3g s, t_Hertz = %.3g s at v = %.3g m/s) "
                  "= %.3g s (Eqs. 2.68-2.70); reduce it or pass --force",
                  c.time.dt, s.t_rayleigh, s.t_hertz, v_max, s.allowed());
    throw CaseError(c.file, "time.dt", msg);
  }
}

FluidSolver make_fluid(const Case& c, ZBoundary bottom, ZBoundary top, bool hydrostatic)
{
  FluidGrid g;
  g.nx = c.fluid.cells[0];
  g.ny = c.fluid.cells[1];
  g.nz = c.fluid.cells[2];
  for (int a = 0; a < 3; ++a) g.h[a] = c.fluid.h[a];
  g.bottom = bottom;
  g.top = top;
  FluidProps pr;
  pr.rho = c.fluid.density;
  pr.mu = c.fluid.viscosity;
  for (int a = 0; a < 3; ++a) pr.g[a] = c.domain.gravity[a];
  pr.inlet_velocity =
      (bottom == ZBoundary::Inlet || top == ZBoundary::Inlet) ? c.fluid.inlet_velocity : 0.0;
  pr.upwind = c.fluid.upwind;
  CgOptions co;
  co.precond = c.fluid.preconditioner;
  co.tolerance = c.fluid.cg_tolerance;
  co.max_iterations = static_cast<int>(c.fluid.cg_max_iterations);
  FluidSolver fluid(g, pr, co);
  if (hydrostatic)
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i)
          fluid.p[g.cell(i, j, k)] = -pr.rho * pr.g[2] * (c.domain.size[2] - (k + 0.5) * g.h[2]);
  return fluid;
}

DragParams drag_params(const Case& c)
{
  DragParams d;
  d.rho = c.fluid.density;
  d.mu = c.fluid.viscosity;
  d.ergun_a = c.drag.ergun_viscous;
  d.ergun_b = c.drag.ergun_inertial;
  d.column_diameter = c.drag.column_diameter;
  d.wall_exponent = c.drag.wall_exponent;
  d.voidage_exponent = c.drag.voidage_exponent;
  d.self_induced = c.drag.self_induced;
  d.law = c.drag.model;
  d.poly = c.drag.polydisperse;
  return d;
}

Case dry_pour_case(const Case& c)
{
  Case dry = c;
  dry.kind = ExperimentKind::Packing;
  dry.fluid.enabled = false;
  dry.lubrication.enabled = false;
  // Eq. 3.7 is the restitution in the liquid; the dry pour uses the dry value e_dry it scales.
  dry.interaction.restitution_model = RestitutionModel::Constant;
  dry.interaction.stokes_impact_velocity = 0.0;
  for (auto& kv : dry.pair_interaction) {
    kv.second.restitution_model = RestitutionModel::Constant;
    kv.second.stokes_impact_velocity = 0.0;
  }
  return dry;
}

void check_fluid_step(const Case& c, const FluidSolver& fluid, double dt_f,
                      double superficial_speed, double void_fraction, double margin,
                      const char* speed_what, bool force)
{
  const double limit =
      fluid.stable_dt_at(c.fluid.courant, superficial_speed, void_fraction, margin);
  if (dt_f <= limit || force) return;
  char m[320];
  std::snprintf(
      m, sizeof m,
      "%.3g s exceeds the fluid stability limit %.3g s (CFL %.2f at %s, %.3g m/s, Eq. 2.66; "
      "explicit viscous %.3g s); reduce it or pass --force",
      dt_f, limit, c.fluid.courant, speed_what, margin * superficial_speed / void_fraction,
      fluid.viscous_dt());
  throw CaseError(c.file, "time.fluid_dt", m);
}

double frozen_bed_fluid_dt(const Case& c, const FluidSolver& fluid, double superficial_speed,
                           double void_fraction, double margin, const char* speed_what, bool force)
{
  const double dt =
      c.time.fluid_dt > 0.0
          ? c.time.fluid_dt
          : 0.5 * fluid.stable_dt_at(c.fluid.courant, superficial_speed, void_fraction, margin);
  check_fluid_step(c, fluid, dt, superficial_speed, void_fraction, margin, speed_what, force);
  return dt;
}

void check_fluid_field(const FluidSolver& fluid, double dt_f, double courant, double t, bool force)
{
  const double limit = fluid.stable_dt(courant);
  if (dt_f > limit && !force)
    throw NumericalError("fluid step " + std::to_string(dt_f) + " s exceeds the CFL limit " +
                         std::to_string(limit) + " s at t = " + std::to_string(t) +
                         " s (Eq. 2.66); reduce time.fluid_dt");
}

Cadence::Cadence(const Case& c)
{
  check = std::max(1L, std::lround(c.experiment.check_interval / c.time.dt));
  snapshot = std::max(1L, std::lround(c.output.snapshot_interval / c.time.dt));
  checkpoint = std::max(1L, std::lround(c.output.checkpoint_interval / c.time.dt));
  const double series_dt =
      c.output.series_interval > 0 ? c.output.series_interval : c.output.snapshot_interval / 10.0;
  series = std::max(1L, std::lround(series_dt / c.time.dt));
}

long Cadence::steps_to_next(long k) const
{
  return std::min({series - k % series, check - k % check, snapshot - k % snapshot,
                   checkpoint - k % checkpoint});
}

Simulation::Simulation(const Case& cs, const RunOptions& o) : c(cs), opt(o)
{
  setup_dem(c, dem);
  // A frozen bed (fixed_bed) steps the fluid alone: its step need not divide into DEM steps.
  if (c.fluid.enabled && c.kind != ExperimentKind::FixedBed) schedule = coupling_schedule(c);
}

FluidSolver& Simulation::add_fluid(ZBoundary bottom, ZBoundary top, bool hydrostatic)
{
  fluid = std::make_unique<FluidSolver>(make_fluid(c, bottom, top, hydrostatic));
  coupling = std::make_unique<Coupling>(dem, *fluid, drag_params(c));
  coupling->linear_weights = c.fluid.void_fraction == VoidFractionMethod::DividedLinear;
  if (c.drag.model == DragLaw::LuWeiWei)
    coupling->bodies = std::make_unique<BodyCoupling>(
        c, dem.particles, dem.bodies, fluid->props.rho, fluid->props.mu,
        std::sqrt(fluid->props.g[0] * fluid->props.g[0] + fluid->props.g[1] * fluid->props.g[1] +
                  fluid->props.g[2] * fluid->props.g[2]));
  return *fluid;
}

void Simulation::fluid_step()
{
  coupling->deposit();
  if (fluid_source) {  // a host loop over the fluid's inputs: down first, then up with the step
    fluid->sync_host(FluidSync::Coupling);
    fluid_source();
    fluid->inputs_written_on_host();
  }
  try {
    fluid->step(schedule.fluid_dt);
  } catch (const CgNotConverged& e) {  // with the time; run_case writes the residual history
    throw CgNotConverged(std::string(e.what()) + " in fluid step " +
                             std::to_string(fluid_steps + 1) +
                             ", t = " + std::to_string(dem.time()) + " s",
                         e.stats);
  }
  check_fluid(*fluid, schedule.fluid_dt, dem.steps_done(), dem.time());
  coupling->sample();
  if (particle_source) {  // a host loop over the samples: down first, then up
    coupling->sync_host();
    particle_source();
    coupling->to_device();
  }
  ++fluid_steps;
  check_fluid_field(*fluid, schedule.fluid_dt, c.fluid.courant, dem.time(), opt.force);
}

void Simulation::check_particles()
{
  dem.sync_host();
  cakeflow::check_particles(dem.particles, dem.box, dem.walls, dem.steps_done(), dem.time());
  check_overlap(largest_overlap(dem.particles, dem.neighbors(), dem.box, dem.walls), guard_record(),
                dem.steps_done(), dem.time());
  // The spin-damping limit (host/guards.hpp), at most every kSpinDampingCheckInterval.
  const long every = std::max(1L, std::lround(kSpinDampingCheckInterval / c.time.dt));
  if (dem.steps_done() - last_spin_check_ < every) return;
  last_spin_check_ = dem.steps_done();
  dem.spin_damping_rate(spin_rate_);
  check_spin_damping(spin_rate_, dem.particles, c.time.dt, guard_record(), opt.force,
                     dem.steps_done(), dem.time());
}

bool Simulation::run(double t_origin, double duration, const Observer& obs)
{
  const long s0 = dem.steps_done();
  const long n_c = schedule.n_c;
  while (dem.time() - t_origin < duration - 0.5 * c.time.dt) {
    if (coupling && (dem.steps_done() - s0) % n_c == 0) {
      fluid_step();
      if (obs.after_fluid_step) obs.after_fluid_step();
    }
    // The steps up to the next fluid step, the observer's next look or the end in one batch
    // (advance fuses the end of each step with the opening of the next).
    const long k0 = dem.steps_done();
    long batch = obs.steps_to_next ? obs.steps_to_next(k0) : std::numeric_limits<long>::max();
    if (coupling) batch = std::min(batch, n_c - (k0 - s0) % n_c);
    batch = std::max(
        1L, std::min(batch, std::lround((duration - (dem.time() - t_origin)) / c.time.dt)));
    dem.advance(batch);
    check_particles();
    if (obs.after_batch && obs.after_batch()) return true;
  }
  return false;
}

}  // namespace cakeflow
