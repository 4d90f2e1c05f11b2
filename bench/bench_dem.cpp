// DEM throughput on a settled bed (contact + integration step), items = particle-steps.
//
// BM_DemStepClumpBed/R: the same for a bed of two-sphere clumps (below).
//
// The bed is the dry packing of cases/packing.toml (3000 spheres, mu_s 0.6, poured and settled
// once, cached in the build tree), replicated R x R laterally: R = 2 gives 12,000 particles,
// R = 6 gives 108,000. The same bed is exported for LIGGGHTS' bench.in (see docs/performance.md):
//
//   bench_dem                                   run the benchmarks
//   bench_dem --bed-replicas=R[,R...] [--bed-steps=S] [benchmark args]
//                                               also BM_DemStepSettledBed/R for each R (3000 R^2
//                                               spheres: R = 18 about 10^6, R = 58 about 10^7),
//                                               timed over S steps if given (one set-up; else
//                                               3 s like the others); bench/gpu_check.sh uses it
//   bench_dem export-liggghts R FILE            write the R x R bed as a LIGGGHTS data file
//
// CAKEFLOW_CONTACT_BLOCK=N sets DemSystem::contact_block (particles per contact block) for a run.
//
// BM_IndependentBeds/R is the machine's yardstick for the threaded step: one whole bed per
// thread, each stepped by its own thread alone, so the threads share no particle data. Batches
// alternate between running free and in lockstep (a barrier after every step, as the threaded
// step has). free_rate shows what the cores deliver at once; lockstep_rate what a bulk-
// synchronous step loop can get when the cores' speeds drift against each other; bsp_eff is
// their ratio, measured minute for minute.
//
// BM_ThreadsPaired/R steps one bed in alternating 0.1 s batches at 1 and at OMP_NUM_THREADS
// threads and reports the efficiency within those seconds (eff_paired, eff_best; see there).
#include <benchmark/benchmark.h>

#include <omp.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "output.hpp"
#include "run.hpp"
#include "simulation.hpp"

using namespace cakeflow;

namespace {

const std::string kBedDir = std::string(CAKEFLOW_BENCH_DIR) + "/bed";

Case bed_case() { return load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/packing.toml"); }

// The settled 3000-particle bed: made once (about a minute on 2 cores), then read back.
ParticleSoA settled_bed(const Case& c)
{
  const std::string ckpt = kBedDir + "/checkpoint.h5";
  if (!std::filesystem::exists(ckpt)) {
    std::fprintf(stderr, "bench_dem: pouring the bed once into %s ...\n", kBedDir.c_str());
    RunOptions o;
    o.out_dir = kBedDir;
    o.quiet = true;
    run_packing(c, o);
  }
  ParticleSoA p(c.particles.contact_capacity);
  double t;
  long s;
  io::read_checkpoint(ckpt, t, s, p);
  return p;
}

// R x R lateral copies of the bed in a periodic box R times as wide (contact history reset).
void replicate(const Case& c, const ParticleSoA& bed, int R, DemSystem& dem)
{
  Case big = c;
  big.domain.size[0] *= R;
  big.domain.size[1] *= R;
  setup_dem(big, dem);
  Id id = 0;
  for (int a = 0; a < R; ++a)
    for (int b = 0; b < R; ++b)
      for (Index i = 0; i < bed.size(); ++i)
        dem.particles.add(id++, bed.species[i], bed.x[i] + a * c.domain.size[0],
                          bed.y[i] + b * c.domain.size[1], bed.z[i], bed.radius[i],
                          c.species[0].density);
  dem.finalize();
}

// CAKEFLOW_SPLIT_DUMP=1: after a run, each thread's blocks and its smoothed time per timed pass
// (phase 0: contact forces, phase 1: end of step and opening of the next), to stderr.
void print_split(const LoopSplit& sp)
{
  if (sp.threads < 2) {
    std::fprintf(stderr, "split: one thread, passes not timed\n");
    return;
  }
  for (int q = 0; q < sp.phases; ++q) {
    std::fprintf(stderr, "phase %d:", q);
    for (int t = 0; t < sp.threads; ++t) {
      double sum = 0;
      for (Index b = sp.at[t]; b < sp.at[t + 1]; ++b) sum += sp.cost[q * sp.n + b];
      std::fprintf(stderr, " t%d blocks [%ld,%ld) %.1f us;", t, static_cast<long>(sp.at[t]),
                   static_cast<long>(sp.at[t + 1]), sum * 1e6);
    }
    std::fprintf(stderr, "\n");
  }
}

void BM_DemStepSettledBed(benchmark::State& state)
{
  const Case c = bed_case();
  static ParticleSoA bed = settled_bed(c);
  DemSystem dem;
  if (const char* b = std::getenv("CAKEFLOW_CONTACT_BLOCK")) dem.contact_block = std::atol(b);
  replicate(c, bed, static_cast<int>(state.range(0)), dem);
  dem.advance(200);  // let the copied bed re-seat its history
  std::vector<int> coord;
  std::vector<double> ovl;
  dem.contact_stats(coord, ovl);
  double contacts = 0;
  for (int k : coord) contacts += k;
  contacts *= 0.5;
  // Steps in batches, as the case loops run them (DemSystem::advance: the end of each step is
  // fused with the opening of the next; the last of a batch ends as step() does).
  constexpr long kBatch = 50;
  while (state.KeepRunningBatch(kBatch)) dem.advance(kBatch);
  if (std::getenv("CAKEFLOW_SPLIT_DUMP")) print_split(dem.thread_split());
  const double n = static_cast<double>(dem.particles.size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["particles"] = n;
  state.counters["contacts_per_s"] =
      benchmark::Counter(contacts * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_DemStepSettledBed)->Arg(2)->Arg(6)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The clump bed: particle D of Table 4.14 (cases/studies/clump_packing/packing_D.toml: two 250 um
// sub-spheres 141 um apart, d_pv 302 um, mu_s 0.6) poured dry into a 12 d_pv x 12 d_pv periodic
// column, CAKEFLOW_BENCH_CLUMPS bodies (default 1500, 3000 sub-spheres), poured once and cached
// in the build tree like the sphere bed.
Case clump_bed_case()
{
  Case c =
      load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/studies/clump_packing/packing_D.toml");
  long n = 1500;
  if (const char* e = std::getenv("CAKEFLOW_BENCH_CLUMPS")) n = std::max(1L, std::atol(e));
  c.species[0].count = n;
  c.species[0].mass = -1.0;
  const double w = 12 * 302e-6;
  // Nominal solid fraction 0.25; at least 5 d_pv tall (the region is kept a bounding radius off
  // the bottom and the top).
  const double h = std::max(n * 1.442e-11 / 0.25 / (w * w), 5 * 302e-6);
  c.domain.size = {w, w, h + 1.5e-3};
  c.insertion.min = {0.0, 0.0, 0.06e-3};
  c.insertion.max = {w, w, h + 0.06e-3};
  c.time.end = 0.4;
  return c;
}

// The settled clump bed: particles and bodies of its checkpoint.
void settled_clump_bed(const Case& c, ParticleSoA& p, BodySoA& b)
{
  const std::string dir = kBedDir + "_clumps_" + std::to_string(c.species[0].count);
  const std::string ckpt = dir + "/checkpoint.h5";
  if (!std::filesystem::exists(ckpt)) {
    std::fprintf(stderr, "bench_dem: pouring the clump bed once into %s ...\n", dir.c_str());
    RunOptions o;
    o.out_dir = dir;
    o.quiet = true;
    run_packing(c, o);
  }
  double t;
  long s;
  p = ParticleSoA(c.particles.contact_capacity);
  io::read_checkpoint(ckpt, t, s, p, nullptr, &b);
}

// BM_DemStepClumpBed/R: the clump bed replicated R x R laterally (bodies at rest, history reset),
// stepped as the packing loop steps it; items = sub-sphere-steps (the contact elements), with
// bodies_steps_per_s and sub_sphere_steps_per_s as counters, to set beside BM_DemStepSettledBed
// (spheres: particle-steps = body-steps).
void BM_DemStepClumpBed(benchmark::State& state)
{
  const Case c = clump_bed_case();
  static ParticleSoA bed;
  static BodySoA bodies;
  if (bodies.size() == 0) settled_clump_bed(c, bed, bodies);
  const int R = static_cast<int>(state.range(0));
  Case big = c;
  big.domain.size[0] *= R;
  big.domain.size[1] *= R;
  DemSystem dem;
  setup_dem(big, dem);
  Id id = 0;
  for (int a = 0; a < R; ++a)
    for (int q = 0; q < R; ++q)
      for (Index k = 0; k < bodies.size(); ++k) {
        const double pos[3] = {bodies.x[k] + a * c.domain.size[0],
                               bodies.y[k] + q * c.domain.size[1], bodies.z[k]};
        const double qu[4] = {bodies.q0[k], bodies.q1[k], bodies.q2[k], bodies.q3[k]};
        const double mom[3] = {bodies.i1[k], bodies.i2[k], bodies.i3[k]};
        std::vector<std::array<double, 4>> off;
        for (Index m = bodies.member_offset[k]; m < bodies.member_offset[k + 1]; ++m)
          off.push_back({bodies.bx[m], bodies.by[m], bodies.bz[m], bed.radius[bodies.member[m]]});
        dem.bodies.add(dem.particles, id, bodies.species[k], pos, qu, 1.0 / bodies.inv_mass[k], mom,
                       off);
      }
  dem.finalize();
  dem.advance(200);  // let the copied bed re-seat its history
  constexpr long kBatch = 50;
  while (state.KeepRunningBatch(kBatch)) dem.advance(kBatch);
  const double n = static_cast<double>(dem.particles.size());
  const double nb = static_cast<double>(dem.bodies.size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["bodies"] = nb;
  state.counters["sub_spheres"] = n;
  state.counters["bodies_steps_per_s"] =
      benchmark::Counter(nb * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["sub_sphere_steps_per_s"] =
      benchmark::Counter(n * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_DemStepClumpBed)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_IndependentBeds(benchmark::State& state)
{
  if (device::present()) {  // a yardstick for host threads; with a GPU the beds would share it
    state.SkipWithError("BM_IndependentBeds measures host threads; this run has an offload device");
    return;
  }
  const Case c = bed_case();
  static ParticleSoA bed = settled_bed(c);
  const int nt = omp_get_max_threads();
  std::vector<std::unique_ptr<DemSystem>> beds(static_cast<std::size_t>(nt));
  // Each thread makes its own bed, so the bed's memory is first touched by the core that steps it.
#pragma omp parallel num_threads(nt)
  {
    omp_set_num_threads(1);  // the bed's own loops run on this thread alone
    auto d = std::make_unique<DemSystem>();
    replicate(c, bed, static_cast<int>(state.range(0)), *d);
    d->advance(200);
    beds[static_cast<std::size_t>(omp_get_thread_num())] = std::move(d);
  }
  constexpr long kBatch = 50;
  double seconds[2] = {0.0, 0.0};
  long steps[2] = {0, 0};
  long batch = 0;
  while (state.KeepRunningBatch(kBatch)) {
    const int lock = static_cast<int>(batch++ % 2);
    const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(nt)
    {
      omp_set_num_threads(1);
      DemSystem& d = *beds[static_cast<std::size_t>(omp_get_thread_num())];
      for (long s = 0; s < kBatch; ++s) {
        d.advance(1);
        if (lock) {
#pragma omp barrier
        }
      }
    }
    seconds[lock] += omp_get_wtime() - t0;
    steps[lock] += kBatch;
  }
  const double n = static_cast<double>(beds[0]->particles.size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n * nt));
  const double free_rate = seconds[0] > 0 ? steps[0] * n * nt / seconds[0] : 0.0;
  const double lock_rate = seconds[1] > 0 ? steps[1] * n * nt / seconds[1] : 0.0;
  state.counters["particles"] = n * nt;
  state.counters["threads"] = nt;
  state.counters["free_rate"] = free_rate;
  state.counters["lockstep_rate"] = lock_rate;
  state.counters["bsp_eff"] = free_rate > 0 ? lock_rate / free_rate : 0.0;
}
BENCHMARK(BM_IndependentBeds)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

// The efficiency at T = OMP_NUM_THREADS threads measured in alternating batches on one bed: a
// batch at 1 thread, then a batch at T threads, and so on (each batch 10 untimed steps, which move
// the bed's data to the cores of the new team, then kPairBatch timed steps: about 0.1 s at 12,000
// spheres). eff_paired is the median over neighbouring batches of rate_T / (T rate_1): a VM whose
// speed drifts over seconds and minutes (docs/performance.md) moves both rates of a pair alike.
// eff_best is the fastest T-thread batch over T times the fastest 1-thread batch: where the
// machine's speed changes within a second as well, the fastest 0.1 s of each kind is the closest
// to what the cores give undisturbed. rate_1 and rate_T are the totals.
void BM_ThreadsPaired(benchmark::State& state)
{
  if (device::present()) {  // host thread counts; on a device the thread count changes nothing
    state.SkipWithError("BM_ThreadsPaired measures host threads; this run has an offload device");
    return;
  }
  const Case c = bed_case();
  static ParticleSoA bed = settled_bed(c);
  const int nt = omp_get_max_threads();
  DemSystem dem;
  if (const char* b = std::getenv("CAKEFLOW_CONTACT_BLOCK")) dem.contact_block = std::atol(b);
  replicate(c, bed, static_cast<int>(state.range(0)), dem);
  dem.advance(200);
  constexpr long kPairBatch = 100, kSettle = 10;
  std::vector<double> rate[2];  // [0]: 1 thread, [1]: nt threads, in batch order
  double seconds[2] = {0.0, 0.0};
  long steps[2] = {0, 0};
  long batch = 0;
  const double n = static_cast<double>(dem.particles.size());
  while (state.KeepRunningBatch(kPairBatch)) {
    const int wide = static_cast<int>(batch++ % 2);
    omp_set_num_threads(wide ? nt : 1);
    state.PauseTiming();
    dem.advance(kSettle);
    state.ResumeTiming();
    const double t0 = omp_get_wtime();
    dem.advance(kPairBatch);
    const double dt = omp_get_wtime() - t0;
    seconds[wide] += dt;
    steps[wide] += kPairBatch;
    rate[wide].push_back(kPairBatch * n / dt);
  }
  omp_set_num_threads(nt);
  // Pair every batch with its neighbours of the other kind: 1-T and T-1 alike, so a steady drift
  // within a pair cancels in the median.
  std::vector<double> eff;
  const std::size_t nb = rate[0].size() + rate[1].size();
  for (std::size_t k = 0; k + 1 < nb; ++k) {
    const std::size_t a = k / 2, b = (k + 1) / 2;  // batch k and k+1 in their kinds' lists
    const double r1 = k % 2 == 0 ? rate[0][a] : rate[0][b];
    const double rt = rate[1][a];
    if (r1 > 0) eff.push_back(rt / (nt * r1));
  }
  std::sort(eff.begin(), eff.end());
  const double med = eff.empty()
                         ? 0.0
                         : (eff.size() % 2 ? eff[eff.size() / 2]
                                           : 0.5 * (eff[eff.size() / 2 - 1] + eff[eff.size() / 2]));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["particles"] = n;
  state.counters["threads"] = nt;
  state.counters["rate_1"] = seconds[0] > 0 ? steps[0] * n / seconds[0] : 0.0;
  state.counters["rate_T"] = seconds[1] > 0 ? steps[1] * n / seconds[1] : 0.0;
  state.counters["eff_paired"] = med;
  const double best1 = rate[0].empty() ? 0.0 : *std::max_element(rate[0].begin(), rate[0].end());
  const double bestT = rate[1].empty() ? 0.0 : *std::max_element(rate[1].begin(), rate[1].end());
  state.counters["eff_best"] = best1 > 0 ? bestT / (nt * best1) : 0.0;
  state.counters["pairs"] = static_cast<double>(eff.size());
}
BENCHMARK(BM_ThreadsPaired)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(6.0);

int export_liggghts(int R, const std::string& file)
{
  const Case c = bed_case();
  const ParticleSoA bed = settled_bed(c);
  std::ofstream out(file);
  const long n = static_cast<long>(bed.size()) * R * R;
  out << "cakeflow settled bed (cases/packing.toml) replicated " << R << "x" << R << "\n\n"
      << n << " atoms\n1 atom types\n\n"
      << "0 " << R * c.domain.size[0] << " xlo xhi\n0 " << R * c.domain.size[1] << " ylo yhi\n0 "
      << c.domain.size[2] << " zlo zhi\n\nAtoms\n\n";
  out.precision(17);
  long id = 1;
  for (int a = 0; a < R; ++a)
    for (int b = 0; b < R; ++b)
      for (Index i = 0; i < bed.size(); ++i)
        out << id++ << " 1 " << 2 * bed.radius[i] << " " << c.species[0].density << " "
            << bed.x[i] + a * c.domain.size[0] << " " << bed.y[i] + b * c.domain.size[1] << " "
            << bed.z[i] << "\n";
  return out ? 0 : 1;
}

// A whole number >= 1 (a replica count, a step count), else -1.
long positive(const std::string& s)
{
  if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
    return -1;
  const long v = std::stol(s);
  return v >= 1 ? v : -1;
}

// --bed-replicas=R,... and --bed-steps=S: extra bed sizes, registered beside /2 and /6 under the
// same name; removed from argv before Google Benchmark reads it. Returns false after a message.
bool register_bed_sizes(int& argc, char** argv)
{
  std::vector<long> reps;
  long steps = 0;
  int kept = 1;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg.rfind("--bed-replicas=", 0) == 0) {
      std::string list = arg.substr(15) + ",";
      for (std::size_t at = 0, comma; (comma = list.find(',', at)) != std::string::npos;
           at = comma + 1) {
        const long r = positive(list.substr(at, comma - at));
        if (r < 1 || r > 200) {
          std::fprintf(stderr, "bench_dem: %s: each replica count must be a whole number 1-200\n",
                       arg.c_str());
          return false;
        }
        reps.push_back(r);
      }
    } else if (arg.rfind("--bed-steps=", 0) == 0) {
      steps = positive(arg.substr(12));
      if (steps < 1) {
        std::fprintf(stderr, "bench_dem: %s: the step count must be a whole number >= 1\n",
                     arg.c_str());
        return false;
      }
    } else {
      argv[kept++] = argv[a];
    }
  }
  argc = kept;
  for (long r : reps) {
    auto* b = benchmark::RegisterBenchmark("BM_DemStepSettledBed", BM_DemStepSettledBed)
                  ->Arg(r)
                  ->Unit(benchmark::kMillisecond);
    if (steps > 0) b->Iterations(steps);
    else b->MinTime(3.0);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv)
{
  if (argc == 4 && std::string(argv[1]) == "export-liggghts")
    return export_liggghts(std::atoi(argv[2]), argv[3]);
  if (!register_bed_sizes(argc, argv)) return 2;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
