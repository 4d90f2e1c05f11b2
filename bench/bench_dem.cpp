// DEM throughput on a settled bed (contact + integration step), items = particle-steps.
//
// The bed is the dry packing of cases/packing.toml (3000 spheres, mu_s 0.6, poured and settled
// once, cached in the build tree), replicated R x R laterally: R = 2 gives 12,000 particles,
// R = 6 gives 108,000. The same bed is exported for LIGGGHTS' bench.in (see docs/performance.md):
//
//   bench_dem                                   run the benchmarks
//   bench_dem export-liggghts R FILE            write the R x R bed as a LIGGGHTS data file
//
// CAKEFLOW_CONTACT_BLOCK=N sets DemSystem::contact_block (particles per contact block) for a run.
#include <benchmark/benchmark.h>

#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "output.hpp"
#include "run.hpp"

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
  ParticleSoA p(c.contact_capacity);
  double t;
  long s;
  io::read_checkpoint(ckpt, t, s, p);
  return p;
}

// R x R lateral copies of the bed in a periodic box R times as wide (contact history reset).
void replicate(const Case& c, const ParticleSoA& bed, int R, DemSystem& dem)
{
  Case big = c;
  big.size[0] *= R;
  big.size[1] *= R;
  setup_dem(big, dem);
  Id id = 0;
  for (int a = 0; a < R; ++a)
    for (int b = 0; b < R; ++b)
      for (Index i = 0; i < bed.size(); ++i)
        dem.particles.add(id++, bed.species[i], bed.x[i] + a * c.size[0], bed.y[i] + b * c.size[1],
                          bed.z[i], bed.radius[i], c.species[0].density);
  dem.finalize();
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
  const double n = static_cast<double>(dem.particles.size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["particles"] = n;
  state.counters["contacts_per_s"] = benchmark::Counter(contacts * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["threads"] = omp_get_max_threads();
}
BENCHMARK(BM_DemStepSettledBed)->Arg(2)->Arg(6)->Unit(benchmark::kMillisecond)->MinTime(3.0);

int export_liggghts(int R, const std::string& file)
{
  const Case c = bed_case();
  const ParticleSoA bed = settled_bed(c);
  std::ofstream out(file);
  const long n = static_cast<long>(bed.size()) * R * R;
  out << "cakeflow settled bed (cases/packing.toml) replicated " << R << "x" << R << "\n\n"
      << n << " atoms\n1 atom types\n\n"
      << "0 " << R * c.size[0] << " xlo xhi\n0 " << R * c.size[1] << " ylo yhi\n0 " << c.size[2]
      << " zlo zhi\n\nAtoms\n\n";
  out.precision(17);
  long id = 1;
  for (int a = 0; a < R; ++a)
    for (int b = 0; b < R; ++b)
      for (Index i = 0; i < bed.size(); ++i)
        out << id++ << " 1 " << 2 * bed.radius[i] << " " << c.species[0].density << " "
            << bed.x[i] + a * c.size[0] << " " << bed.y[i] + b * c.size[1] << " " << bed.z[i] << "\n";
  return out ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv)
{
  if (argc == 4 && std::string(argv[1]) == "export-liggghts") return export_liggghts(std::atoi(argv[2]), argv[3]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
