// The offload device path against the host path (issue 25), in a CAKEFLOW_OFFLOAD=virtual build
// only (tests/CMakeLists.txt registers it there): clang 14's x86_64 offload device runs the
// kernels in a memory of its own, so a missing map clause, a stale host copy or a host pointer
// read in a target region changes a result, as it would on a GPU.
//
// The runs are the real binary in separate processes (the device is chosen once per process,
// CAKEFLOW_DEVICE): the host path with the device's contact blocks (CAKEFLOW_CONTACT_BLOCK=64), then
// the device path twice. Tolerance: none, bit for bit. Both paths run the
// same object code's arithmetic (the kernels are compiled without contraction where a sum is
// evaluated in two places, kernels/contact_pass.cpp), and every sum has an order fixed by the lists
// and the block size, so nothing but a logic or data-movement difference can change a bit. With the
// host's default blocks (n / 8, at least 128) the order of a particle's force sum differs (in-block
// partners first, then the halo records), a round-off difference that a dense packing amplifies
// (docs/performance.md, "Virtual device").
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "output.hpp"
#include "particles.hpp"

using namespace cakeflow;

namespace {

std::string src(const std::string& rel) { return std::string(CAKEFLOW_SOURCE_DIR) + "/" + rel; }
std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }

// `cakeflow run CASE SETS --out DIR` with the environment ENV (device, threads, blocks); returns
// what it wrote to stderr.
std::string run_case(const std::string& env, const std::string& cs, const std::string& sets,
                     const std::string& dir)
{
  std::filesystem::remove_all(dir);
  const cftest::CliResult r = cftest::run_cli(
      "run " + src(cs) + " " + sets + " --quiet --out " + dir, "device_stderr.txt", env);
  EXPECT_EQ(r.code, 0) << env << ": " << r.err;
  return r.err;
}

// The numbers of the line that starts with `head` in err, in order: "cakeflow: fluid syncs: map M,
// inputs up U, fields down coupling C output O check K, reduction copies R"
// (CAKEFLOW_FLUID_SYNCS=1, host/fluid.cpp) or "cakeflow: dem syncs: builds B, maps M, size reads
// S, list down L, state down D" (CAKEFLOW_DEM_SYNCS=1, host/dem.cpp).
std::vector<long> sync_counts(const std::string& err, const std::string& head)
{
  const auto at = err.find(head);
  std::vector<long> v;
  if (at == std::string::npos) return v;
  const std::string line = err.substr(at, err.find('\n', at) - at);
  for (std::size_t i = 0; i < line.size();) {
    if (std::isdigit(static_cast<unsigned char>(line[i]))) {
      std::size_t used = 0;
      v.push_back(std::stol(line.substr(i), &used));
      i += used;
    } else {
      ++i;
    }
  }
  return v;
}

// Largest |a - b| / max(|b|, floor) over two series of equal length (-1 if the lengths differ).
double max_rel_diff(const std::vector<double>& a, const std::vector<double>& b, double floor)
{
  if (a.size() != b.size() || a.empty()) return -1.0;
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(m, std::fabs(a[i] - b[i]) / std::max(std::fabs(b[i]), floor));
  return m;
}

// summary.json without the lines that depend on the machine (wall time, rate, threads).
std::vector<long> fluid_syncs(const std::string& err)
{
  return sync_counts(err, "cakeflow: fluid syncs:");
}

// The DEM's copies of a device run: one map of every array (the first build), then per rebuild
// only the two sizes it allocates by (the entry count and the cross-block count): no particle or
// list array crosses for the re-sort and the list building. The list comes down at most once per
// rebuild, for the host's overlap guard (Simulation::check_particles), and the particle state
// once per sync_host of the experiment (its output and settling checks). Returns the builds.
long expect_dem_syncs(const std::string& err)
{
  const std::vector<long> n = sync_counts(err, "cakeflow: dem syncs:");
  EXPECT_EQ(n.size(), 5u) << err;
  if (n.size() != 5u) return 0;
  std::printf("dem syncs: builds %ld, maps %ld, size reads %ld, list down %ld, state down %ld\n",
              n[0], n[1], n[2], n[3], n[4]);
  EXPECT_EQ(n[1], 1) << "maps";
  EXPECT_EQ(n[2], 2 * n[0]) << "size reads: two per build";
  EXPECT_LE(n[3], n[0]) << "the list down at most once per build";
  EXPECT_GT(n[4], 0) << "state down for the experiment's output";
  return n[0];
}

std::string summary(const std::string& dir)
{
  std::ifstream in(dir + "/summary.json");
  std::string line, kept;
  while (std::getline(in, line))
    if (line.find("wall_time") == std::string::npos &&
        line.find("particle_steps_per_second") == std::string::npos &&
        line.find("\"threads\"") == std::string::npos)
      kept += line + "\n";
  return kept;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b)
{
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The two checkpoints hold the same particles in the same order, every field bit for bit, the
// contact history slots included. Returns the number of stored contacts (the test must have some).
long expect_same_checkpoint(const std::string& da, const std::string& db)
{
  ParticleSoA a(16), b(16);
  double ta, tb;
  long sa, sb;
  io::read_checkpoint(da + "/checkpoint.h5", ta, sa, a);
  io::read_checkpoint(db + "/checkpoint.h5", tb, sb, b);
  EXPECT_EQ(sa, sb);
  EXPECT_TRUE(same_bits(a.id, b.id)) << "particle order";
  const struct {
    const char* name;
    const std::vector<double>&x, &y;
  } fields[] = {{"x", a.x, b.x},    {"y", a.y, b.y},    {"z", a.z, b.z},    {"vx", a.vx, b.vx},
                {"vy", a.vy, b.vy}, {"vz", a.vz, b.vz}, {"wx", a.wx, b.wx}, {"wy", a.wy, b.wy},
                {"wz", a.wz, b.wz}, {"fx", a.fx, b.fx}, {"fy", a.fy, b.fy}, {"fz", a.fz, b.fz},
                {"tx", a.tx, b.tx}, {"ty", a.ty, b.ty}, {"tz", a.tz, b.tz}};
  for (const auto& f : fields) EXPECT_TRUE(same_bits(f.x, f.y)) << f.name;
  const int ca = a.hist_cur, cb = b.hist_cur;
  EXPECT_TRUE(same_bits(a.hist_n[ca], b.hist_n[cb])) << "history slot counts";
  EXPECT_TRUE(same_bits(a.hist_id[ca], b.hist_id[cb])) << "history partners";
  EXPECT_TRUE(same_bits(a.hist_sx[ca], b.hist_sx[cb])) << "tangential history x";
  EXPECT_TRUE(same_bits(a.hist_sy[ca], b.hist_sy[cb])) << "tangential history y";
  EXPECT_TRUE(same_bits(a.hist_sz[ca], b.hist_sz[cb])) << "tangential history z";
  long contacts = 0;
  for (int m : a.hist_n[ca]) contacts += m;
  return contacts;
}

void expect_same_series(const std::string& da, const std::string& db, const char* name)
{
  EXPECT_TRUE(
      same_bits(io::read_series(da + "/result.h5", name), io::read_series(db + "/result.h5", name)))
      << name;
}

const std::string kHost = "CAKEFLOW_DEVICE=host CAKEFLOW_CONTACT_BLOCK=64 OMP_NUM_THREADS=1";
// One thread: the x86_64 device's teams spin at every region's barrier, which costs 30 x on a
// loaded 2-core machine with 2 threads (Determinism.* runs the device path with 1 and 2 threads).
const std::string kDevice = "CAKEFLOW_DEVICE=gpu OMP_NUM_THREADS=1";

}  // namespace

TEST(Device, MappedArrayKeepsItsHostValue)
{
  // The issue's two-line check that the device memory is separate: an array mapped `to:` and
  // written on the device keeps its host value; mapped `tofrom:` it comes back with the device's.
  ASSERT_GT(omp_get_num_devices(), 0)
      << "no offload device (LD_LIBRARY_PATH=/usr/lib/llvm-14/lib?)";
  double a[4] = {1.0, 1.0, 1.0, 1.0}, b[4] = {1.0, 1.0, 1.0, 1.0};
  int on_host = 1;
#pragma omp target map(to : a [0:4]) map(tofrom : b [0:4], on_host)
  {
    on_host = omp_is_initial_device();
    for (int i = 0; i < 4; ++i) a[i] = b[i] = -1.0;
  }
  EXPECT_EQ(on_host, 0) << "the target region ran on the host (OMP_TARGET_OFFLOAD=MANDATORY?)";
  EXPECT_EQ(a[0], 1.0) << "the device wrote the host's copy: no separate memory";
  EXPECT_EQ(b[0], -1.0) << "map(tofrom) did not bring the device's value back";
}

TEST(Device, DeterminismPackingEqualsHostBitwise)
{
  // The determinism pour (tests/test_determinism.cpp) shortened to 300 spheres and 25 ms: the first
  // layer on the floor, rolling and sliding contacts, contacts across blocks, rebuilds and re-sorts
  // (on the device, with the copies counted: expect_dem_syncs), the near list's remakes.
  const std::string sets =
      "--set species.particle.count=300 --set domain.size=[2e-3,2e-3,4e-3] "
      "--set insertion.region_max=[2e-3,2e-3,3.9e-3] --set time.end=0.025 "
      "--set output.snapshot_interval=0.0125 --set experiment.min_time=1.0";
  const std::string h = out("device_pack_host"), g1 = out("device_pack_gpu1"),
                    g2 = out("device_pack_gpu2");
  run_case(kHost, "cases/packing.toml", sets, h);
  const std::string e1 =
      run_case(kDevice + " CAKEFLOW_DEM_SYNCS=1", "cases/packing.toml", sets, g1);
  run_case(kDevice, "cases/packing.toml", sets, g2);
  EXPECT_GT(expect_dem_syncs(e1), 3) << "the test must rebuild (on the device)";
  EXPECT_GT(expect_same_checkpoint(h, g1), 100) << "the test must exercise contacts";
  expect_same_checkpoint(g1, g2);
  for (const char* s : {"kinetic_energy", "rotational_energy", "z_top"}) {
    expect_same_series(h, g1, s);
    expect_same_series(g1, g2, s);
  }
  EXPECT_EQ(summary(h), summary(g1));
  EXPECT_EQ(summary(g1), summary(g2));
}

TEST(Device, CoupledSettlingEqualsHostBitwise)
{
  // A coupled run: 100 fluid steps of the settling case. The DEM with the per-particle fluid force
  // and the fluid step (predictor, pressure operator, multigrid-PCG, correction, the fluid checks)
  // on the device; the deposition and the sampling on the host, so u, v, w, p come down once per
  // fluid step for the sampling and the deposition's fields go up once (host/fluid.hpp). A stale
  // copy on either side changes the drag and the velocity.
  const std::string sets = "--set time.end=0.005";
  const std::string h = out("device_settle_host"), g1 = out("device_settle_gpu1"),
                    g2 = out("device_settle_gpu2");
  run_case(kHost, "cases/settling.toml", sets, h);
  const std::string e1 = run_case(kDevice + " CAKEFLOW_FLUID_SYNCS=1 CAKEFLOW_DEM_SYNCS=1",
                                  "cases/settling.toml", sets, g1);
  EXPECT_GE(expect_dem_syncs(e1), 1);
  run_case(kDevice, "cases/settling.toml", sets, g2);
  for (const char* s : {"velocity_z", "z", "cg_iterations"}) {
    expect_same_series(h, g1, s);
    expect_same_series(g1, g2, s);
  }
  EXPECT_EQ(summary(h), summary(g1));
  EXPECT_EQ(summary(g1), summary(g2));
  EXPECT_NE(summary(h).find("\"fluid_steps\": 100"), std::string::npos) << summary(h);
  // Every host <-> device copy of fluid data: the arrays mapped once (the first step), the
  // deposition's fields up at each later step (99), u, v, w, p down for each step's sampling (100),
  // none for the output (fluid.h5 at the end reads the sampling's copy) and none for the checks
  // (check_fluid and the CFL limit reduce on the device; only block partials come down).
  const std::vector<long> n = fluid_syncs(e1);
  ASSERT_EQ(n.size(), 6u) << e1;
  EXPECT_EQ(n[0], 1) << "maps";
  EXPECT_EQ(n[1], 99) << "inputs up";
  EXPECT_EQ(n[2], 100) << "fields down for the coupling";
  EXPECT_EQ(n[3], 0) << "fields down for output";
  EXPECT_EQ(n[4], 0) << "fields down for the checks";
  EXPECT_GT(n[5], 100) << "reduction partials (CG inner products, checks)";
}

TEST(Device, CoupledSettlingWithJacobiMatchesHost)
{
  // The Jacobi preconditioner: the host solves with its one-pass Chronopoulos-Gear wavefront, the
  // device with a plain Jacobi-PCG (projection.cpp), so the pressure differs by round-off within
  // the CG tolerance. Tolerance on the settling velocity and height: 1e-10 relative (velocity floor
  // 1e-6 m/s), the CG's relative residual; measured 6e-15 (velocity) and 0 (height), against 3e-5
  // for one stale field on the device (docs/performance.md). Two device runs: bitwise.
  const std::string sets = "--set time.end=0.005 --set fluid.preconditioner=jacobi";
  const std::string h = out("device_jacobi_host"), g1 = out("device_jacobi_gpu1"),
                    g2 = out("device_jacobi_gpu2");
  run_case(kHost, "cases/settling.toml", sets, h);
  run_case(kDevice, "cases/settling.toml", sets, g1);
  run_case(kDevice, "cases/settling.toml", sets, g2);
  for (const char* s : {"velocity_z", "z", "cg_iterations"}) expect_same_series(g1, g2, s);
  EXPECT_EQ(summary(g1), summary(g2));
  const auto vh = io::read_series(h + "/result.h5", "velocity_z"),
             vg = io::read_series(g1 + "/result.h5", "velocity_z");
  const auto zh = io::read_series(h + "/result.h5", "z"),
             zg = io::read_series(g1 + "/result.h5", "z");
  const double dv = max_rel_diff(vg, vh, 1e-6), dz = max_rel_diff(zg, zh, 1e-6);
  std::printf("Jacobi host vs device: velocity %.3g, height %.3g (largest relative difference)\n",
              dv, dz);
  EXPECT_GE(dv, 0.0) << "series lengths";
  EXPECT_LT(dv, 1e-10);
  EXPECT_GE(dz, 0.0) << "series lengths";
  EXPECT_LT(dz, 1e-10);
}

TEST(Device, RunawayFluidStepStopsAsOnTheHost)
{
  // The fluid check on the device (GuardsCli.RunawayFluidStepExitsThree's run): the per-block flags
  // find the runaway face, the fields come down once (the one check sync) and the message names the
  // host path's cell, step and time. Tolerance: none (the same text).
  const std::string args =
      " --quiet --force --set time.fluid_dt=0.1 --set species.particle.count=300 "
      "--set time.end=0.5 --out ";
  const cftest::CliResult h =
      cftest::run_cli("run " + src("cases/packing_liquid.toml") + args + out("device_runaway_host"),
                      "device_runaway_host.txt", kHost);
  const cftest::CliResult g =
      cftest::run_cli("run " + src("cases/packing_liquid.toml") + args + out("device_runaway_gpu"),
                      "device_runaway_gpu.txt", kDevice + " CAKEFLOW_FLUID_SYNCS=1");
  EXPECT_EQ(h.code, 3) << h.err;
  EXPECT_EQ(g.code, 3) << g.err;
  auto stop_line = [](const std::string& err) {
    const auto a = err.find("run stopped at step ");
    return a == std::string::npos ? std::string() : err.substr(a, err.find('\n', a) - a);
  };
  EXPECT_NE(stop_line(h.err).find(" s: fluid velocity"), std::string::npos) << h.err;
  EXPECT_EQ(stop_line(h.err), stop_line(g.err));
  const std::vector<long> n = fluid_syncs(g.err);
  ASSERT_EQ(n.size(), 6u) << g.err;
  EXPECT_EQ(n[4], 1) << "one check sync, to name the cell";
}
