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

#include "coupling.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "progress.hpp"
#include "run.hpp"

namespace cakeflow {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Modified pressure P = p - rho g.x at height z: layer means, linear between layer centres
// (extrapolated above the top centre); P = 0 at the outlet face z = 0 (Table 4.1).
double modified_pressure_at(const FluidSolver& fs, double z)
{
  const FluidGrid& g = fs.grid;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  auto layer = [&](int k) {
    double s = 0.0;
    for (Index a = 0; a < nl; ++a) s += fs.p[a + nl * k];
    return s / static_cast<double>(nl) - fs.props.rho * fs.props.g[2] * (k + 0.5) * g.h[2];
  };
  const double kz = z / g.h[2] - 0.5;
  if (kz <= 0.0) return layer(0) * z / (0.5 * g.h[2]);
  const int k0 = std::min(static_cast<int>(kz), g.nz - 2);
  const double w = kz - k0;
  return (1 - w) * layer(k0) + w * layer(k0 + 1);
}

// Inside the bed, away from the filter and the bed top: the least-squares slope of the layer-mean
// modified pressure over the fluid layers whose centres lie in [lo, hi], and the mean void fraction
// of those layers. Returns the number of layers (the slope needs 2).
int interior_gradient(const FluidSolver& fs, double lo, double hi, double& dpdz, double& eps_mean)
{
  const FluidGrid& g = fs.grid;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  double sz = 0, sp = 0, szz = 0, szp = 0, se = 0;
  int n = 0;
  for (int k = 0; k < g.nz; ++k) {
    const double z = (k + 0.5) * g.h[2];
    if (z < lo || z > hi) continue;
    double pm = 0.0, e = 0.0;
    for (Index a = 0; a < nl; ++a) {
      pm += fs.p[a + nl * k];
      e += fs.eps[a + nl * k];
    }
    pm = pm / static_cast<double>(nl) - fs.props.rho * fs.props.g[2] * z;
    sz += z;
    sp += pm;
    szz += z * z;
    szp += z * pm;
    se += e / static_cast<double>(nl);
    ++n;
  }
  dpdz = n >= 2 ? (n * szp - sz * sp) / (n * szz - sz * sz) : 0.0;  // P rises upwards (inlet on top)
  eps_mean = n > 0 ? se / n : 0.0;
  return n;
}

// Eq. 4.1 (Ergun with Fand's coefficients 182, 1.92) [Pa/m].
double ergun_41(double eps, double d, double mu, double rho, double u)
{
  return 182.0 * mu * (1 - eps) * (1 - eps) * u / (eps * eps * eps * d * d) +
         1.92 * (1 - eps) * rho * u * u / (eps * eps * eps * d);
}

}  // namespace

ExperimentResult run_consolidation(const Case& c, const RunOptions& opt)
{
  // Fluid step: time.fluid_dt or 100 DEM steps, a whole multiple of dt (Eq. 2.65); checked before
  // the pour (the CFL limit needs the poured bed's void fraction, below).
  const double dt_f = c.fluid_dt > 0.0 ? c.fluid_dt : 100.0 * c.dt;
  const long n_c = std::max(1L, std::lround(dt_f / c.dt));
  if (std::fabs(n_c * c.dt - dt_f) > 1e-9 * dt_f)
    throw CaseError(c.file, "time.fluid_dt", "must be a whole multiple of time.dt (Eq. 2.65)");

  // 1. The dry pour (DIR/bed/; --restart DIR/bed/checkpoint.h5 reuses a poured bed).
  RunOptions bed_opt = opt;
  bed_opt.out_dir = (std::filesystem::path(opt.out_dir) / "bed").string();
  const ExperimentResult bed = run_packing(dry_pour_case(c), bed_opt);

  // 2. The bed, at rest, in the liquid.
  DemSystem dem;
  setup_dem(c, dem);  // the liquid's contact table (restitution_model) and lubrication
  double t_bed;
  long s_bed;
  io::read_checkpoint((std::filesystem::path(bed_opt.out_dir) / "checkpoint.h5").string(), t_bed,
                      s_bed, dem.particles);
  ParticleSoA& p = dem.particles;
  const Index n = p.size();
  for (Index i = 0; i < n; ++i) p.vx[i] = p.vy[i] = p.vz[i] = p.wx[i] = p.wy[i] = p.wz[i] = 0.0;
  dem.set_time(t_bed, s_bed);
  dem.finalize(true);

  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  std::vector<int> coord;
  std::vector<double> ovl;
  dem.contact_stats(coord, ovl);
  const BedMetrics before = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax);
  // Eq. 2.15: the mass-weighted mean diameter <d> (the diameter of Eq. 4.1 for a mixture; the
  // particle diameter for one species). Total particle volume for the buoyancy.
  double msum = 0.0, m_over_d = 0.0, vsum = 0.0;
  for (Index i = 0; i < n; ++i) {
    msum += p.mass[i];
    m_over_d += p.mass[i] / (2.0 * p.radius[i]);
    vsum += 4.0 / 3.0 * kPi * std::pow(p.radius[i], 3);
  }
  const double d_mean = msum / m_over_d;

  FluidSolver fs = make_fluid(c, ZBoundary::Outlet, ZBoundary::Inlet, false);
  const FluidGrid& g = fs.grid;
  const FluidProps& pr = fs.props;
  // Start from the hydrostatic field of a column whose bottom face is at p = 0 (the outlet).
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) fs.p[g.cell(i, j, k)] = pr.rho * pr.g[2] * (k + 0.5) * g.h[2];
  Coupling coupling(dem, fs, drag_params(c));
  coupling.linear_weights = c.void_fraction == "divided_linear";
  coupling.deposit();
  double emin = 1.0;
  for (double e : fs.eps) emin = std::min(emin, e);

  // The fluid step below the CFL limit (Eq. 2.66) at twice the interstitial speed in the densest
  // cell, and the explicit viscous limit.
  {
    const double dt_visc = 0.8 / (2.0 * (pr.mu / pr.rho) *
                                  (1 / (g.h[0] * g.h[0]) + 1 / (g.h[1] * g.h[1]) + 1 / (g.h[2] * g.h[2])));
    const double dt_cfl = c.courant * std::min({g.h[0], g.h[1], g.h[2]}) / (3.0 * 2.0 * c.inlet_velocity / emin);
    const double dt_limit = std::min(dt_visc, dt_cfl);
    if (dt_f > dt_limit && !opt.force) {
      char m[256];
      std::snprintf(m, sizeof m,
                    "%.3g s exceeds the fluid stability limit %.3g s (CFL %.2f at twice the interstitial "
                    "speed %.3g m/s, Eq. 2.66; explicit viscous %.3g s); reduce it or pass --force",
                    dt_f, dt_limit, c.courant, c.inlet_velocity / emin, dt_visc);
      throw CaseError(c.file, "time.fluid_dt", m);
    }
  }

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", c.kind);
  const double area = c.size[0] * c.size[1];
  const double U = c.inlet_velocity;

  // 2. Frozen bed: the fluid alone, to a steady through-flow (10 fluid steps within 1e-6).
  Progress bar0("consolidation: flow through the poured bed", c.end, !opt.quiet);
  double t = 0.0, dpdz_before = 0.0, prev = 0.0;
  long frozen_steps = 0;
  int steady_count = 0;
  bool frozen_steady = false;
  while (t < c.end * (1 - 1e-12)) {
    coupling.fluid_step(dt_f);
    t += dt_f;
    ++frozen_steps;
    dpdz_before = modified_pressure_at(fs, c.size[2]) / before.bed_height;
    steady_count = std::fabs(dpdz_before - prev) <= 1e-6 * std::fabs(dpdz_before) ? steady_count + 1 : 0;
    prev = dpdz_before;
    char extra[96];
    std::snprintf(extra, sizeof extra, "dp/H %.6g Pa/m", dpdz_before);
    bar0.update(t, extra);
    if (steady_count >= 10) {
      frozen_steady = true;
      break;
    }
  }
  bar0.finish(frozen_steady ? "steady" : "time.end reached before steady state");
  double f0[3];
  coupling.total_fluid_force(f0);

  // 3. The live bed.
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);
  const double ke_threshold = 0.5 * msum * c.settle_velocity * c.settle_velocity;
  const long check_every = std::max(1L, std::lround(c.check_interval / c.dt));
  const long snap_every = std::max(1L, std::lround(c.snapshot_interval / c.dt));
  const double series_dt = c.series_interval > 0 ? c.series_interval : c.snapshot_interval / 10.0;
  const long series_every = std::max(1L, std::lround(series_dt / c.dt));
  const double t_flow0 = dem.time();
  const long s_flow0 = dem.steps_done();
  Progress bar("consolidation: live bed", c.end, !opt.quiet);
  double dpdz = dpdz_before, dpdz_check = dpdz_before, ke = 0.0, max_speed = 0.0, max_fluid_speed = 0.0;
  bool steady = false;
  long fluid_steps = 0, cg_total = 0;
  char info[128] = "";
  while (dem.time() - t_flow0 < c.end - 0.5 * c.dt) {
    const long k = dem.steps_done() - s_flow0;
    if (k % n_c == 0) {
      coupling.fluid_step(dt_f);
      ++fluid_steps;
      cg_total += fs.last_cg().iterations;
      max_fluid_speed = std::max(max_fluid_speed, fs.max_speed());
      if (dt_f > fs.stable_dt(c.courant) && !opt.force)
        throw std::runtime_error("fluid step " + std::to_string(dt_f) + " s exceeds the CFL limit " +
                                 std::to_string(fs.stable_dt(c.courant)) + " s at t = " +
                                 std::to_string(dem.time()) + " s (Eq. 2.66); reduce time.fluid_dt");
    }
    dem.step();
    const long kk = k + 1;
    if (kk % series_every == 0 || kk % check_every == 0) {
      const StepStats e = dem.energies();
      ke = e.ke_trans + (c.settle_rotation ? e.ke_rot : 0.0);
      dem.sync_host();
      double zmax = 0.0, v2max = 0.0;
      for (Index i = 0; i < n; ++i) {
        zmax = std::max(zmax, p.z[i]);
        v2max = std::max(v2max, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
      }
      max_speed = std::max(max_speed, std::sqrt(v2max));
      dpdz = modified_pressure_at(fs, c.size[2]) / zmax;
      if (kk % series_every == 0)
        out.series_row(dem.time(), {{"pressure_drop_per_height", dpdz}, {"kinetic_energy", e.ke_trans},
                                    {"rotational_energy", e.ke_rot}, {"z_top", zmax},
                                    {"max_particle_speed", std::sqrt(v2max)}});
      if (kk % check_every == 0) {
        if (dem.history_overflowed())
          throw CaseError(c.file, "particles.contact_capacity",
                          "a particle has more contacts than history slots; increase it");
        const bool dp_steady = std::fabs(dpdz - dpdz_check) <= c.steady_tolerance * std::fabs(dpdz);
        dpdz_check = dpdz;
        std::snprintf(info, sizeof info, "dp/H %.6g Pa/m, KE %.2e J (rest below %.2e)", dpdz, ke, ke_threshold);
        if (dem.time() - t_flow0 >= c.min_flow_time && ke < ke_threshold && dp_steady) {
          steady = true;
          break;
        }
      }
    }
    if (kk % snap_every == 0) {
      dem.contact_stats(coord, ovl);
      out.snapshot(dem.time(), dem.steps_done(), p, &coord);
    }
    bar.update(dem.time() - t_flow0, info);
  }
  bar.finish(steady ? "steady" : "time.end reached before steady state");

  dem.contact_stats(coord, ovl);
  out.snapshot(dem.time(), dem.steps_done(), p, &coord);
  write_fluid_output(opt.out_dir, dem.time(), fs);
  out.close();
  dem.pack_history();
  io::write_checkpoint((std::filesystem::path(opt.out_dir) / "checkpoint.h5").string(), dem.time(),
                       dem.steps_done(), p);

  const BedMetrics after = bed_metrics(p, dem.box, coord, ovl, 3.0 * dmax);
  dpdz = modified_pressure_at(fs, c.size[2]) / after.bed_height;
  double dpdz_int = 0.0, eps_int = 0.0;
  const int n_int = interior_gradient(fs, after.slab_lo, after.slab_hi, dpdz_int, eps_int);
  // In steady flow the drag and pressure forces on the particles, less their buoyancy, balance
  // the modified-pressure drop across the domain times its cross-section.
  double f[3];
  coupling.total_fluid_force(f);
  const double buoyancy = -pr.rho * pr.g[2] * vsum;
  const long flow_steps = dem.steps_done() - s_flow0;

  ExperimentResult r;
  r.n_particles = n;
  r.steps = bed.steps + flow_steps;
  r.sim_time = dem.time() - t_flow0;
  r.particle_steps = bed.particle_steps + flow_steps * n;
  r.summary.set("pressure_drop_per_height", dpdz)
      .set("pressure_drop_per_height_ergun", ergun_41(after.void_fraction_top, d_mean, pr.mu, pr.rho, U))
      .set("void_fraction_top", after.void_fraction_top)
      .set("void_fraction_bulk", after.void_fraction_bulk)
      .set("bed_height", after.bed_height)
      .set("coordination_mean", after.coordination_mean)
      .set("max_overlap_ratio", after.max_overlap_ratio)
      .set("pressure_drop_per_height_before", dpdz_before)
      .set("pressure_drop_per_height_ergun_before", ergun_41(before.void_fraction_top, d_mean, pr.mu, pr.rho, U))
      .set("void_fraction_top_before", before.void_fraction_top)
      .set("void_fraction_bulk_before", before.void_fraction_bulk)
      .set("bed_height_before", before.bed_height)
      .set("coordination_mean_before", before.coordination_mean)
      .set("fluid_force_on_particles", -(f[2] - buoyancy))
      .set("fluid_force_on_particles_before", -(f0[2] - buoyancy))
      .set("pressure_force", modified_pressure_at(fs, c.size[2]) * area)
      .set("pressure_drop", modified_pressure_at(fs, c.size[2]))
      .set("interior_layers", static_cast<long>(n_int));
  if (n_int >= 2)
    r.summary.set("pressure_drop_per_height_interior", dpdz_int)
        .set("void_fraction_interior_cells", eps_int)
        .set("pressure_drop_per_height_ergun_bulk", ergun_41(after.void_fraction_bulk, d_mean, pr.mu, pr.rho, U));
  r.summary.set("mean_diameter", d_mean)
      .set("reynolds_number", pr.rho * U * d_mean / pr.mu)
      .set("steady", steady)
      .set("steady_before", frozen_steady)
      .set("kinetic_energy", ke)
      .set("max_particle_speed", max_speed)
      .set("max_fluid_speed", max_fluid_speed)
      .set("drag_model", c.drag_model)
      .set("fluid_dt", dt_f)
      .set("coupling_interval", n_c)
      .set("fluid_steps_before", frozen_steps)
      .set("fluid_steps", fluid_steps)
      .set("fluid_cells", static_cast<long>(g.ncell()))
      .set("cell_size_ratio", g.h[2] / d_mean)
      .set("cg_iterations_mean", fluid_steps > 0 ? static_cast<double>(cg_total) / fluid_steps : 0.0)
      .set("pour_time", bed.sim_time)
      .set("flow_time", dem.time() - t_flow0);
  return r;
}

}  // namespace cakeflow
