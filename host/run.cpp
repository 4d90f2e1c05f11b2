// host/run.cpp -- common set-up of a DEM run and the summary.json contract (DESIGN sec. 5).
#include "run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "materials.hpp"
#include "output.hpp"

namespace cakeflow {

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
  co.precond = c.preconditioner == "jacobi" ? Preconditioner::Jacobi : Preconditioner::Multigrid;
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

void write_fluid_output(const std::string& dir, double time, FluidSolver& fs)
{
  const FluidGrid& g = fs.grid;
  const Index nc = g.ncell();
  std::vector<double> cu[3], gp[3];
  for (int a = 0; a < 3; ++a) {
    cu[a].assign(nc, 0.0);
    gp[a].assign(nc, 0.0);
  }
  {
    device::HostScope host;
    kernels::cell_fields(fs.view(), fs.props, cu[0].data(), cu[1].data(), cu[2].data(),
                         gp[0].data(), gp[1].data(), gp[2].data());
  }
  const std::vector<io::FluidField> fields = {
      {"pressure", fs.p},      {"void_fraction", fs.eps}, {"drag_coefficient", fs.beta},
      {"velocity_x", cu[0]},   {"velocity_y", cu[1]},     {"velocity_z", cu[2]}};
  const int n[3] = {g.nx, g.ny, g.nz};
  io::write_fluid_fields(dir, time, n, g.h, g.lo, fields);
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
  d.law = c.drag_model == "beetstra"     ? DragLaw::Beetstra
          : c.drag_model == "ergun"      ? DragLaw::Ergun
          : c.drag_model == "ergun_fand" ? DragLaw::ErgunFand
          : c.drag_model == "di_felice"  ? DragLaw::DiFelice
                                         : DragLaw::Gidaspow;
  return d;
}

Case dry_pour_case(const Case& c)
{
  Case dry = c;
  dry.kind = "packing";
  dry.fluid_enabled = false;
  dry.lubrication_enabled = false;
  // Eq. 3.7 is the restitution in the liquid; the dry pour uses the dry value e_dry it scales.
  dry.interaction.restitution_model = "constant";
  dry.interaction.stokes_impact_velocity = 0.0;
  for (auto& kv : dry.pair_interaction) {
    kv.second.restitution_model = "constant";
    kv.second.stokes_impact_velocity = 0.0;
  }
  return dry;
}

std::string run_case(const Case& c, const RunOptions& opt)
{
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  std::filesystem::create_directories(opt.out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  ExperimentResult r = c.kind == "collision" && c.fluid_enabled ? run_collision_liquid(c, opt)
                       : c.kind == "collision" ? run_collision(c, opt)
                       : c.kind == "fixed_bed" ? run_fixed_bed(c, opt)
                       : c.kind == "consolidation" ? run_consolidation(c, opt)
                       : c.kind == "settling"  ? run_settling(c, opt)
                       : c.kind == "suspension" ? run_suspension(c, opt)
                                               : run_packing(c, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  JsonObject s;
  s.set("case", c.file)
      .set("kind", c.kind)
      .set("n_particles", r.n_particles)
      .set("steps", r.steps)
      .set("sim_time", r.sim_time)
      .set("wall_time", wall)
      .set("threads", static_cast<long>(omp_get_max_threads()))
      .set("particle_steps_per_second", wall > 0 ? r.particle_steps / wall : 0.0)
      .set("dt", c.dt)
      .set("seed", c.seed)
      .set("version", std::string(CAKEFLOW_VERSION));
  // Kind-specific keys after the common ones (JsonObject keeps insertion order).
  s.merge(r.summary);
  // restitution_model = "stokes" (sec. 4.3.3.3): the Eq. 3.7 values the contact law used for the
  // first species against the wall and against itself.
  const int iw = static_cast<int>(c.species.size());  // the wall's material index
  if (pair_spec(c, 0, iw).restitution_model == "stokes" || pair_spec(c, 0, 0).restitution_model == "stokes") {
    s.set("restitution_model", std::string("stokes"));
    for (int b : {iw, 0}) {
      if (pair_spec(c, 0, b).restitution_model != "stokes") continue;
      const StokesRestitution e = stokes_equivalent(c, 0, b);
      const std::string tag = b == iw ? "wall" : "particle";
      s.set("equivalent_restitution_" + tag, e.restitution)
          .set("equivalent_stokes_number_" + tag, e.stokes_number)
          .set("equivalent_impact_velocity_" + tag, e.impact_velocity);
    }
  }
  const std::string text = s.dump();
  io::write_text_atomic((std::filesystem::path(opt.out_dir) / "summary.json").string(), text);
  return text;
}

}  // namespace cakeflow
