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
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "coupling.hpp"
#include "materials.hpp"
#include "output.hpp"
#include "particles.hpp"
#include "test_support.hpp"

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
// S, list down L, state down D" (CAKEFLOW_DEM_SYNCS=1, host/dem.cpp) or "cakeflow: coupling
// syncs: samples down S, samples up U, particles down P" (host/coupling.cpp).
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

// fluid_syncs(err): the fluid's line; fluid_syncs(err, "coupling"): the coupling's.
std::vector<long> fluid_syncs(const std::string& err, const std::string& what = "fluid")
{
  return sync_counts(err, "cakeflow: " + what + " syncs:");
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

namespace {

// The coupling's state after two depositions and a sampling (the second deposition has
// coefficients for the self-induced correction) of 120 random spheres (two sizes, some straddling
// the periodic faces and the bottom and top planes) in a 4 x 4 x 8 grid, the DEM resident on the
// device (finalize; never stepped) and a non-uniform flow: the device path, or the host path inside
// a HostScope. The host copies are read after the syncs an experiment makes. 0.7 % solid: dilute
// enough that the self-induced correction acts on some spheres, dense enough that cells share them.
struct CouplingState {
  std::vector<double> sample[13], cell[5];
};

CouplingState couple_random_bed(bool on_host)
{
  std::optional<device::HostScope> host;
  if (on_host) host.emplace();
  DemSystem dem;
  cftest::set_box(dem, 3e-3, 3e-3, 6e-3, 1, 1, 0);
  dem.table = ContactTable{};
  dem.table.n_mat = 3;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      dem.table.at(a, b) = mix_pair(1e8, 0.3, 1e8, 0.3, cftest::interaction(0.5, 0.3, 0.0));
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ux(0.0, 3e-3), uz(0.0, 6e-3), uv(-0.01, 0.01);
  for (int i = 0; i < 120; ++i) {
    const int sp = i % 3 == 0 ? 0 : 1;
    const double r = sp == 0 ? 125e-6 : 50e-6;
    double x = ux(rng), y = ux(rng), z = uz(rng);
    if (i < 20) x = 3e-3 - 0.3 * r;
    if (i >= 20 && i < 40) y = 0.2 * r;
    if (i >= 40 && i < 50) z = 0.5 * r;
    if (i >= 50 && i < 60) z = 6e-3 - 0.5 * r;
    dem.particles.add(i, sp, x, y, z, r, 2500.0 + 3000.0 * sp);
    dem.particles.vz[i] = uv(rng);
  }
  dem.finalize();
  FluidGrid g;
  g.nx = g.ny = 4;
  g.nz = 8;
  for (double& h : g.h) h = 7.5e-4;
  g.bottom = ZBoundary::Wall;
  g.top = ZBoundary::Outlet;
  FluidSolver fluid(g, FluidProps{}, CgOptions{});
  for (std::size_t k = 0; k < fluid.w.size(); ++k) fluid.w[k] = -0.01 * (1.0 + 0.1 * (k % 7));
  for (std::size_t k = 0; k < fluid.p.size(); ++k) fluid.p[k] = 3.0 * (k % 5);
  DragParams dp;
  dp.self_induced = true;
  Coupling c(dem, fluid, dp);
  EXPECT_EQ(c.on_device(), !on_host);
  c.deposit();
  c.sample();
  c.deposit();
  c.sync_host();
  fluid.sync_host(FluidSync::Output);
  CouplingState st;
  const std::vector<double>* s[13] = {&c.ux,        &c.uy,        &c.uz,      &c.eps,  &c.dmean,
                                      &c.fx,        &c.fy,        &c.fz,      &c.beta, &c.self_u[0],
                                      &c.self_u[1], &c.self_u[2], &c.self_eps};
  for (int a = 0; a < 13; ++a) st.sample[a] = *s[a];
  const std::vector<double>* f[5] = {&fluid.eps, &fluid.eps_old, &fluid.beta, &fluid.upx,
                                     &fluid.upz};
  for (int a = 0; a < 5; ++a) st.cell[a] = *f[a];
  return st;
}

}  // namespace

TEST(Device, CouplingKernelsEqualTheHostPathBitwise)
{
  // The deposition, sampling, self-induced correction and drag coefficients on the device against
  // the same kernels on the host copies, in one process: a missing map, a missing copy in
  // Coupling::sync_host or FluidSolver::sync_host, or a kernel that differs on the device shows
  // as a difference. Tolerance: none (the same compiler's arithmetic, the same summation order;
  // sort_by_key gives counting_sort's order).
  ASSERT_GT(omp_get_num_devices(), 0);
  ASSERT_TRUE(device::present()) << "CAKEFLOW_DEVICE=gpu";
  const CouplingState d = couple_random_bed(false), h = couple_random_bed(true);
  const char* names[13] = {"ux", "uy",   "uz",      "eps",     "dmean",   "fx",      "fy",
                           "fz", "beta", "self_ux", "self_uy", "self_uz", "self_eps"};
  for (int a = 0; a < 13; ++a) EXPECT_TRUE(same_bits(d.sample[a], h.sample[a])) << names[a];
  const char* cells[5] = {"eps", "eps_old", "beta", "upx", "upz"};
  for (int a = 0; a < 5; ++a) EXPECT_TRUE(same_bits(d.cell[a], h.cell[a])) << cells[a];
  double corrected = 0.0;
  for (double x : h.sample[11]) corrected += std::fabs(x);
  EXPECT_GT(corrected, 0.0) << "the self-induced correction must act somewhere";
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
  // A coupled run: 100 fluid steps of the settling case, every kernel of it on the device: the DEM
  // with the per-particle fluid force, the deposition (cell keys, the coloured 29-point sums, eps and
  // the drag fields), the sampling and the drag coefficients, and the fluid step (predictor,
  // pressure operator, multigrid-PCG, correction, the fluid checks). A missing map or a stale copy
  // on either side changes the drag and the velocity. With the self-induced correction (a sphere
  // alone: its full weight), so that kernel runs on the device too.
  const std::string sets = "--set time.end=0.005 --set drag.self_induced=true";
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
  // Every host <-> device copy of fluid data: the arrays mapped once (the first deposition), no
  // inputs up (the deposition writes them on the device), none down for the coupling, one for the
  // output (fluid.h5 at the end) and none for the checks (check_fluid and the CFL limit reduce on
  // the device; only block partials come down).
  const std::vector<long> n = fluid_syncs(e1);
  ASSERT_EQ(n.size(), 6u) << e1;
  EXPECT_EQ(n[0], 1) << "maps";
  EXPECT_EQ(n[1], 0) << "inputs up";
  EXPECT_EQ(n[2], 0) << "fields down for the coupling";
  EXPECT_EQ(n[3], 1) << "fields down for output";
  EXPECT_EQ(n[4], 0) << "fields down for the checks";
  EXPECT_GT(n[5], 100) << "reduction partials (CG inner products, checks)";
  // The coupling's copies: the samples down once per interval for the settling observer's
  // averages (100; output), none up (no particle source), and the particles down 250 times: the
  // particle guard after each of the 100 batches and the observer's read of the sphere after each
  // (control flow and output), 4 at set-up and for the end's snapshot and checkpoint, and 46 for
  // the spin-damping guard (Simulation::check_spin_damping: at most once per 1e-4 s of simulated
  // time, so about 50 in these 5 ms; control flow). (Before the
  // coupling ran on the device: 1 map, 99 inputs up, 100 fields down for the coupling, 0 for the
  // output, and every deposition brought the particles down and every interval sent the samples
  // up, 100 more of each.)
  const std::vector<long> m = fluid_syncs(e1, "coupling");
  ASSERT_EQ(m.size(), 3u) << e1;
  EXPECT_EQ(m[0], 100) << "samples down (the observer)";
  EXPECT_EQ(m[1], 0) << "samples up";
  EXPECT_EQ(m[2], 250) << "particles down (guards, observer, output)";
}

TEST(Device, CoupledPackingEqualsHostBitwise)
{
  // 300 spheres falling through liquid, 50 fluid steps: what the one-sphere settling run cannot
  // reach of the coupling on the device, the cell sort of many particles, the coloured blocks of
  // the 29-point deposition (several colours, shared cells) and the sampling of a non-uniform
  // field, with DEM rebuilds between fluid steps. Tolerance: none (as above).
  const std::string sets =
      "--set species.particle.count=300 --set time.end=0.01 "
      "--set output.snapshot_interval=0.005 --set experiment.min_time=1.0";
  const std::string h = out("device_liquid_host"), g1 = out("device_liquid_gpu1"),
                    g2 = out("device_liquid_gpu2");
  run_case(kHost, "cases/packing_liquid.toml", sets, h);
  const std::string e1 =
      run_case(kDevice + " CAKEFLOW_FLUID_SYNCS=1", "cases/packing_liquid.toml", sets, g1);
  run_case(kDevice, "cases/packing_liquid.toml", sets, g2);
  expect_same_checkpoint(h, g1);
  expect_same_checkpoint(g1, g2);
  for (const char* s : {"kinetic_energy", "z_top"}) {
    expect_same_series(h, g1, s);
    expect_same_series(g1, g2, s);
  }
  EXPECT_EQ(summary(h), summary(g1));
  EXPECT_EQ(summary(g1), summary(g2));
  // No per-step copy of the fluid's inputs or fields (the deposition and the sampling run on the
  // device); the samples never come down (no observer reads them) nor go up.
  const std::vector<long> n = fluid_syncs(e1), m = fluid_syncs(e1, "coupling");
  ASSERT_EQ(n.size(), 6u) << e1;
  ASSERT_EQ(m.size(), 3u) << e1;
  EXPECT_EQ(n[1], 0) << "inputs up";
  EXPECT_EQ(n[2], 0) << "fields down for the coupling";
  EXPECT_EQ(m[0], 0) << "samples down";
  EXPECT_EQ(m[1], 0) << "samples up";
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
