// Results are bitwise identical for any OMP_NUM_THREADS (DESIGN sec. 3).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <map>

#include "output.hpp"
#include "run.hpp"

using namespace cakeflow;

TEST(Determinism, PackingIsBitwiseIdenticalForOneAndTwoThreads)
{
  // A short pour of 800 spheres: 40 ms, long enough for a dense bottom layer with many sliding
  // and rolling contacts, neighbour rebuilds and re-sorts. Tolerance: none, bit-for-bit.
  const std::vector<std::string> sets = {"species.particle.count=800",
                                         "domain.size=[2e-3,2e-3,6e-3]",
                                         "time.end=0.04",
                                         "insertion.region_max=[2e-3,2e-3,5.9e-3]",
                                         "output.snapshot_interval=0.02",
                                         "experiment.min_time=1.0"};
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/packing.toml", sets);
  std::vector<ParticleSoA> finals;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    RunOptions o;
    o.quiet = true;
    o.out_dir = std::string(CAKEFLOW_TEST_OUT) + "/determinism_" + std::to_string(threads);
    run_packing(c, o);
    ParticleSoA p(c.particles.contact_capacity);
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

TEST(Restart, ResumesFromTheCheckpointWhereTheRunStopped)
{
  // A 20 ms pour, then restarts from its checkpoint: one more step moves no sphere by more than
  // |v| dt (so the state is the stored one, not a new insertion), and a 10 ms continuation runs
  // only the remaining steps and ends at time.end.
  const std::string dir = std::string(CAKEFLOW_TEST_OUT) + "/restart";
  const std::string pack = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/packing.toml";
  std::vector<std::string> sets = {"species.particle.count=500",
                                   "domain.size=[2e-3,2e-3,6e-3]",
                                   "insertion.region_max=[2e-3,2e-3,5.9e-3]",
                                   "time.end=0.02",
                                   "output.snapshot_interval=0.01",
                                   "experiment.min_time=1.0"};
  RunOptions o;
  o.quiet = true;
  o.out_dir = dir + "/first";
  run_packing(load_case(pack, sets), o);
  ParticleSoA before(16);
  double t1;
  long s1;
  io::read_checkpoint(o.out_dir + "/checkpoint.h5", t1, s1, before);
  EXPECT_NEAR(t1, 0.02, 1e-12);
  EXPECT_EQ(s1, 40000);
  std::map<Id, Index> at;
  double vmax = 0.0;
  for (Index i = 0; i < before.size(); ++i) {
    at[before.id[i]] = i;
    vmax = std::max(vmax, std::sqrt(before.vx[i] * before.vx[i] + before.vy[i] * before.vy[i] +
                                    before.vz[i] * before.vz[i]));
  }

  RunOptions r = o;
  r.restart = o.out_dir + "/checkpoint.h5";
  sets[3] = "time.end=0.0200005";  // one step of 5e-7 s
  r.out_dir = dir + "/one_step";
  // steps counts the whole run (40,000 before the checkpoint); one was run here.
  EXPECT_EQ(run_packing(load_case(pack, sets), r).steps, 40001);
  ParticleSoA after(16);
  double t2;
  long s2;
  io::read_checkpoint(r.out_dir + "/checkpoint.h5", t2, s2, after);
  ASSERT_EQ(after.size(), before.size());
  // One step moves a sphere by at most (|v| + g dt) dt; 2x for the contact forces of that step.
  const double bound = 2.0 * (vmax + 9.81 * 5e-7) * 5e-7;
  for (Index i = 0; i < after.size(); ++i) {
    const Index b = at.at(after.id[i]);
    EXPECT_LE(std::fabs(after.z[i] - before.z[b]), bound) << after.id[i];
    double dx = after.x[i] - before.x[b];
    dx -= 2e-3 * std::nearbyint(dx / 2e-3);  // x is periodic (2 mm): a sphere may wrap
    EXPECT_LE(std::fabs(dx), bound) << after.id[i];
  }

  sets[3] = "time.end=0.03";
  r.out_dir = dir + "/resumed";
  const ExperimentResult res = run_packing(load_case(pack, sets), r);
  EXPECT_EQ(res.steps, 60000);  // the whole run; only the remaining 10 ms were run:
  EXPECT_EQ(res.particle_steps, 20000 * res.n_particles);
  EXPECT_NEAR(res.sim_time, 0.03, 1e-12);
  EXPECT_EQ(res.n_particles, before.size());

  // With another step (1e-6 s) the clock continues from the checkpoint's time, not from
  // steps x the new dt (which would put it at 0.04 s and end the run at once): 10 ms more take
  // 10,000 steps after the 40,000 before the checkpoint. Tolerance 1e-12 s: round-off of t + n dt.
  sets[3] = "time.end=0.03";
  sets.push_back("time.dt=1e-6");
  r.out_dir = dir + "/other_dt";
  const ExperimentResult res2 = run_packing(load_case(pack, sets), r);
  EXPECT_EQ(res2.steps, 50000);
  EXPECT_NEAR(res2.sim_time, 0.03, 1e-12);
}
