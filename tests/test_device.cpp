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

// `cakeflow run CASE SETS --out DIR` with the environment ENV (device, threads, blocks).
void run_case(const std::string& env, const std::string& cs, const std::string& sets,
              const std::string& dir)
{
  std::filesystem::remove_all(dir);
  const cftest::CliResult r = cftest::run_cli(
      "run " + src(cs) + " " + sets + " --quiet --out " + dir, "device_stderr.txt", env);
  ASSERT_EQ(r.code, 0) << env << ": " << r.err;
}

// summary.json without the lines that depend on the machine (wall time, rate, threads).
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
  // The two-line check that the device memory is separate: an array mapped `to:` and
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
  // (whose history crosses to the host and back), the near list's remakes.
  const std::string sets =
      "--set species.particle.count=300 --set domain.size=[2e-3,2e-3,4e-3] "
      "--set insertion.region_max=[2e-3,2e-3,3.9e-3] --set time.end=0.025 "
      "--set output.snapshot_interval=0.0125 --set experiment.min_time=1.0";
  const std::string h = out("device_pack_host"), g1 = out("device_pack_gpu1"),
                    g2 = out("device_pack_gpu2");
  run_case(kHost, "cases/packing.toml", sets, h);
  run_case(kDevice, "cases/packing.toml", sets, g1);
  run_case(kDevice, "cases/packing.toml", sets, g2);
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
  // A coupled run: 100 fluid steps of the settling case (the fluid and the coupling on the host,
  // the DEM with the per-particle fluid force on the device, the samples copied up after each
  // fluid step). A stale device copy of the samples changes the drag and the velocity.
  const std::string sets = "--set time.end=0.005";
  const std::string h = out("device_settle_host"), g1 = out("device_settle_gpu1"),
                    g2 = out("device_settle_gpu2");
  run_case(kHost, "cases/settling.toml", sets, h);
  run_case(kDevice, "cases/settling.toml", sets, g1);
  run_case(kDevice, "cases/settling.toml", sets, g2);
  for (const char* s : {"velocity_z", "z", "cg_iterations"}) {
    expect_same_series(h, g1, s);
    expect_same_series(g1, g2, s);
  }
  EXPECT_EQ(summary(h), summary(g1));
  EXPECT_EQ(summary(g1), summary(g2));
  EXPECT_NE(summary(h).find("\"fluid_steps\": 100"), std::string::npos) << summary(h);
}
