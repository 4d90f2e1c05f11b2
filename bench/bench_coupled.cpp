// Coupled DEM-CFD sedimentation throughput and the divided-void-fraction deposition (issue 4).
//
// The state is cases/packing_liquid.toml (250 um glass, rho 2500, in glycerin-water rho 1010,
// mu 1.03e-3; Beetstra drag; h = 3 d; dt = 5e-7 s, fluid_dt = 5e-5 s, N_c = 100; periodic x/y,
// bottom wall, top outlet) with the box widened laterally to hold N particles at about the same
// solid fraction: N = 10^4 in 6 x 6 x 12 mm (8 x 8 x 16 fluid cells, phi = 0.19), N = 10^5 in
// 18 x 18 x 12 mm (24 x 24 x 16 cells, phi = 0.21). The particles are inserted at rest at seeded random
// non-overlapping positions (the case's own insertion), i.e. the start of a sedimentation run.
//
//   BM_CoupledSedimentation/N   one iteration = one coupling interval: Coupling::fluid_step (void
//                               fraction, drag deposition, fluid projection step, sampling) plus
//                               N_c = 100 DEM steps with the fluid forces. items/s = particle-steps/s
//                               (N_c x N per iteration, the fluid step amortised over them);
//                               counters: fluid cell-updates/s, the fluid step's share of the time.
//   BM_Deposition/N             the deposition kernels alone: deposit_volume (29-point divided void
//                               fraction, Eqs. 2.71-2.73) + deposit_drag (sum beta, sum beta v per
//                               cell, Eq. 2.75) on the sorted particles; items/s = particles/s.
//
//   bench_coupled export-positions N FILE   writes the inserted positions as an OpenFOAM
//                                           vectorField (manualInjection positionsFile) for the
//                                           DPMFoam comparison case (bench/dpmfoam/run.sh).
#include <benchmark/benchmark.h>

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "coupling.hpp"
#include "insertion.hpp"
#include "run.hpp"

using namespace cakeflow;

namespace {

// Lateral width holding N particles at ~ the solid fraction of cases/packing_liquid.toml.
double box_width(long n) { return n <= 10000 ? 6e-3 : 18e-3; }

Case bed_case(long n)
{
  const double w = box_width(n);
  char size[128], region[128], count[64];
  std::snprintf(size, sizeof size, "domain.size=[%.17g,%.17g,12e-3]", w, w);
  std::snprintf(region, sizeof region, "insertion.region_max=[%.17g,%.17g,11.9e-3]", w, w);
  std::snprintf(count, sizeof count, "species.particle.count=%ld", n);
  // The steps of the DPMFoam comparison (bench/dpmfoam/), pinned here: the shipped case uses
  // Table 4.6's larger steps.
  return load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/packing_liquid.toml",
                   {size, region, count, "time.dt=5e-7", "time.fluid_dt=5e-5"});
}

// The coupled system of a case, as host/experiment_packing.cpp builds it for a liquid packing.
struct Coupled {
  Case c;
  DemSystem dem;
  std::unique_ptr<FluidSolver> fluid;
  std::unique_ptr<Coupling> coupling;
  double dt_f = 0.0;
  long n_c = 0;

  explicit Coupled(long n) : c(bed_case(n))
  {
    setup_dem(c, dem);
    insert_particles(c, dem.box, dem.particles);
    dem.finalize();
    fluid = std::make_unique<FluidSolver>(make_fluid(c, ZBoundary::Wall, ZBoundary::Outlet, true));
    coupling = std::make_unique<Coupling>(dem, *fluid, drag_params(c));
    coupling->linear_weights = c.void_fraction == "divided_linear";
    dt_f = c.fluid_dt;
    n_c = std::lround(dt_f / c.dt);
  }
  void interval()
  {
    coupling->fluid_step(dt_f);
    for (long k = 0; k < n_c; ++k) dem.step();
  }
};

void BM_CoupledSedimentation(benchmark::State& state)
{
  Coupled s(state.range(0));
  for (int k = 0; k < 2; ++k) s.interval();  // first fluid steps (CG start-up) and neighbour lists
  double fluid_time = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    s.coupling->fluid_step(s.dt_f);
    fluid_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (long k = 0; k < s.n_c; ++k) s.dem.step();
  }
  const double n = static_cast<double>(s.dem.particles.size());
  const double cells = static_cast<double>(s.fluid->grid.ncell());
  const double it = static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<int64_t>(it * s.n_c * n));
  state.counters["particles"] = n;
  state.counters["fluid_cells"] = cells;
  state.counters["N_c"] = static_cast<double>(s.n_c);
  state.counters["cell_updates_per_s"] = benchmark::Counter(it * cells, benchmark::Counter::kIsRate);
  state.counters["fluid_time_s"] = benchmark::Counter(fluid_time, benchmark::Counter::kAvgIterations);
  state.counters["sim_time"] = s.dem.time();
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_CoupledSedimentation)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

void BM_Deposition(benchmark::State& state)
{
  Coupled s(state.range(0));
  s.interval();  // drag coefficients of a live state
  const ParticleSoA& p = s.dem.particles;
  const FluidGrid& g = s.fluid->grid;
  const Index n = p.size(), nc = g.ncell();
  // The sort by fluid cell that Coupling::deposit does before the kernels (not timed here).
  std::vector<int> cell_of(n);
  std::vector<Index> cell_start(nc + 1), order(n);
  for (Index i = 0; i < n; ++i) {
    const int ci = std::clamp(static_cast<int>(std::floor((p.x[i] - g.lo[0]) / g.h[0])), 0, g.nx - 1);
    const int cj = std::clamp(static_cast<int>(std::floor((p.y[i] - g.lo[1]) / g.h[1])), 0, g.ny - 1);
    const int ck = std::clamp(static_cast<int>(std::floor((p.z[i] - g.lo[2]) / g.h[2])), 0, g.nz - 1);
    cell_of[i] = static_cast<int>(g.cell(ci, cj, ck));
  }
  kernels::counting_sort(cell_of.data(), n, nc, cell_start.data(), order.data());
  const CellParticles cp{cell_start.data(), order.data()};
  std::vector<double> solid(nc), mass(nc), mod(nc), b(nc), bvx(nc), bvy(nc), bvz(nc);
  ParticleView pv = s.dem.particles.view();
  const ParticleFluidView pf = s.coupling->particle_view();
  const bool lin = s.coupling->linear_weights;
  for (auto _ : state) {
    kernels::deposit_volume(pv, g, cp, lin, solid.data(), mass.data(), mod.data());
    kernels::deposit_drag(pv, pf, g, cp, lin, b.data(), bvx.data(), bvy.data(), bvz.data());
    benchmark::DoNotOptimize(solid.data());
    benchmark::DoNotOptimize(bvz.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["particles"] = static_cast<double>(n);
  state.counters["fluid_cells"] = static_cast<double>(nc);
  state.counters["linear_weights"] = lin ? 1 : 0;
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_Deposition)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond)->MinTime(1.0)->UseRealTime();

// The inserted positions (same seed and case as the benchmark) as an OpenFOAM vectorField.
int export_positions(long n, const std::string& file)
{
  const Case c = bed_case(n);
  DemSystem dem;
  setup_dem(c, dem);
  insert_particles(c, dem.box, dem.particles);
  const ParticleSoA& p = dem.particles;
  std::ofstream out(file);
  out << "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class vectorField;\n"
      << "    object kinematicCloudPositions;\n}\n// cakeflow bench_coupled: cases/packing_liquid.toml, "
      << p.size() << " spheres in " << c.size[0] << " x " << c.size[1] << " x " << c.size[2] << " m\n\n"
      << p.size() << "\n(\n";
  out.precision(17);
  for (Index i = 0; i < p.size(); ++i) out << "(" << p.x[i] << " " << p.y[i] << " " << p.z[i] << ")\n";
  out << ")\n";
  std::fprintf(stderr, "%ld positions, box %g x %g x %g m, fluid cells %d x %d x %d\n",
               static_cast<long>(p.size()), c.size[0], c.size[1], c.size[2], c.fluid_cells[0],
               c.fluid_cells[1], c.fluid_cells[2]);
  return out ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv)
{
  if (argc == 4 && std::string(argv[1]) == "export-positions")
    return export_positions(std::atol(argv[2]), argv[3]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
