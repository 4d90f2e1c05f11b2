// host/experiment_consolidation.cpp -- case kind `consolidation`: liquid pushed down through a LIVE
// bed (sec. 4.3.3.6, Figs. 4.9-4.10; Table 4.1 consolidation boundaries: top inlet at
// fluid.inlet_velocity, bottom p = 0 pressure outlet, periodic sides).
//
// As the reference (sec. 4.3.3.6: "first creating packed beds/cakes ... where the fluid and the
// attractive forces are neglected"), in three steps:
//  1. the bed is poured dry by the packing experiment (DIR/bed/; dry_pour_case), as the first
//     stage of fixed_bed with bed.source = "packing";
//  2. the settled bed is held still (velocities zeroed, no DEM steps) while the liquid is marched
//     to a steady through-flow with the full coupling (29-point void fraction, Eqs. 2.71-2.73;
//     drag, Eqs. 2.10-2.16 / 2.31; implicit split, Eq. 2.75): the pressure drop of the bed as it
//     was poured ("before");
//  3. the particles are released: the DEM advances N_c steps per fluid step (Eq. 2.65) with the
//     drag and the pressure-gradient force (Eq. 2.8) on every particle; the bottom wall (the filter)
//     holds them while the liquid leaves through the outlet. The bed rearranges (consolidates) or
//     stays; the run is steady once the particles are at rest (kinetic energy below N 1/2 m v^2 with
//     v = experiment.settle_velocity), at least experiment.min_flow_time has passed, and dp/H changed
//     by less than experiment.steady_tolerance (relative) between two checks ("after").
// pressure_drop_per_height is the reference's measure (sec. 4.3.1.2): the modified-pressure drop
// P = p - rho g.x from the outlet (z = 0) to the inlet over the bed height H, the top-particle
// centre; it is compared with Eq. 4.1 at the bed's own void_fraction_top (1 - V_p / (A H)).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "cakeflow/laws/sphere.hpp"
#include "coupling.hpp"
#include "guards.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "progress.hpp"
#include "restart.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

// Eq. 4.1 (Ergun with Fand's coefficients 182, 1.92) [Pa/m].
double ergun_41(double eps, double d, double mu, double rho, double u)
{
  return 182.0 * mu * (1 - eps) * (1 - eps) * u / (eps * eps * eps * d * d) +
         1.92 * (1 - eps) * rho * u * u / (eps * eps * eps * d);
}

// The bed as poured, measured before the liquid moves it.
struct PouredBed {
  BedMetrics metrics;
  double mass = 0.0;    // total particle mass [kg]
  double d_mean = 0.0;  // Eq. 2.15: the mass-weighted mean diameter <d> [m]
  double volume = 0.0;  // total particle volume [m^3] (buoyancy)
};

// Stage 2's result: the steady through-flow of the frozen bed.
struct FrozenFlow {
  double dpdz = 0.0;  // pressure drop per height [Pa/m]
  long steps = 0;     // fluid steps
  bool steady = false;
  double force[3] = {0, 0, 0};  // fluid force on the particles [N]
};

// Stage 3's result: the live bed.
struct LiveBed {
  double dpdz = 0.0, ke = 0.0, max_speed = 0.0, max_fluid_speed = 0.0;
  bool steady = false;
  long cg_total = 0;  // CG iterations over its fluid steps
};

// Stage 1 read back: the poured bed at rest in the liquid's DEM system (velocities zeroed).
PouredBed load_poured_bed(const Case& c, const std::string& checkpoint, DemSystem& dem,
                          std::vector<int>& coord, std::vector<double>& ovl)
{
  double t_bed;
  long s_bed;
  io::read_checkpoint(checkpoint, t_bed, s_bed, dem.particles);
  ParticleSoA& p = dem.particles;
  const Index n = p.size();
  for (Index i = 0; i < n; ++i) p.vx[i] = p.vy[i] = p.vz[i] = p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
  dem.set_time(t_bed, s_bed);
  dem.finalize(true);

  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  dem.contact_stats(coord, ovl);
  PouredBed b;
  b.metrics = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax);
  // Eq. 2.15: the mass-weighted mean diameter <d> (the diameter of Eq. 4.1 for a mixture; the
  // particle diameter for one species). Total particle volume for the buoyancy.
  double m_over_d = 0.0;
  for (Index i = 0; i < n; ++i) {
    b.mass += p.mass[i];
    m_over_d += p.mass[i] / (2.0 * p.radius[i]);
    b.volume += 4.0 / 3.0 * pi * std::pow(p.radius[i], 3);
  }
  b.d_mean = b.mass / m_over_d;
  return b;
}

// Stage 2: the bed frozen, the fluid alone marched to a steady through-flow (10 fluid steps within
// 1e-6 of each other).
FrozenFlow flow_through_frozen_bed(Simulation& sim, double bed_height)
{
  const Case& c = sim.c;
  const FluidSolver& fs = *sim.fluid;
  Progress bar0("consolidation: flow through the poured bed", c.time.end, !sim.opt.quiet);
  FrozenFlow r;
  double t = 0.0, prev = 0.0;
  int steady_count = 0;
  while (t < c.time.end * (1 - 1e-12)) {
    sim.fluid_step();
    t += sim.schedule.fluid_dt;
    ++r.steps;
    r.dpdz = modified_pressure_at(fs, c.domain.size[2]) / bed_height;
    steady_count = std::fabs(r.dpdz - prev) <= 1e-6 * std::fabs(r.dpdz) ? steady_count + 1 : 0;
    prev = r.dpdz;
    char extra[96];
    std::snprintf(extra, sizeof extra, "dp/H %.6g Pa/m", r.dpdz);
    bar0.update(t, extra);
    if (steady_count >= 10) {
      r.steady = true;
      break;
    }
  }
  bar0.finish(r.steady ? "steady" : "time.end reached before steady state");
  sim.coupling->total_fluid_force(r.force);
  return r;
}

// Stage 3: the particles released; runs until the bed is at rest and dp/H steady (see the top).
LiveBed release_bed(Simulation& sim, io::ResultWriter& out, std::vector<int>& coord,
                    std::vector<double>& ovl, double mass, double dpdz_before)
{
  const Case& c = sim.c;
  DemSystem& dem = sim.dem;
  FluidSolver& fs = *sim.fluid;
  ParticleSoA& p = dem.particles;
  const Index n = p.size();
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);
  // experiment.flow_ramp_time: the inlet velocity rises linearly from 0 to fluid.inlet_velocity
  // over that time after the release (0: the full flow at once, a step, as the reference's
  // constant inlet velocity); each fluid step takes the value at its end.
  const double ramp = c.experiment.flow_ramp_time, dt_f = sim.schedule.fluid_dt;
  auto inlet_at = [&](double since_release) {
    return ramp > 0.0 ? c.fluid.inlet_velocity * std::min(1.0, since_release / ramp)
                      : c.fluid.inlet_velocity;
  };
  fs.props.inlet_velocity = inlet_at(dt_f);
  const double ke_threshold =
      0.5 * mass * c.experiment.settle_velocity * c.experiment.settle_velocity;
  const Cadence every(c);
  const double t_flow0 = dem.time();
  const long s_flow0 = dem.steps_done();
  Progress bar("consolidation: live bed", c.time.end, !sim.opt.quiet);
  LiveBed r;
  r.dpdz = dpdz_before;
  double dpdz_check = dpdz_before;
  char info[128] = "";
  Observer obs;
  obs.after_fluid_step = [&] {
    r.cg_total += fs.last_cg().iterations;
    r.max_fluid_speed = std::max(r.max_fluid_speed, fs.max_speed());
    fs.props.inlet_velocity = inlet_at(dem.time() - t_flow0 + dt_f);
  };
  // Batches end at the next series row, steadiness check or snapshot (counted from the release).
  obs.steps_to_next = [&](long k0) { return every.steps_to_next(k0 - s_flow0); };
  obs.after_batch = [&] {
    const long kk = dem.steps_done() - s_flow0;
    if (kk % every.series == 0 || kk % every.check == 0) {
      const StepStats e = dem.energies();
      r.ke = e.ke_trans + (c.experiment.settle_rotation ? e.ke_rot : 0.0);
      dem.sync_host();
      double zmax = 0.0, v2max = 0.0;
      for (Index i = 0; i < n; ++i) {
        zmax = std::max(zmax, p.z[i]);
        v2max = std::max(v2max, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      }
      r.max_speed = std::max(r.max_speed, std::sqrt(v2max));
      r.dpdz = modified_pressure_at(fs, c.domain.size[2]) / zmax;
      if (kk % every.series == 0)
        out.series_row(dem.time(), {{"pressure_drop_per_height", r.dpdz},
                                    {"kinetic_energy", e.ke_trans},
                                    {"rotational_energy", e.ke_rot},
                                    {"z_top", zmax},
                                    {"max_particle_speed", std::sqrt(v2max)}});
      if (kk % every.check == 0) {
        if (dem.history_overflowed())
          throw CaseError(c.file, "particles.contact_capacity",
                          "a particle has more contacts than history slots; increase it");
        const bool dp_steady =
            std::fabs(r.dpdz - dpdz_check) <= c.experiment.steady_tolerance * std::fabs(r.dpdz);
        dpdz_check = r.dpdz;
        std::snprintf(info, sizeof info, "dp/H %.6g Pa/m, KE %.2e J (rest below %.2e)", r.dpdz,
                      r.ke, ke_threshold);
        if (dem.time() - t_flow0 >= ramp + c.experiment.min_flow_time && r.ke < ke_threshold &&
            dp_steady) {
          r.steady = true;
          return true;
        }
      }
    }
    if (kk % every.snapshot == 0) {
      dem.contact_stats(coord, ovl);
      out.snapshot(dem.time(), dem.steps_done(), p, &coord);
    }
    bar.update(dem.time() - t_flow0, info);
    return false;
  };
  sim.run(t_flow0, c.time.end, obs);
  bar.finish(r.steady ? "steady" : "time.end reached before steady state");
  return r;
}

// The summary of a consolidation run: the bed before (as poured) and after the liquid moved it.
ExperimentResult summarize(Simulation& sim, const PouredBed& poured, const FrozenFlow& frozen,
                           const LiveBed& live, const ExperimentResult& bed,
                           const std::vector<int>& coord, const std::vector<double>& ovl,
                           double t_flow0, long s_flow0)
{
  const Case& c = sim.c;
  const DemSystem& dem = sim.dem;
  const ParticleSoA& p = dem.particles;
  const Index n = p.size();
  const FluidSolver& fs = *sim.fluid;
  const FluidGrid& g = fs.grid;
  const FluidProps& pr = fs.props;
  const BedMetrics& before = poured.metrics;
  const double area = c.domain.size[0] * c.domain.size[1];
  const double U = c.fluid.inlet_velocity;
  const long fluid_steps = sim.fluid_steps - frozen.steps;
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  const BedMetrics after = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax);
  const double dpdz = modified_pressure_at(fs, c.domain.size[2]) / after.bed_height;
  double dpdz_int = 0.0, eps_int = 0.0;
  const int n_int = interior_gradient(fs, after.slab_lo, after.slab_hi, dpdz_int, eps_int);
  // In steady flow the drag and pressure forces on the particles, less their buoyancy, balance
  // the modified-pressure drop across the domain times its cross-section.
  double f[3];
  sim.coupling->total_fluid_force(f);
  const double buoyancy = -pr.rho * pr.g[2] * poured.volume;
  const long flow_steps = dem.steps_done() - s_flow0;

  ExperimentResult r;
  r.n_particles = n;
  r.steps = bed.steps + flow_steps;
  r.sim_time = dem.time() - t_flow0;
  r.particle_steps = bed.particle_steps + flow_steps * n;
  // The bed's measures, after (no suffix) and before the liquid moved it ("_before").
  auto bed_keys = [&](const BedMetrics& b, const std::string& suffix) {
    r.summary.set("void_fraction_top" + suffix, b.void_fraction_top)
        .set("void_fraction_bulk" + suffix, b.void_fraction_bulk)
        .set("bed_height" + suffix, b.bed_height)
        .set("coordination_mean" + suffix, b.coordination_mean);
  };
  r.summary.set("pressure_drop_per_height", dpdz)
      .set("pressure_drop_per_height_ergun",
           ergun_41(after.void_fraction_top, poured.d_mean, pr.mu, pr.rho, U));
  bed_keys(after, "");
  r.summary.set("max_overlap_ratio", after.max_overlap_ratio)
      .set("pressure_drop_per_height_before", frozen.dpdz)
      .set("pressure_drop_per_height_ergun_before",
           ergun_41(before.void_fraction_top, poured.d_mean, pr.mu, pr.rho, U));
  bed_keys(before, "_before");
  r.summary.set("fluid_force_on_particles", -(f[2] - buoyancy))
      .set("fluid_force_on_particles_before", -(frozen.force[2] - buoyancy))
      .set("pressure_force", modified_pressure_at(fs, c.domain.size[2]) * area)
      .set("pressure_drop", modified_pressure_at(fs, c.domain.size[2]))
      .set("interior_layers", static_cast<long>(n_int));
  if (n_int >= 2)
    r.summary.set("pressure_drop_per_height_interior", dpdz_int)
        .set("void_fraction_interior_cells", eps_int)
        .set("pressure_drop_per_height_ergun_bulk",
             ergun_41(after.void_fraction_bulk, poured.d_mean, pr.mu, pr.rho, U));
  r.summary.set("mean_diameter", poured.d_mean)
      .set("reynolds_number", pr.rho * U * poured.d_mean / pr.mu)
      .set("steady", live.steady)
      .set("steady_before", frozen.steady)
      .set("kinetic_energy", live.ke)
      .set("max_particle_speed", live.max_speed)
      .set("max_fluid_speed", live.max_fluid_speed)
      .set("drag_model", std::string(name_of(c.drag.model)))
      .set("fluid_dt", sim.schedule.fluid_dt)
      .set("coupling_interval", sim.schedule.n_c)
      .set("fluid_steps_before", frozen.steps)
      .set("fluid_steps", fluid_steps)
      .set("fluid_cells", static_cast<long>(g.ncell()))
      .set("cell_size_ratio", g.h[2] / poured.d_mean)
      .set("cg_iterations_mean",
           fluid_steps > 0 ? static_cast<double>(live.cg_total) / fluid_steps : 0.0)
      .set("pour_time", bed.sim_time)
      .set("flow_time", dem.time() - t_flow0);
  return r;
}

}  // namespace

ExperimentResult run_consolidation(const Case& c, const RunOptions& opt)
{
  // Fluid step: time.fluid_dt or 100 DEM steps, a whole multiple of dt (Eq. 2.65); checked before
  // the pour (the CFL limit needs the poured bed's void fraction, below).
  coupling_schedule(c);

  // 1. The dry pour (DIR/bed/; --restart DIR/bed/checkpoint.h5 reuses a poured bed).
  RunOptions bed_opt = opt;
  bed_opt.out_dir = (std::filesystem::path(opt.out_dir) / "bed").string();
  bed_opt.files = nullptr;  // the bed is its own result set, visible when the pour ends
  bed_opt.stage = true;
  const ExperimentResult bed = run_packing(dry_pour_case(c), bed_opt);

  // 2. The bed, at rest, in the liquid.
  Simulation sim(c, opt);  // the liquid's contact table (restitution_model) and lubrication
  DemSystem& dem = sim.dem;
  std::vector<int> coord;
  std::vector<double> ovl;
  const PouredBed poured = load_poured_bed(
      c, (std::filesystem::path(bed_opt.out_dir) / "checkpoint.h5").string(), dem, coord, ovl);
  const BedMetrics& before = poured.metrics;
  const ParticleSoA& p = dem.particles;

  FluidSolver& fs = sim.add_fluid(ZBoundary::Outlet, ZBoundary::Inlet, false);
  const FluidGrid& g = fs.grid;
  const FluidProps& pr = fs.props;
  // Start from the hydrostatic field of a column whose bottom face is at p = 0 (the outlet).
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) fs.p[g.cell(i, j, k)] = pr.rho * pr.g[2] * (k + 0.5) * g.h[2];
  sim.coupling->deposit();
  fs.sync_host(FluidSync::Check);  // the deposition's eps (device path)
  double emin = 1.0;
  for (double e : fs.eps) emin = std::min(emin, e);
  // The fluid step below the CFL limit (Eq. 2.66) at twice the interstitial speed in the densest
  // cell, and the explicit viscous limit.
  check_fluid_step(c, fs, sim.schedule.fluid_dt, c.fluid.inlet_velocity, emin, 2.0,
                   "twice the interstitial speed in the densest cell", opt.force);

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  const FrozenFlow frozen = flow_through_frozen_bed(sim, before.bed_height);

  // 3. The live bed.
  const double t_flow0 = dem.time();
  const long s_flow0 = dem.steps_done();
  const LiveBed live = release_bed(sim, out, coord, ovl, poured.mass, frozen.dpdz);

  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);
  write_fluid_output(opt.out_dir, dem.time(), fs, opt.files);
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  const CakeVoid cv = cake_void(p, dem.box, dmax, &fs, 0.0);  // the bed after the flow
  write_void_profiles(out, cv);
  out.close(opt.files);
  dem.pack_history();
  io::CheckpointMeta meta;
  meta.identity = restart_identity(c);
  meta.run_id = new_run_id();
  write_final_checkpoint(opt, dem.time(), dem.steps_done(), p, meta);
  ExperimentResult r = summarize(sim, poured, frozen, live, bed, coord, ovl, t_flow0, s_flow0);
  // The cake measures of the bed after the flow (packing_metrics.hpp): k and alpha from the
  // interior gradient and its cells' void fraction, at Eq. 2.15's mean diameter; w = M / A.
  cake_void_keys(r.summary, cv);
  if (r.summary.has("pressure_drop_per_height_interior"))
    cake_flow_keys(
        r.summary,
        {pr.mu, pr.rho, c.fluid.inlet_velocity, poured.d_mean, poured.mass / poured.volume,
         r.summary.number("pressure_drop_per_height_interior"),
         r.summary.number("void_fraction_interior_cells"), r.summary.number("pressure_drop"),
         poured.mass / (c.domain.size[0] * c.domain.size[1])});
  return r;
}

}  // namespace cakeflow
