// host/run.cpp -- dispatch of a case to its experiment and the summary.json contract (DESIGN sec. 5).
#include "run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "guards.hpp"
#include "materials.hpp"
#include "output.hpp"

namespace cakeflow {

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
      {"pressure", fs.p},    {"void_fraction", fs.eps}, {"drag_coefficient", fs.beta},
      {"velocity_x", cu[0]}, {"velocity_y", cu[1]},     {"velocity_z", cu[2]}};
  const int n[3] = {g.nx, g.ny, g.nz};
  io::write_fluid_fields(dir, time, n, g.h, g.lo, fields);
}

namespace {

// Kind -> experiment: the dry one and the one in liquid (fluid.enabled = true).
struct ExperimentEntry {
  ExperimentKind kind;
  ExperimentFn dry, in_liquid;
};
constexpr ExperimentEntry kExperiments[] = {
    {ExperimentKind::Collision, run_collision, run_collision_liquid},
    {ExperimentKind::Settling, nullptr, run_settling},
    {ExperimentKind::Packing, run_packing, run_packing},
    {ExperimentKind::FixedBed, nullptr, run_fixed_bed},
    {ExperimentKind::Consolidation, nullptr, run_consolidation},
    {ExperimentKind::Suspension, nullptr, run_suspension},
};

ExperimentFn experiment_for(const Case& c)
{
  for (const auto& e : kExperiments)
    if (e.kind == c.kind) {
      const ExperimentFn f = c.fluid.enabled ? e.in_liquid : e.dry;
      if (!f)  // host/case.cpp refuses it at load time; kept for hand-built cases
        throw CaseError(c.file, "fluid.enabled",
                        std::string("a ") + name_of(c.kind) + " case needs fluid.enabled = true");
      return f;
    }
  throw CaseError(c.file, "experiment.kind", "no experiment for this kind");
}

}  // namespace

std::string run_case(const Case& c, const RunOptions& opt)
{
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  std::filesystem::create_directories(opt.out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentFn run = experiment_for(c);
  if (opt.force)
    std::fprintf(stderr,
                 "cakeflow: warning: --force: the time.dt and time.fluid_dt stability checks are "
                 "off (Eqs. 2.66, 2.68-2.70); the blow-up guards stay on (summary.json: forced)\n");
  GuardRecord guards;
  RunOptions o = opt;
  o.guards = &guards;
  ExperimentResult r = run(c, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  JsonObject s;
  s.set("case", c.file)
      .set("kind", std::string(name_of(c.kind)))
      .set("n_particles", r.n_particles)
      .set("steps", r.steps)
      .set("sim_time", r.sim_time)
      .set("wall_time", wall)
      .set("threads", static_cast<long>(omp_get_max_threads()))
      .set("particle_steps_per_second", wall > 0 ? r.particle_steps / wall : 0.0)
      .set("dt", c.time.dt)
      .set("seed", c.seed)
      .set("version", std::string(CAKEFLOW_VERSION))
      .set("forced", opt.force);
  // Kind-specific keys after the common ones (JsonObject keeps insertion order).
  s.merge(r.summary);
  // restitution_model = "stokes" (sec. 4.3.3.3): the Eq. 3.7 values the contact law used for the
  // first species against the wall and against itself.
  const int iw = static_cast<int>(c.species.size());  // the wall's material index
  if (pair_spec(c, 0, iw).restitution_model == RestitutionModel::Stokes ||
      pair_spec(c, 0, 0).restitution_model == RestitutionModel::Stokes) {
    s.set("restitution_model", std::string("stokes"));
    for (int b : {iw, 0}) {
      if (pair_spec(c, 0, b).restitution_model != RestitutionModel::Stokes) continue;
      const StokesRestitution e = stokes_equivalent(c, 0, b);
      const std::string tag = b == iw ? "wall" : "particle";
      s.set("equivalent_restitution_" + tag, e.restitution)
          .set("equivalent_stokes_number_" + tag, e.stokes_number)
          .set("equivalent_impact_velocity_" + tag, e.impact_velocity);
    }
  }
  // The run-time guards (host/guards.hpp): the largest overlap seen at the batch ends.
  s.set("overlap_warning", guards.overlap_warning)
      .set("peak_overlap_ratio", guards.peak_overlap_ratio)
      .set("peak_overlap_time", guards.peak_overlap_time);
  // A number that is not finite here got past the guards: an internal error, not a null.
  const std::string bad = s.non_finite_key();
  if (!bad.empty())
    throw std::logic_error("summary.json: '" + bad +
                           "' is not finite (internal error: the run-time guards missed it)");
  const std::string text = s.dump();
  io::write_text_atomic((std::filesystem::path(opt.out_dir) / "summary.json").string(), text);
  return text;
}

}  // namespace cakeflow
