// Results are bitwise identical for any OMP_NUM_THREADS (DESIGN sec. 3).
#include <gtest/gtest.h>

#include <omp.h>

#include <cstring>

#include "output.hpp"
#include "run.hpp"

using namespace cakeflow;

TEST(Determinism, PackingIsBitwiseIdenticalForOneAndTwoThreads)
{
  // A short pour of 800 spheres: 40 ms, long enough for a dense bottom layer with many sliding
  // and rolling contacts, neighbour rebuilds and re-sorts. Tolerance: none, bit-for-bit.
  const std::vector<std::string> sets = {"species.particle.count=800", "domain.size=[2e-3,2e-3,6e-3]",
                                         "time.end=0.04", "insertion.region_max=[2e-3,2e-3,5.9e-3]",
                                         "output.snapshot_interval=0.02", "experiment.min_time=1.0"};
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/packing.toml", sets);
  std::vector<ParticleSoA> finals;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    RunOptions o;
    o.quiet = true;
    o.out_dir = std::string(CAKEFLOW_TEST_OUT) + "/determinism_" + std::to_string(threads);
    run_packing(c, o);
    ParticleSoA p(c.contact_capacity);
    double t;
    long step;
    io::read_checkpoint(o.out_dir + "/checkpoint.h5", t, step, p);
    finals.push_back(std::move(p));
  }
  const ParticleSoA &a = finals[0], &b = finals[1];
  ASSERT_EQ(a.size(), b.size());
  long contacts = 0;
  for (Index i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    // Bitwise: compare the representations, not within a tolerance.
    EXPECT_EQ(std::memcmp(&a.x[i], &b.x[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&a.y[i], &b.y[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&a.z[i], &b.z[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&a.vz[i], &b.vz[i], sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&a.wx[i], &b.wx[i], sizeof(double)), 0) << i;
    contacts += a.hist_n[a.hist_cur][i];
  }
  EXPECT_GT(contacts, 800) << "the test must exercise contacts";
  omp_set_num_threads(2);
}
