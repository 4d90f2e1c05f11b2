// host/run.cpp -- dispatch of a case to its experiment and the summary.json contract (DESIGN sec. 5).
#include "run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "cakeflow/parallel.hpp"
#include "guards.hpp"
#include "materials.hpp"
#include "output.hpp"
#include "preflight.hpp"
#include "projection.hpp"

namespace cakeflow {

void write_fluid_output(const std::string& dir, double time, FluidSolver& fs, io::FileSet* set)
{
  fs.sync_host(FluidSync::Output);  // the device path's u, v, w, p (a no-op when current)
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
  io::write_fluid_fields(dir, time, n, g.h, g.lo, fields, set);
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

// Multisphere clumps are integrated by DemSystem (kernels/rigid_body.cpp); the experiments that
// insert and measure them: the dry packing (host/experiment_packing.cpp) and settling (one clump
// in a liquid, Lu-Wei-Wei drag). Others refuse them before anything is written.
void check_clump_support(const Case& c)
{
  const bool runs_clumps = (c.kind == ExperimentKind::Packing && !c.fluid.enabled) ||
                           (c.kind == ExperimentKind::Settling && c.fluid.enabled);
  for (const auto& sp : c.species)
    if (sp.clump() && runs_clumps && device::present())  // DemSystem::place_bodies
      throw CaseError(c.file, "species." + sp.name + ".shape",
                      "multisphere bodies run on the host only in this version; run without "
                      "CAKEFLOW_DEVICE=gpu");
  if (c.fluid.enabled && c.drag.model == DragLaw::LuWeiWei && device::present())
    throw CaseError(c.file, "drag.model",
                    "lu_wei_wei runs on the host only in this version (its per-body coefficients, "
                    "host/body_coupling.cpp); run without CAKEFLOW_DEVICE=gpu");
  if (runs_clumps) return;
  for (const auto& sp : c.species)
    if (sp.clump())
      throw CaseError(c.file, "species." + sp.name + ".shape",
                      std::string("multisphere species are not run by experiment kind ") +
                          name_of(c.kind) + " in this build (the clump bodies are, in DemSystem)");
}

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
  // Before anything is allocated or written: the output folder, and the memory the case needs.
  check_clump_support(c);
  check_out_dir(opt.out_dir);
  check_memory(c, available_memory());
  std::filesystem::create_directories(opt.out_dir);
  // A run killed while it renamed its finished files into place left the journal of the renames.
  if (io::finish_commit(opt.out_dir))
    std::fprintf(stderr, "cakeflow: %s: completed the result set of a run killed at its end\n",
                 opt.out_dir.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  const ExperimentFn run = experiment_for(c);
  if (opt.force)
    std::fprintf(stderr,
                 "cakeflow: warning: --force: the time.dt and time.fluid_dt stability checks are "
                 "off (Eqs. 2.66, 2.68-2.70); the blow-up guards stay on (summary.json: forced)\n");
  GuardRecord guards;
  // The result set (result.h5, result.xdmf, checkpoint.h5, fluid.h5/.xdmf, summary.json) becomes
  // visible at once, at the end, or not at all: an earlier set stays intact until then.
  io::FileSet files(opt.out_dir);
  RunOptions o = opt;
  o.files = &files;
  o.guards = &guards;
  ExperimentResult r;
  try {
    r = run(c, o);
  } catch (const CgNotConverged& e) {
    // Any experiment's pressure solve: the residual history beside the results (docs/cases.md).
    std::ostringstream h;
    h << "# pressure CG residual history (relative): " << e.what() << "\n";
    for (std::size_t it = 0; it < e.stats.history.size(); ++it)
      h << it + 1 << " " << e.stats.history[it] << "\n";
    const std::string path =
        (std::filesystem::path(opt.out_dir) / "cg_residual_history.txt").string();
    io::write_text_atomic(path, h.str());
    throw std::runtime_error(std::string(e.what()) + "; residual history in " + path +
                             " (raise fluid.cg_max_iterations or loosen fluid.cg_tolerance)");
  }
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
  // The run-time guards (host/guards.hpp): the largest overlap seen at the batch ends and the
  // largest spin-damping rate x time.dt seen at their checks.
  s.set("overlap_warning", guards.overlap_warning)
      .set("peak_overlap_ratio", guards.peak_overlap_ratio)
      .set("peak_overlap_time", guards.peak_overlap_time)
      .set("peak_spin_damping_dt", guards.peak_spin_damping_dt)
      .set("peak_spin_damping_time", guards.peak_spin_damping_time)
      .set("peak_spin_damping_particle", static_cast<long>(guards.peak_spin_damping_id));
  // A number that is not finite here got past the guards: an internal error, not a null.
  const std::string bad = s.non_finite_key();
  if (!bad.empty())
    throw std::logic_error("summary.json: '" + bad +
                           "' is not finite (internal error: the run-time guards missed it)");
  const std::string text = s.dump();
  const std::string summary = (std::filesystem::path(opt.out_dir) / "summary.json").string();
  io::write_text_atomic(io::FileSet::staged_name(summary), text);
  files.add(io::FileSet::staged_name(summary), summary);
  files.commit();
  // The mid-run checkpoint is superseded by the final one (a packing's; docs/cases.md).
  std::filesystem::remove(std::filesystem::path(opt.out_dir) / "checkpoint.partial.h5");
  return text;
}

}  // namespace cakeflow
