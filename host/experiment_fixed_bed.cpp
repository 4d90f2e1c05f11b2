// host/experiment_fixed_bed.cpp -- case kind `fixed_bed`: liquid pushed through a frozen bed
// (sec. 4.3.1.2, second stage; Table 4.1 consolidation boundaries: top inlet, bottom p = 0 outlet).
//
// This version prescribes the bed: a uniform void fraction bed.void_fraction up to bed.height (the
// cell that the bed top cuts gets the volume-weighted value), particles at rest, the drag
// coefficient of each cell from drag.model with the cell's interstitial slip (Eqs. 2.10-2.16, 2.31).
// The fluid is marched in time until the pressure drop is steady, and reported as the gradient of
// the modified pressure P = p - rho g.x over the bed (the Ergun quantity of Eq. 4.1).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "fluid.hpp"
#include "cakeflow/laws/sphere.hpp"
#include "coupling.hpp"
#include "cakeflow/laws/drag.hpp"
#include "output.hpp"
#include "packing_metrics.hpp"
#include "progress.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

namespace {

// beta = (1 - eps) k [kg/(m^3 s)] of a cell with void fraction eps and interstitial slip
// (particles at rest; k per unit particle volume, cakeflow/laws/drag.hpp).
double cell_drag(const Case& c, double eps, double d, double slip)
{
  if (eps >= 1.0) return 0.0;
  const double mu = c.fluid.viscosity, rho = c.fluid.density;
  double k;
  switch (c.drag.model) {
    case DragLaw::Beetstra: k = drag::beetstra_mono(eps, d, mu, rho, slip); break;
    case DragLaw::Ergun:
      k = drag::ergun(eps, d, mu, rho, slip, c.drag.ergun_viscous, c.drag.ergun_inertial);
      break;
    case DragLaw::ErgunFand: {
      double A, B;
      drag::fand_coefficients(drag::reynolds(eps, rho, slip, d, mu), A, B);
      k = drag::ergun(eps, d, mu, rho, slip, A, B);
      break;
    }
    case DragLaw::DiFelice: k = drag::di_felice(eps, d, mu, rho, slip); break;
    case DragLaw::Gidaspow:
    default: k = drag::gidaspow(eps, d, mu, rho, slip); break;
  }
  return (1.0 - eps) * k;
}

// Least-squares slope of the layer-mean modified pressure over the layers inside the bed.
double bed_pressure_gradient(const FluidSolver& fs, const Case& c, int layers)
{
  const FluidGrid& g = fs.grid;
  double sz = 0, sp = 0, szz = 0, szp = 0;
  for (int k = 0; k < layers; ++k) {
    const double z = (k + 0.5) * g.h[2];
    double pm = 0.0;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double x = (i + 0.5) * g.h[0], y = (j + 0.5) * g.h[1];
        pm += fs.p[g.cell(i, j, k)] -
              c.fluid.density *
                  (c.domain.gravity[0] * x + c.domain.gravity[1] * y + c.domain.gravity[2] * z);
      }
    pm /= static_cast<double>(g.nx) * g.ny;
    sz += z;
    sp += pm;
    szz += z * z;
    szp += z * pm;
  }
  const double n = layers;
  return (n * szp - sz * sp) / (n * szz - sz * sz);
}

// The prescribed bed: eps below bed.height, volume-weighted in the cut cell; clear liquid above.
// Returns the number of whole bed layers; adds the bed's volume and void volume in layer units.
int prescribe_bed(const Case& c, FluidSolver& fs, double& bed_volume, double& bed_eps_volume)
{
  const FluidGrid& g = fs.grid;
  int full_layers = 0;
  for (int k = 0; k < g.nz; ++k) {
    const double z0 = k * g.h[2], z1 = z0 + g.h[2];
    const double frac = std::clamp((c.bed.height - z0) / g.h[2], 0.0, 1.0);
    if (z1 <= c.bed.height * (1 + 1e-12)) ++full_layers;
    const double e = 1.0 - (1.0 - c.bed.void_fraction) * frac;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) fs.eps[g.cell(i, j, k)] = e;
    bed_volume += frac;
    bed_eps_volume += frac * c.bed.void_fraction;
  }
  if (full_layers < 2)
    throw CaseError(c.file, "bed.height",
                    "the bed must span at least 2 fluid cells in z (it spans " +
                        std::to_string(full_layers) + ")");
  return full_layers;
}

// The cake of the prescribed bed (packing_metrics.hpp): its cells' void fraction over height
// (result.h5 /profiles/void_fraction_cells), the layers wholly below bed.height as the cake's cells,
// and k and alpha from the gradient over the bed's whole layers (Darcy, Ruth) beside Kozeny-Carman
// and Eq. 4.1 at bed.void_fraction; w = rho_s (1 - eps) bed.height.
void uniform_bed_cake(const Case& c, const FluidSolver& fs, double dpdz, io::ResultWriter& out,
                      JsonObject& summary)
{
  const VoidProfile cells = cell_void_profile(fs);
  out.profile("void_fraction_cells", cells.eps, cells.z_lo, cells.bin, "1",
              "layer mean of the fluid cells' void fraction (the prescribed bed)");
  double eps_cells = 0.0;
  const int layers = cake_cell_void_fraction(cells, c.bed.height, eps_cells);
  summary.set("void_fraction_cake_cells", eps_cells)
      .set("cake_cell_layers", static_cast<long>(layers))
      .set("cell_layer_height", cells.bin);
  const double rho_s = c.species.front().density, e = c.bed.void_fraction;
  cake_flow_keys(summary,
                 {c.fluid.viscosity, c.fluid.density, c.fluid.inlet_velocity,
                  c.species.front().diameter, rho_s, dpdz, e,
                  modified_pressure_at(fs, c.domain.size[2]), rho_s * (1.0 - e) * c.bed.height});
}

// The cake of a poured bed (packing_metrics.hpp): the void fraction profiles into result.h5, the
// cells inside the cake, and k and alpha from the interior gradient (3 d above the filter to 3 d
// below the top particle, as pressure_drop_per_height_interior) and its cells' void fraction;
// rho_s = M / V_p, w = M / A.
void packed_bed_cake(const Case& c, const ParticleSoA& p, const Box& box, const FluidSolver& fs,
                     io::ResultWriter& out, JsonObject& summary)
{
  const double d = c.species.front().diameter;
  const CakeVoid cv = cake_void(p, box, d, &fs, 0.0);
  write_void_profiles(out, cv);
  cake_void_keys(summary, cv);
  double mass = 0.0, volume = 0.0;
  for (Index i = 0; i < p.size(); ++i) {
    mass += p.mass[i];
    volume += 4.0 / 3.0 * pi * std::pow(p.radius[i], 3);
  }
  double dpdz = 0.0, eps = 0.0;
  if (interior_gradient(fs, 3.0 * d, cv.bed_height - 3.0 * d, dpdz, eps) >= 2)
    cake_flow_keys(summary,
                   {fs.props.mu, fs.props.rho, c.fluid.inlet_velocity, d, mass / volume, dpdz, eps,
                    modified_pressure_at(fs, c.domain.size[2]), mass / (box.len[0] * box.len[1])});
}

}  // namespace

ExperimentResult run_fixed_bed_packed(const Case& c, const RunOptions& opt);

ExperimentResult run_fixed_bed(const Case& c, const RunOptions& opt)
{
  if (c.bed.source == BedSource::Packing) return run_fixed_bed_packed(c, opt);
  if (c.species.size() != 1)
    throw CaseError(
        c.file, "species",
        "a fixed_bed with a prescribed void fraction takes one species (its diameter sets the drag)");
  const double d = c.species.front().diameter;
  FluidSolver fs = make_fluid(c, ZBoundary::Outlet, ZBoundary::Inlet, false);
  const FluidGrid& g = fs.grid;

  double bed_volume = 0.0, bed_eps_volume = 0.0;
  const int full_layers = prescribe_bed(c, fs, bed_volume, bed_eps_volume);
  fs.eps_old = fs.eps;

  // Fluid step: time.fluid_dt, or half the stability limit (Eq. 2.66) at the bed's interstitial
  // velocity (u_bed on every axis).
  const double u_bed = c.fluid.inlet_velocity / c.bed.void_fraction;
  const double dt =
      frozen_bed_fluid_dt(c, fs, u_bed, 1.0, 1.0, "the bed's interstitial speed", opt.force);

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("fixed_bed", c.time.end, !opt.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  double t = 0.0, dpdz = 0.0, dpdz_prev = 0.0;
  long steps = 0, cg_total = 0;
  int cg_max = 0, steady_count = 0;
  bool steady = false;
  const Index nc = g.ncell(), nl = static_cast<Index>(g.nx) * g.ny;
  while (t < c.time.end * (1 - 1e-12)) {
    // Drag coefficient from the cell-centred interstitial slip (particles at rest).
    for (Index cc = 0; cc < nc; ++cc) {
      const int i = static_cast<int>(cc % g.nx), j = static_cast<int>((cc / g.nx) % g.ny);
      const Index cx = g.cell((i + 1) % g.nx, j, static_cast<int>(cc / nl));
      const Index cy = g.cell(i, (j + 1) % g.ny, static_cast<int>(cc / nl));
      const double uc = 0.5 * (fs.u[cc] + fs.u[cx]), vc = 0.5 * (fs.v[cc] + fs.v[cy]);
      const double wc = 0.5 * (fs.w[cc] + fs.w[cc + nl]);
      const double slip = std::sqrt(uc * uc + vc * vc + wc * wc);
      fs.beta[cc] = cell_drag(c, fs.eps[cc], d, slip > 0.0 ? slip : u_bed);
    }
    try {
      fs.step(dt);
    } catch (const CgNotConverged& e) {
      // run_case writes the residual history (DIR/cg_residual_history.txt).
      std::ostringstream m;
      m << e.what() << " in fluid step " << steps + 1 << ", t = " << t << " s";
      throw CgNotConverged(m.str(), e.stats);
    }
    t += dt;
    ++steps;
    check_fluid(fs, dt, steps, t);  // fluid steps: no DEM here
    cg_total += fs.last_cg().iterations;
    cg_max = std::max(cg_max, fs.last_cg().iterations);
    check_fluid_field(fs, dt, c.fluid.courant, t, opt.force);
    dpdz = bed_pressure_gradient(fs, c, full_layers);
    out.series_row(t, {{"pressure_drop_per_height", dpdz},
                       {"cg_iterations", static_cast<double>(fs.last_cg().iterations)},
                       {"max_speed", fs.max_speed()}});
    // Steady: the pressure drop changes by less than the tolerance for 10 steps running.
    steady_count = std::fabs(dpdz - dpdz_prev) <= c.experiment.steady_tolerance * std::fabs(dpdz)
                       ? steady_count + 1
                       : 0;
    dpdz_prev = dpdz;
    char extra[96];
    std::snprintf(extra, sizeof extra, "dp/H %.6g Pa/m, CG %d it", dpdz, fs.last_cg().iterations);
    bar.update(t, extra);
    if (steady_count >= 10) {
      steady = true;
      break;
    }
  }
  bar.finish(steady ? "steady" : "time.end reached before steady state");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  write_fluid_output(opt.out_dir, t, fs, opt.files);
  ExperimentResult r;
  uniform_bed_cake(c, fs, dpdz, out, r.summary);
  out.close(opt.files);

  // Superficial velocity through the middle of the bed (continuity check).
  double q = 0.0;
  const int kmid = full_layers / 2;
  for (Index a = 0; a < nl; ++a) {
    const Index f = a + nl * kmid;
    const double e = kmid == 0 ? fs.eps[a] : 0.5 * (fs.eps[f] + fs.eps[f - nl]);
    q -= e * fs.w[f];
  }
  q /= static_cast<double>(nl);
  const double e = c.bed.void_fraction, U = c.fluid.inlet_velocity;
  const double ergun41 = ergun_41_gradient(e, d, c.fluid.viscosity, c.fluid.density, U);

  r.n_particles = 0;
  r.steps = steps;
  r.sim_time = t;
  r.particle_steps = 0;
  r.summary.set("pressure_drop_per_height", dpdz)
      .set("void_fraction_bulk", bed_eps_volume / bed_volume)
      .set("ergun_pressure_drop_per_height", ergun41)
      .set("superficial_velocity", q)
      .set("drag_model", std::string(name_of(c.drag.model)))
      .set("steady", steady)
      .set("fluid_dt", dt)
      .set("fluid_steps", steps)
      .set("fluid_cells", static_cast<long>(nc))
      .set("fluid_cell_size", g.h[2])
      .set("cell_size_ratio", g.h[2] / d)
      .set("preconditioner", std::string(name_of(c.fluid.preconditioner)))
      .set("cg_iterations_mean", steps > 0 ? static_cast<double>(cg_total) / steps : 0.0)
      .set("cg_iterations_max", static_cast<long>(cg_max))
      .set("fluid_cell_steps_per_second", wall > 0 ? static_cast<double>(nc) * steps / wall : 0.0);
  return r;
}

// bed.source = "packing": the bed is poured dry by the packing experiment (DIR/bed/), frozen, and
// the liquid is pushed through it with the full coupling (29-point void fraction, per-particle drag
// deposited into the fluid, Eq. 2.75), as the reference's two-stage runs (sec. 4.3.1.2).
ExperimentResult run_fixed_bed_packed(const Case& c, const RunOptions& opt)
{
  // Stage 1: the dry pour.
  const Case dry = dry_pour_case(c);
  RunOptions bed_opt = opt;
  bed_opt.out_dir = (std::filesystem::path(opt.out_dir) / "bed").string();
  bed_opt.files = nullptr;  // the bed is its own result set, visible when the pour ends
  bed_opt.stage = true;
  const ExperimentResult bed = run_packing(dry, bed_opt);

  // Stage 2: the bed frozen (no DEM steps), the fluid marched to a steady state.
  Simulation sim(c, opt);
  DemSystem& dem = sim.dem;
  double t_bed;
  long s_bed;
  io::read_checkpoint((std::filesystem::path(bed_opt.out_dir) / "checkpoint.h5").string(), t_bed,
                      s_bed, dem.particles);
  ParticleSoA& p = dem.particles;
  for (Index i = 0; i < p.size(); ++i) p.vx[i] = p.vy[i] = p.vz[i] = 0.0;
  dem.finalize(true);
  double ztop = 0.0, vsum = 0.0;
  for (Index i = 0; i < p.size(); ++i) {
    ztop = std::max(ztop, p.z[i]);
    vsum += 4.0 / 3.0 * pi * std::pow(p.radius[i], 3);
  }

  FluidSolver& fs = sim.add_fluid(ZBoundary::Outlet, ZBoundary::Inlet, false);
  const FluidGrid& g = fs.grid;
  const FluidProps& pr = fs.props;
  Coupling& coupling = *sim.coupling;
  coupling.deposit();
  fs.sync_host(FluidSync::Check);  // the deposition's eps (device path)
  double emin = 1.0;
  for (double e : fs.eps) emin = std::min(emin, e);
  // Fluid step: time.fluid_dt, or half the stability limit (Eq. 2.66) at twice the interstitial
  // speed in the densest cell. The bed is frozen: the fluid alone steps (no DEM sub-steps).
  const double dt =
      frozen_bed_fluid_dt(c, fs, c.fluid.inlet_velocity, emin, 2.0,
                          "twice the interstitial speed in the densest cell", opt.force);
  sim.schedule.fluid_dt = dt;

  io::ResultWriter out(opt.out_dir);
  out.attribute("case", c.file);
  out.attribute("kind", name_of(c.kind));
  Progress bar("fixed_bed flow", c.time.end, !opt.quiet);
  auto pressure_at = [&](double z) { return modified_pressure_at(fs, z); };
  double t = 0.0, dpdz = 0.0, prev = 0.0;
  long steps = 0, cg_total = 0;
  int steady_count = 0;
  bool steady = false;
  while (t < c.time.end * (1 - 1e-12)) {
    sim.fluid_step();
    t += dt;
    ++steps;
    cg_total += fs.last_cg().iterations;
    // The reference's measure: the pressure drop across the cake over its height H (top particle).
    dpdz = pressure_at(c.domain.size[2]) / ztop;
    out.series_row(t, {{"pressure_drop_per_height", dpdz},
                       {"cg_iterations", double(fs.last_cg().iterations)}});
    steady_count = std::fabs(dpdz - prev) <= c.experiment.steady_tolerance * std::fabs(dpdz)
                       ? steady_count + 1
                       : 0;
    prev = dpdz;
    char extra[96];
    std::snprintf(extra, sizeof extra, "dp/H %.6g Pa/m", dpdz);
    bar.update(t, extra);
    if (steady_count >= 10) {
      steady = true;
      break;
    }
  }
  bar.finish(steady ? "steady" : "time.end reached before steady state");
  write_fluid_output(opt.out_dir, t, fs, opt.files);
  out.snapshot(t, 0, p);  // the frozen bed the fluid went through
  ExperimentResult r;
  packed_bed_cake(c, p, dem.box, fs, out, r.summary);
  out.close(opt.files);

  // (e) the fluid force on the particles against the pressure drop across the domain: in steady flow
  // the drag and pressure forces the particles take, less their buoyancy, balance dP A.
  double f[3];
  coupling.total_fluid_force(f);
  const double area = c.domain.size[0] * c.domain.size[1];
  const double buoyancy = -pr.rho * pr.g[2] * vsum;
  const double e_top = 1.0 - vsum / (area * ztop);
  const double d = c.species.front().diameter;
  const double U = c.fluid.inlet_velocity;
  const double ergun41 = ergun_41_gradient(e_top, d, pr.mu, pr.rho, U);
  // The interior gradient, 3 d above the filter to 3 d below the top particle, and Eq. 4.1 at the
  // mean void fraction of those fluid layers (the bed's own, away from its loose top and bottom).
  double dpdz_int = 0.0, eps_int = 0.0;
  const int n_int = interior_gradient(fs, 3.0 * d, ztop - 3.0 * d, dpdz_int, eps_int);
  const double ergun41_int = n_int >= 2 ? ergun_41_gradient(eps_int, d, pr.mu, pr.rho, U) : 0.0;
  r.n_particles = p.size();
  r.steps = steps;
  r.sim_time = t;
  r.particle_steps = 0;
  r.summary.set("pressure_drop_per_height", dpdz)
      .set("void_fraction_top", e_top)
      .set("void_fraction_bulk", bed.summary.number("void_fraction_bulk"))
      .set("bed_height", ztop)
      .set("ergun_pressure_drop_per_height", ergun41)
      .set("fluid_force_on_particles", -(f[2] - buoyancy))
      .set("pressure_drop_per_height_interior", dpdz_int)
      .set("void_fraction_interior_cells", eps_int)
      .set("interior_layers", static_cast<long>(n_int))
      .set("ergun_interior_pressure_drop_per_height", ergun41_int)
      .set("pressure_force", pressure_at(c.domain.size[2]) * area)
      .set("pressure_drop", pressure_at(c.domain.size[2]))
      .set("drag_model", std::string(name_of(c.drag.model)))
      .set("steady", steady)
      .set("fluid_dt", dt)
      .set("fluid_steps", steps)
      .set("fluid_cells", static_cast<long>(g.ncell()))
      .set("cell_size_ratio", g.h[2] / d)
      .set("cg_iterations_mean", steps > 0 ? static_cast<double>(cg_total) / steps : 0.0)
      .set("pour_time", bed.sim_time);
  return r;
}

}  // namespace cakeflow
