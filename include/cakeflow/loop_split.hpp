// cakeflow/loop_split.hpp -- LoopSplit, the measured static schedule of the DEM step's hot loops,
// and SplitUse, the handle a kernel loop takes to follow it (cakeflow/parallel.hpp's parallel_for).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cakeflow {

using Index = std::int64_t;  // the loop index of every kernel (as in cakeflow/parallel.hpp)

// A static schedule shared by the hot loops of a DEM step and balanced by their measured cost.
// The loops run over the same blocks (the contact blocks), and thread t runs the contiguous
// blocks [at[t], at[t+1]) in each of them, so a particle's data stays in one core's cache from
// pass to pass. Each timed loop ("phase") records the time of every block; once per step the
// boundaries move to where the smoothed times predict the shortest step.
//
// Why measured and not counted: the cost of a block is uneven (the owner of a pair does its work,
// so early contact blocks write the halo records that later particles read, and a block whose
// pairs reach another thread's particles pays for the cache lines that cross) and the cores need
// not be equally fast (a hybrid laptop CPU, a VM core that shares its physical core). Which
// thread runs a block never changes what the block computes, so results stay bitwise identical
// for any thread count and any split.
struct LoopSplit {
  static constexpr int kMaxThreads = 64;
  static constexpr int kMaxPhases = 4;
  // The boundaries move only when that shortens the predicted step by more than this fraction:
  // the measured times jitter by a few per cent, and a split that follows the jitter costs more
  // than it gains.
  static constexpr double kHysteresis = 0.02;
  // Weight of the newest step in the smoothed costs (about ten steps remembered).
  static constexpr double kWeight = 0.1;

  // Sets the number of blocks and of timed phases (host, outside kernels: the only allocation);
  // equal ranges to begin with.
  void prepare(Index n_blocks, int n_phases)
  {
    if (n_blocks == n && n_phases == phases) return;
    n = n_blocks;
    phases = n_phases < kMaxPhases ? n_phases : kMaxPhases;
    cost.assign(static_cast<std::size_t>(phases * n), 0.0);
    last.assign(static_cast<std::size_t>(phases * n), 0.0);
    prefix.assign(static_cast<std::size_t>(phases * (n + 1)), 0.0);
    for (int q = 0; q < kMaxPhases; ++q) {
      weight[q] = 0.0;
      ran[q] = seen[q] = false;
    }
    threads = 0;
  }
  bool ready(Index n_iter) const { return n_iter == n && n > 0; }

  // Equal ranges for a new thread count; the learned boundaries otherwise.
  void fit(int nthreads)
  {
    if (nthreads == threads) return;
    threads = nthreads;
    for (int t = 0; t <= threads; ++t) at[t] = n * t / threads;
  }

  // Once per step (host): fold the phases' block times into the smoothed costs, then move the
  // boundaries if the best split found predicts a step shorter by more than kHysteresis.
  void rebalance()
  {
    if (threads < 2 || n <= 0) return;
    bool any = false;
    for (int q = 0; q < phases; ++q) {
      // How often the phase runs per step (the last step of a batch has no fused pass).
      weight[q] =
          seen[q] ? (1.0 - kWeight) * weight[q] + (ran[q] ? kWeight : 0.0) : (ran[q] ? 1.0 : 0.0);
      if (!ran[q]) continue;
      const double w = seen[q] ? kWeight : 1.0;
      double* c = cost.data() + q * n;
      double* l = last.data() + q * n;
      for (Index i = 0; i < n; ++i) {
        c[i] = (1.0 - w) * c[i] + w * l[i];
        l[i] = 0.0;
      }
      seen[q] = true;
      ran[q] = false;
      any = true;
    }
    if (!any) return;
    for (int q = 0; q < phases; ++q) {
      double* pre = prefix.data() + q * (n + 1);
      const double* c = cost.data() + q * n;
      pre[0] = 0.0;
      for (Index i = 0; i < n; ++i) pre[i + 1] = pre[i] + c[i];
    }
    Index best[kMaxThreads + 1];
    balanced(best);
    double f_best = predicted(best);
    // Few threads: improve each boundary in turn by a scan between its neighbours (the phases
    // need not be skewed the same way, which the summed-cost split above cannot see).
    if (threads <= 8) {
      Index cand[kMaxThreads + 1];
      for (int t = 0; t <= threads; ++t) cand[t] = at[t];
      for (int k = 1; k < threads; ++k) {
        Index keep = cand[k];
        double f_keep = predicted(cand);
        for (Index b = cand[k - 1]; b <= cand[k + 1]; ++b) {
          cand[k] = b;
          const double f = predicted(cand);
          if (f < f_keep) {
            f_keep = f;
            keep = b;
          }
        }
        cand[k] = keep;
      }
      const double f_cand = predicted(cand);
      if (f_cand < f_best) {
        f_best = f_cand;
        for (int t = 0; t <= threads; ++t) best[t] = cand[t];
      }
    }
    if (f_best < (1.0 - kHysteresis) * predicted(at))
      for (int t = 1; t < threads; ++t) at[t] = best[t];
  }

  // Predicted step time of a split: per phase, its longest range, weighted by how often it runs.
  double predicted(const Index* b) const
  {
    double f = 0.0;
    for (int q = 0; q < phases; ++q) {
      const double* pre = prefix.data() + q * (n + 1);
      double m = 0.0;
      for (int t = 0; t < threads; ++t) {
        const double r = pre[b[t + 1]] - pre[b[t]];
        m = r > m ? r : m;
      }
      f += weight[q] * m;
    }
    return f;
  }

  // Boundary k where the weighted summed cost is nearest k / threads of its total.
  void balanced(Index* b) const
  {
    b[0] = 0;
    b[threads] = n;
    auto sum = [&](Index i) {
      double s = 0.0;
      for (int q = 0; q < phases; ++q) s += weight[q] * prefix[q * (n + 1) + i];
      return s;
    };
    const double total = sum(n);
    Index i = 0;
    for (int k = 1; k < threads; ++k) {
      const double target = total * k / threads;
      while (i < n && sum(i + 1) <= target) ++i;
      // Blocks [0, i) lie below the target; block i crosses it: end before or after it.
      b[k] = i + ((i < n && sum(i + 1) - target < target - sum(i)) ? 1 : 0);
      if (b[k] < b[k - 1]) b[k] = b[k - 1];
    }
  }

  Index n = -1;     // blocks
  int phases = 0;   // timed loops per step
  int threads = 0;  // threads the boundaries are for
  Index at[kMaxThreads + 1] = {};
  double weight[kMaxPhases] = {};
  bool ran[kMaxPhases] = {}, seen[kMaxPhases] = {};
  std::vector<double> cost;    // smoothed seconds per block, [phase * n + block]
  std::vector<double> last;    // this step's seconds per block (written by the threads)
  std::vector<double> prefix;  // prefix sums of cost, [phase * (n + 1) + block]
};

// Which split a loop follows, and as which timed phase (-1: follows the boundaries, untimed).
struct SplitUse {
  LoopSplit* split = nullptr;
  int phase = -1;
};

}  // namespace cakeflow
