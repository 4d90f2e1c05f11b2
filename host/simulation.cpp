// host/simulation.cpp -- a run built from a Case and the coupled time loop (host/simulation.hpp).
#include "simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "materials.hpp"

namespace cakeflow {

CouplingSchedule coupling_schedule(const Case& c)
{
  CouplingSchedule s;
  s.fluid_dt = c.fluid_dt > 0.0 ? c.fluid_dt : static_cast<double>(kDefaultCouplingSteps) * c.dt;
  s.n_c = std::max(1L, std::lround(s.fluid_dt / c.dt));
  if (std::fabs(s.n_c * c.dt - s.fluid_dt) > 1e-9 * s.fluid_dt)
    throw CaseError(c.file, "time.fluid_dt", "must be a whole multiple of time.dt (Eq. 2.65)");
  return s;
}

void setup_dem(const Case& c, DemSystem& dem)
{
  for (int d = 0; d < 3; ++d) {
    dem.box.lo[d] = 0.0;
    dem.box.hi[d] = c.size[d];
    dem.box.len[d] = c.size[d];
    dem.box.periodic[d] = c.periodic[d] ? 1 : 0;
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
  if (c.bottom_wall) add_wall(0.0, 1.0);
  if (c.top_wall) add_wall(c.size[2], -1.0);
  // Side walls where x or y is not periodic.
  for (int d = 0; d < 2; ++d)
    if (!c.periodic[d])
      for (int side = 0; side < 2; ++side) {
        const int w = dem.walls.n++;
        dem.walls.ox[w] = dem.walls.oy[w] = dem.walls.oz[w] = 0.0;
        dem.walls.nx[w] = dem.walls.ny[w] = dem.walls.nz[w] = 0.0;
        (d == 0 ? dem.walls.ox : dem.walls.oy)[w] = side ? c.size[d] : 0.0;
        (d == 0 ? dem.walls.nx : dem.walls.ny)[w] = side ? -1.0 : 1.0;
        dem.walls.material[w] = wall_mat;
      }
  dem.table = build_contact_table(c);
  dem.dt = c.dt;
  for (int d = 0; d < 3; ++d) dem.gravity[d] = c.gravity[d];
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  dem.skin = c.skin * dmax;
  if (c.lubrication_enabled) {
    // Eqs. 2.34-2.35 in the case's liquid; the neighbour list must reach gaps of range x R.
    dem.lubrication.enabled = 1;
    dem.lubrication.mu = c.fluid_viscosity;
    dem.lubrication.cutoff = c.lubrication_cutoff;
    dem.lubrication.roughness = c.lubrication_roughness;
    dem.lubrication.amplification = c.lubrication_amplification ? 1 : 0;
    dem.skin += dem.lubrication.range * 0.5 * dmax;
  }
  dem.particles = ParticleSoA(c.contact_capacity);
}

void check_time_step(const Case& c, double v_max, bool force)
{
  const StepLimits s = step_limits(c, v_max);
  if (c.dt > s.allowed() && !force) {
    char msg[512];
    std::snprintf(msg, sizeof msg,
                  "%.3g s exceeds 0.4 x min(t_Rayleigh = %.3g s, t_Hertz = %.3g s at v = %.3g m/s) "
                  "= %.3g s (Eqs. 2.68-2.70); reduce it or pass --force",
                  c.dt, s.t_rayleigh, s.t_hertz, v_max, s.allowed());
    throw CaseError(c.file, "time.dt", msg);
  }
}

FluidSolver make_fluid(const Case& c, ZBoundary bottom, ZBoundary top, bool hydrostatic)
{
  FluidGrid g;
  g.nx = c.fluid_cells[0];
  g.ny = c.fluid_cells[1];
  g.nz = c.fluid_cells[2];
  for (int a = 0; a < 3; ++a) g.h[a] = c.fluid_h[a];
  g.bottom = bottom;
  g.top = top;
  FluidProps pr;
  pr.rho = c.fluid_density;
  pr.mu = c.fluid_viscosity;
  for (int a = 0; a < 3; ++a) pr.g[a] = c.gravity[a];
  pr.inlet_velocity = (bottom == ZBoundary::Inlet || top == ZBoundary::Inlet) ? c.inlet_velocity : 0.0;
  pr.upwind = c.upwind;
  CgOptions co;
  co.precond = c.preconditioner;
  co.tolerance = c.cg_tolerance;
  co.max_iterations = static_cast<int>(c.cg_max_iterations);
  FluidSolver fluid(g, pr, co);
  if (hydrostatic)
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i)
          fluid.p[g.cell(i, j, k)] = -pr.rho * pr.g[2] * (c.size[2] - (k + 0.5) * g.h[2]);
  return fluid;
}

DragParams drag_params(const Case& c)
{
  DragParams d;
  d.rho = c.fluid_density;
  d.mu = c.fluid_viscosity;
  d.ergun_a = c.ergun_viscous;
  d.ergun_b = c.ergun_inertial;
  d.column_diameter = c.column_diameter;
  d.wall_exponent = c.wall_exponent;
  d.voidage_exponent = c.voidage_exponent;
  d.law = c.drag_model;
  return d;
}

Case dry_pour_case(const Case& c)
{
  Case dry = c;
  dry.kind = ExperimentKind::Packing;
  dry.fluid_enabled = false;
  dry.lubrication_enabled = false;
  // Eq. 3.7 is the restitution in the liquid; the dry pour uses the dry value e_dry it scales.
  dry.interaction.restitution_model = RestitutionModel::Constant;
  dry.interaction.stokes_impact_velocity = 0.0;
  for (auto& kv : dry.pair_interaction) {
    kv.second.restitution_model = RestitutionModel::Constant;
    kv.second.stokes_impact_velocity = 0.0;
  }
  return dry;
}

void check_fluid_step(const Case& c, const FluidSolver& fluid, double dt_f, double superficial_speed,
                      double void_fraction, double margin, const char* speed_what, bool force)
{
  const double limit = fluid.stable_dt_at(c.courant, superficial_speed, void_fraction, margin);
  if (dt_f <= limit || force) return;
  char m[320];
  std::snprintf(m, sizeof m,
                "%.3g s exceeds the fluid stability limit %.3g s (CFL %.2f at %s, %.3g m/s, Eq. 2.66; "
                "explicit viscous %.3g s); reduce it or pass --force",
                dt_f, limit, c.courant, speed_what, margin * superficial_speed / void_fraction,
                fluid.viscous_dt());
  throw CaseError(c.file, "time.fluid_dt", m);
}

void check_fluid_field(const FluidSolver& fluid, double dt_f, double courant, double t, bool force)
{
  const double limit = fluid.stable_dt(courant);
  if (dt_f > limit && !force)
    throw std::runtime_error("fluid step " + std::to_string(dt_f) + " s exceeds the CFL limit " +
                             std::to_string(limit) + " s at t = " + std::to_string(t) +
                             " s (Eq. 2.66); reduce time.fluid_dt");
}

Cadence::Cadence(const Case& c)
{
  check = std::max(1L, std::lround(c.check_interval / c.dt));
  snapshot = std::max(1L, std::lround(c.snapshot_interval / c.dt));
  checkpoint = std::max(1L, std::lround(c.checkpoint_interval / c.dt));
  const double series_dt = c.series_interval > 0 ? c.series_interval : c.snapshot_interval / 10.0;
  series = std::max(1L, std::lround(series_dt / c.dt));
}

long Cadence::steps_to_next(long k) const
{
  return std::min({series - k % series, check - k % check, snapshot - k % snapshot, checkpoint - k % checkpoint});
}

Simulation::Simulation(const Case& cs, const RunOptions& o) : c(cs), opt(o)
{
  setup_dem(c, dem);
  // A frozen bed (fixed_bed) steps the fluid alone: its step need not divide into DEM steps.
  if (c.fluid_enabled && c.kind != ExperimentKind::FixedBed) schedule = coupling_schedule(c);
}

FluidSolver& Simulation::add_fluid(ZBoundary bottom, ZBoundary top, bool hydrostatic)
{
  fluid = std::make_unique<FluidSolver>(make_fluid(c, bottom, top, hydrostatic));
  coupling = std::make_unique<Coupling>(dem, *fluid, drag_params(c), 0);
  coupling->linear_weights = c.void_fraction == VoidFractionMethod::DividedLinear;
  return *fluid;
}

void Simulation::fluid_step()
{
  coupling->deposit();
  if (fluid_source) fluid_source();
  fluid->step(schedule.fluid_dt);
  coupling->sample();
  if (particle_source) particle_source();
  ++fluid_steps;
  check_fluid_field(*fluid, schedule.fluid_dt, c.courant, dem.time(), opt.force);
}

bool Simulation::run(double t_origin, double duration, const Observer& obs)
{
  const long s0 = dem.steps_done();
  const long n_c = schedule.n_c;
  while (dem.time() - t_origin < duration - 0.5 * c.dt) {
    if (coupling && (dem.steps_done() - s0) % n_c == 0) {
      fluid_step();
      if (obs.after_fluid_step) obs.after_fluid_step();
    }
    // The steps up to the next fluid step, the observer's next look or the end in one batch
    // (advance fuses the end of each step with the opening of the next).
    const long k0 = dem.steps_done();
    long batch = obs.steps_to_next ? obs.steps_to_next(k0) : std::numeric_limits<long>::max();
    if (coupling) batch = std::min(batch, n_c - (k0 - s0) % n_c);
    batch = std::max(1L, std::min(batch, std::lround((duration - (dem.time() - t_origin)) / c.dt)));
    dem.advance(batch);
    if (obs.after_batch && obs.after_batch()) return true;
  }
  return false;
}

}  // namespace cakeflow
