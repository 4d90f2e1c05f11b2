// host/experiment_suspension.cpp -- case kind `suspension`: homogeneous hindered settling of a
// uniform suspension in a box periodic in x, y and z (no walls), two-way coupled. The mixture's
// weight is carried by a uniform mean pressure gradient G = rho_mix g imposed on both phases (Model A:
// the fluid feels -eps G, each particle -V_p G), so the mixture does not accelerate and the volume
// momentum stays zero. A batch sedimentation (Richardson-Zaki, u_t eps^n) is the frame of zero
// VOLUME flux; the box drifts against it at j = eps <u> + (1 - eps) <v> (the zero-momentum frame
// has eps rho_f <u> = -(1 - eps) rho_p <v>), so the suspension velocity is <v> - j.
#include <cmath>
#include <cstdio>

#include "cakeflow/laws/settling.hpp"
#include "cakeflow/laws/sphere.hpp"
#include "coupling.hpp"
#include "insertion.hpp"
#include "output.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

// Richardson-Zaki exponent from the terminal Reynolds number (Richardson & Zaki 1954, d/D -> 0).
double richardson_zaki_n(double re)
{
  if (re < 0.2) return 4.65;
  if (re < 1.0) return 4.4 * std::pow(re, -0.03);
  if (re < 500.0) return 4.4 * std::pow(re, -0.1);
  return 2.4;
}

// Terminal velocity of one sphere on the standard drag curve, C_D = 24/Re (1 + 0.15 Re^0.687)
// (Schiller-Naumann, within a few per cent of measured drag up to Re ~ 800; at Re < 1 it is the
// Oseen-corrected Stokes law, where Turton-Clark's fit is 5-8 % low), by fixed-point iteration.
double terminal_velocity_standard(double d, double rho_p, double rho_f, double mu, double g)
{
  const double stokes = (rho_p - rho_f) * g * d * d / (18.0 * mu);
  double u = stokes;
  for (int it = 0; it < 200; ++it) u = stokes / (1.0 + 0.15 * std::pow(rho_f * u * d / mu, 0.687));
  return u;
}

}  // namespace

ExperimentResult run_suspension(const Case& c, const RunOptions& opt)
{
  if (c.species.size() != 1)
    throw CaseError(c.file, "species", "a suspension case takes one species");
  const SpeciesSpec& sp = c.species.front();
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  insert_particles(c, dem.box, dem.particles);
  ParticleSoA& p = dem.particles;
  const Index n = p.size();
  if (n == 0) throw CaseError(c.file, "species", "the case inserts no particles");
  const double u_t = turton_clark_velocity(sp.diameter, sp.density, c.fluid.density,
                                           c.fluid.viscosity, std::fabs(c.domain.gravity[2]));
  check_time_step(c, std::max(4.0 * u_t, 1e-3), opt.force);
  dem.finalize();

  const double box_volume = c.domain.size[0] * c.domain.size[1] * c.domain.size[2];
  double solid = 0.0;
  for (Index i = 0; i < n; ++i) solid += 4.0 / 3.0 * pi * std::pow(p.radius[i], 3);
  const double eps_mean = 1.0 - solid / box_volume;
  const double rho_mix = eps_mean * c.fluid.density + (1.0 - eps_mean) * sp.density;
  double G[3];
  for (int a = 0; a < 3; ++a) G[a] = rho_mix * c.domain.gravity[a];

  FluidSolver& fluid = sim.add_fluid(ZBoundary::Periodic, ZBoundary::Periodic, false);
  const FluidGrid& g = fluid.grid;
  Coupling& coupling = *sim.coupling;
  sim.fluid_source = [&] {  // -eps G on the fluid
    for (Index k = 0; k < g.ncell(); ++k) {
      fluid.fx[k] = -fluid.eps[k] * G[0];
      fluid.fy[k] = -fluid.eps[k] * G[1];
      fluid.fz[k] = -fluid.eps[k] * G[2];
    }
  };
  sim.particle_source = [&] {  // -V_p G on the particles
    for (Index i = 0; i < n; ++i) {
      const double vp = 4.0 / 3.0 * pi * std::pow(p.radius[i], 3);
      const Id id = p.id[i];
      coupling.fx[id] -= vp * G[0];
      coupling.fy[id] -= vp * G[1];
      coupling.fz[id] -= vp * G[2];
    }
  };

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("suspension", c.time.end, !opt.quiet);
  // The suspension velocity is averaged over the second half of the run (the first half lets the
  // particles reach their hindered velocity and the fluid its return flow).
  double sum_v = 0.0, sum_flux = 0.0, t = 0.0;
  long samples = 0;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  Observer obs;  // once per coupling interval
  obs.after_batch = [&] {
    t = dem.time();
    dem.sync_host();
    double vz = 0.0, solid_flux = 0.0;
    for (Index i = 0; i < n; ++i) {
      vz += p.vz[i];
      solid_flux += 4.0 / 3.0 * pi * std::pow(p.radius[i], 3) * p.vz[i];
    }
    vz /= static_cast<double>(n);
    solid_flux /= box_volume;
    fluid.sync_host(FluidSync::Output);  // eps and w below (device path: counted)
    double flux = 0.0;                   // superficial fluid flux through the z-faces of one layer
    for (Index a = 0; a < nl; ++a)
      flux += 0.5 * (fluid.eps[a] + fluid.eps[a + nl * (g.nz - 1)]) * fluid.w[a];
    flux /= static_cast<double>(nl);
    const double j = flux + solid_flux;  // mixture volume flux
    if (t >= 0.5 * c.time.end) {
      sum_v += vz - j;
      sum_flux += j;
      ++samples;
    }
    out.series_row(
        t, {{"mean_particle_velocity_z", vz}, {"fluid_flux_z", flux}, {"volume_flux_z", j}});
    char extra[96];
    std::snprintf(extra, sizeof extra, "<v> %.4e m/s", -vz);
    bar.update(t, extra);
    return false;
  };
  out.snapshot(dem.time(), dem.steps_done(), p);  // the start and the end state
  sim.run(0.0, c.time.end, obs);
  out.snapshot(dem.time(), dem.steps_done(), p);
  const long steps = dem.steps_done();
  bar.finish();
  write_fluid_output(opt.out_dir, t, fluid, opt.files);
  out.close(opt.files);

  const double us = samples > 0 ? -sum_v / samples : 0.0;
  const double u_sn = terminal_velocity_standard(sp.diameter, sp.density, c.fluid.density,
                                                 c.fluid.viscosity, std::fabs(c.domain.gravity[2]));
  const double re_t = c.fluid.density * u_sn * sp.diameter / c.fluid.viscosity;
  const double nrz = richardson_zaki_n(re_t);
  ExperimentResult r;
  r.n_particles = n;
  r.steps = steps;
  r.sim_time = t;
  r.particle_steps = steps * n;
  r.summary.set("suspension_velocity", us)
      .set("void_fraction", eps_mean)
      .set("terminal_velocity", u_sn)
      .set("terminal_velocity_turton_clark", u_t)
      .set("terminal_reynolds_number", re_t)
      .set("richardson_zaki_exponent", nrz)
      .set("richardson_zaki_velocity", u_sn * std::pow(eps_mean, nrz))
      .set("mixture_volume_flux", samples > 0 ? sum_flux / samples : 0.0)
      .set("drag_model", std::string(name_of(c.drag.model)))
      .set("fluid_dt", sim.schedule.fluid_dt)
      .set("coupling_interval", sim.schedule.n_c);
  return r;
}

}  // namespace cakeflow
