// The threads' balanced split of the blocks (LoopSplit, include/cakeflow/parallel.hpp): every
// block runs exactly once whatever the boundaries and the team, and the boundaries follow the
// measured costs, with hysteresis. Exact checks: the split is integer bookkeeping, and the costs
// below are set by hand, so no tolerance applies.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <vector>

#include "cakeflow/parallel.hpp"

using namespace cakeflow;

namespace {
// A split of n blocks for two threads with the given per-block costs of phase 0, as if measured.
LoopSplit measured(const std::vector<double>& cost)
{
  LoopSplit s;
  s.prepare(static_cast<Index>(cost.size()), 1);
  s.fit(2);
  s.last = cost;
  s.ran[0] = true;
  return s;
}
}  // namespace

TEST(LoopSplit, EveryBlockRunsOnceForAnyBoundaries)
{
  device::HostScope host;  // the host threads' split (an offload build's device path has none)
  omp_set_num_threads(2);
  const Index n = 37;
  for (Index b = 0; b <= n; ++b) {
    LoopSplit s;
    s.prepare(n, 1);
    s.fit(2);
    s.at[1] = b;  // every boundary, the empty ranges included
    std::vector<int> runs(n, 0);
    int* r = runs.data();
    parallel_for(n, SplitUse{&s, 0}, [=](Index i) { ++r[i]; });
    for (Index i = 0; i < n; ++i) ASSERT_EQ(runs[i], 1) << "boundary " << b << " block " << i;
    // The timed phase recorded a time for every block that ran.
    for (Index i = 0; i < n; ++i) EXPECT_GE(s.last[i], 0.0);
    EXPECT_TRUE(s.ran[0]);
  }
}

TEST(LoopSplit, ASmallerTeamRunsTheRangesRoundRobin)
{
  device::HostScope host;  // the host threads' split (an offload build's device path has none)
  // Inside a parallel region with nesting off, the inner team has one thread while the ranges
  // are made for two: the one thread must run both.
  omp_set_num_threads(2);
  omp_set_max_active_levels(1);
  std::vector<std::vector<int>> runs(2, std::vector<int>(20, 0));
#pragma omp parallel num_threads(2)
  {
    LoopSplit s;
    s.prepare(20, 1);
    int* r = runs[omp_get_thread_num()].data();
    parallel_for(20, SplitUse{&s, 0}, [=](Index i) { ++r[i]; });
  }
  for (const auto& one : runs)
    for (int c : one) EXPECT_EQ(c, 1);
}

TEST(LoopSplit, MovesBlocksFromTheSlowerRange)
{
  // Blocks 0-3 cost 3, blocks 4-7 cost 1: the equal split [0,4) [4,8) takes 12 against 4. Half
  // the total (16) is crossed inside block 2, nearer its end: boundary 3, ranges 9 and 7.
  LoopSplit s = measured({3, 3, 3, 3, 1, 1, 1, 1});
  EXPECT_EQ(s.at[1], 4);
  s.rebalance();
  EXPECT_EQ(s.at[1], 3);
  EXPECT_DOUBLE_EQ(s.predicted(s.at), 9.0);
}

TEST(LoopSplit, KeepsTheSplitWhenTheGainIsWithinTheJitter)
{
  // 1000 blocks, the first half 2 % dearer: ranges of 510 and 500. The best boundary (about 495)
  // would take 505, 1 % less, inside the 2 % hysteresis: the split stays.
  std::vector<double> cost(1000, 1.0);
  for (int i = 0; i < 500; ++i) cost[i] = 1.02;
  LoopSplit s = measured(cost);
  s.rebalance();
  EXPECT_EQ(s.at[1], 500);
  // 5 % dearer (ranges 525 and 500): the best boundary takes about 512, 2.4 % less: it moves.
  for (int i = 0; i < 500; ++i) cost[i] = 1.05;
  LoopSplit t = measured(cost);
  t.rebalance();
  EXPECT_LT(t.at[1], 500);
}

TEST(LoopSplit, BalancesTheStepNotTheSummedCost)
{
  // Two passes, each ended by a barrier: a split takes max(phase 0 ranges) + max(phase 1 ranges).
  // Phase 0 costs 1 per block; phase 1 has all its cost (3 + 3) in blocks 0 and 1. The split at
  // half the summed cost (boundary 2) takes 6 + 6 = 12; boundary 1 takes 7 + 3 = 10 and boundary
  // 4 takes 4 + 6 = 10, the best of all. Starting from boundary 6 (12), the split must end at a
  // best one.
  LoopSplit s;
  s.prepare(8, 2);
  s.fit(2);
  s.last = {1, 1, 1, 1, 1, 1, 1, 1, /* phase 1 */ 3, 3, 0, 0, 0, 0, 0, 0};
  s.ran[0] = s.ran[1] = true;
  s.at[1] = 6;
  s.rebalance();
  Index at[3] = {0, 2, 8};
  EXPECT_DOUBLE_EQ(s.predicted(at), 12.0);  // the summed-cost split
  double best = 1e300;
  for (Index b = 0; b <= 8; ++b) {
    at[1] = b;
    best = std::min(best, s.predicted(at));
  }
  EXPECT_DOUBLE_EQ(best, 10.0);
  EXPECT_DOUBLE_EQ(s.predicted(s.at), best) << "boundary " << s.at[1];
}

TEST(LoopSplit, AnUnpreparedSplitFallsBackToTheStaticSchedule)
{
  device::HostScope host;  // the host threads' split (an offload build's device path has none)
  omp_set_num_threads(2);
  LoopSplit s;  // never prepared: n = -1
  std::vector<int> runs(10, 0);
  int* r = runs.data();
  parallel_for(10, SplitUse{&s, 0}, [=](Index i) { ++r[i]; });
  for (int c : runs) EXPECT_EQ(c, 1);
  EXPECT_FALSE(s.ran[0]);
}

TEST(LoopSplit, EachThreadKnowsItsOwnBlocks)
{
  device::HostScope host;  // the host threads' split (an offload build's device path has none)
  // own_blocks() inside the loop body names the range of the thread that runs the block: the
  // contact pass streams a halo record exactly when its partner lies outside that range, so a
  // wrong range would only cost speed, never change a result -- but it must be the real one.
  // Exact: integer bookkeeping.
  omp_set_num_threads(2);
  const Index n = 12;
  LoopSplit s;
  s.prepare(n, 1);
  s.fit(2);
  s.at[1] = 5;
  std::vector<Index> lo(n, -1), hi(n, -1);
  std::vector<int> team(n, 0);
  Index* l = lo.data();
  Index* h = hi.data();
  int* t = team.data();
  const SplitUse use{&s, -1};
  parallel_for(n, use, [=](Index b) {
    own_blocks(use, n, l[b], h[b]);
    t[b] = omp_get_num_threads();
  });
  // With two threads in the team each block sees its thread's range; a smaller team (dynamic
  // threads) runs the ranges round robin and sees all blocks as its own. The offload build
  // streams nothing and reports all blocks as every thread's own, on the host fallback too.
  for (Index b = 0; b < n; ++b) {
    const bool two = team[b] == 2 && !CAKEFLOW_OFFLOAD;
    EXPECT_EQ(lo[b], two ? (b < 5 ? 0 : 5) : 0) << "block " << b;
    EXPECT_EQ(hi[b], two ? (b < 5 ? 5 : n) : n) << "block " << b;
  }
  // One thread, or no split: every block is the thread's own (nothing is streamed).
  omp_set_num_threads(1);
  parallel_for(n, use, [=](Index b) { own_blocks(use, n, l[b], h[b]); });
  for (Index b = 0; b < n; ++b) EXPECT_TRUE(lo[b] == 0 && hi[b] == n) << "block " << b;
  omp_set_num_threads(2);
  parallel_for(n, SplitUse{}, [=](Index b) { own_blocks(SplitUse{}, n, l[b], h[b]); });
  for (Index b = 0; b < n; ++b) EXPECT_TRUE(lo[b] == 0 && hi[b] == n) << "block " << b;
}
