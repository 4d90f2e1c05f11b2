// cakeflow/parallel.hpp -- the single layer between kernels and the parallel back end.
//
// Every kernel loop is written once, as a loop body over an index:
//
//     parallel_for(n, [=](Index i) { ... });
//
// Host build:    `#pragma omp parallel for schedule(static)` (OpenMP threads).
// Offload build: `#pragma omp target teams distribute parallel for` (CAKEFLOW_OFFLOAD, GCC nvptx)
//                when a device is present (device::active()); without one the same body runs in
//                the host loop above (GCC's host fallback of a target region costs milliseconds a
//                launch, which a DEM step of a few microseconds cannot afford). Arrays must be
//                resident on the device (device::enter); kernel views hold device addresses
//                (device::device_ptr), so the body captured by value is valid where it runs.
//
// Functions called from kernels are wrapped in CAKEFLOW_KERNEL_BEGIN / CAKEFLOW_KERNEL_END so that
// they are compiled for the device as well (`omp declare target`).
//
// Rules (DESIGN section 3): no atomic updates, no critical sections, no locks in kernels. Reductions go
// through fixed-size blocks (kReductionBlock) whose partial results are combined on the host in a
// fixed order, so results are bitwise identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <omp.h>

#include "cakeflow/config.hpp"

namespace cakeflow {

using Index = std::int64_t;

// Block size for deterministic reductions: partial sums are formed over fixed index blocks, never
// over "whatever a thread got", so the summation order does not depend on the thread count.
inline constexpr Index kReductionBlock = 1024;

inline Index reduction_blocks(Index n) { return (n + kReductionBlock - 1) / kReductionBlock; }

}  // namespace cakeflow

#define CAKEFLOW_PRAGMA(x) _Pragma(#x)

#if CAKEFLOW_OFFLOAD
#define CAKEFLOW_KERNEL_BEGIN CAKEFLOW_PRAGMA(omp declare target)
#define CAKEFLOW_KERNEL_END CAKEFLOW_PRAGMA(omp end declare target)
#else
#define CAKEFLOW_KERNEL_BEGIN
#define CAKEFLOW_KERNEL_END
#endif

namespace cakeflow::device {

// True in an offload build when a device is present and asked for with CAKEFLOW_DEVICE=gpu.
// Opt-in for now: the device path (kernels on the device, arrays resident between rebuilds) has
// not run on a GPU yet (no device was lent to the sessions so far; docs/performance.md). Always
// false in a host build.
inline bool present()
{
#if CAKEFLOW_OFFLOAD
  static const bool on = [] {
    const char* e = std::getenv("CAKEFLOW_DEVICE");
    return omp_get_num_devices() > 0 && e && std::string(e) == "gpu";
  }();
  return on;
#else
  return false;
#endif
}

// Host-side stretches of work on resident data (re-sort, list building, diagnostics) run inside a
// HostScope: kernels called there run on the host threads over the host copies.
inline int& host_scope_depth()
{
  static int depth = 0;
  return depth;
}
struct HostScope {
  HostScope() { ++host_scope_depth(); }
  ~HostScope() { --host_scope_depth(); }
  HostScope(const HostScope&) = delete;
  HostScope& operator=(const HostScope&) = delete;
};

// True when a kernel called now runs on the device.
inline bool active() { return present() && host_scope_depth() == 0; }

template <class T>
inline void enter(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0 && present()) {
    CAKEFLOW_PRAGMA(omp target enter data map(to : p[0:n]))
  }
#else
  (void)p;
  (void)n;
#endif
}

template <class T>
inline void exit(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0 && present()) {
    CAKEFLOW_PRAGMA(omp target exit data map(delete : p[0:n]))
  }
#else
  (void)p;
  (void)n;
#endif
}

template <class T>
inline void to_device(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0 && present()) {
    CAKEFLOW_PRAGMA(omp target update to(p[0:n]))
  }
#else
  (void)p;
  (void)n;
#endif
}

template <class T>
inline void to_host(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0 && present()) {
    CAKEFLOW_PRAGMA(omp target update from(p[0:n]))
  }
#else
  (void)p;
  (void)n;
#endif
}

// The device address of a mapped host array (the host address itself in a host build or under
// host fallback). Kernel views carry these, so a view passed by value into a target region holds
// pointers that are valid where the loop runs.
template <class T>
inline T* device_ptr(T* p)
{
#if CAKEFLOW_OFFLOAD
  T* d = p;
  if (p && active()) {
    CAKEFLOW_PRAGMA(omp target data use_device_ptr(d))
    {
      p = d;
    }
  }
  return p;
#else
  return p;
#endif
}

}  // namespace cakeflow::device

namespace cakeflow {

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
      weight[q] = seen[q] ? (1.0 - kWeight) * weight[q] + (ran[q] ? kWeight : 0.0) : (ran[q] ? 1.0 : 0.0);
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

// The one loop of every kernel (see the top of this file). `body(i)` must only write data that
// index i owns. With a LoopSplit prepared for n blocks, the host threads run its ranges (and time
// the blocks, for a phase >= 0); otherwise schedule(static).
template <class Body>
inline void parallel_for(Index n, SplitUse use, Body body)
{
#if CAKEFLOW_OFFLOAD
  if (device::active()) {
    CAKEFLOW_PRAGMA(omp target teams distribute parallel for)
    for (Index i = 0; i < n; ++i) body(i);
    return;
  }
#endif
  // One thread: no parallel region. libgomp ends every region, even a one-thread team's, with a
  // futex wake (a system call of several microseconds on a VM), which dominates the steps of the
  // one-sphere collision runs of `calibrate` (--threads 1). Same iterations, same order, same bits.
  const int nt = omp_get_max_threads();
  if (nt == 1) {
    for (Index i = 0; i < n; ++i) body(i);
    return;
  }
  LoopSplit* split = use.split;
  if (!split || !split->ready(n) || nt > LoopSplit::kMaxThreads) {
    CAKEFLOW_PRAGMA(omp parallel for schedule(static))
    for (Index i = 0; i < n; ++i) body(i);
    return;
  }
  split->fit(nt);
  const Index* at = split->at;
  const int phase = use.phase < split->phases ? use.phase : -1;
  double* last = phase >= 0 ? split->last.data() + phase * n : nullptr;
  CAKEFLOW_PRAGMA(omp parallel num_threads(nt))
  {
    // A smaller team than asked for (OMP_DYNAMIC, nesting) runs the ranges round robin.
    const int team = omp_get_num_threads();
    for (int r = omp_get_thread_num(); r < nt; r += team) {
      if (!last) {
        for (Index i = at[r]; i < at[r + 1]; ++i) body(i);
        continue;
      }
      double t0 = omp_get_wtime();
      for (Index i = at[r]; i < at[r + 1]; ++i) {
        body(i);
        const double t1 = omp_get_wtime();
        last[i] += t1 - t0;
        t0 = t1;
      }
    }
  }
  if (phase >= 0) split->ran[phase] = true;
}

// The blocks [lo, hi) that the calling host thread runs in a parallel_for with this split (call
// inside the loop body); [0, n) when one thread or the device runs them all, or when the ranges
// are not fixed per thread (no split, a smaller team). Lets a kernel tell the data that another
// thread reads next (kernels/contact.cpp) from the data it keeps; never changes what is computed.
inline void own_blocks(SplitUse use, Index n, Index& lo, Index& hi)
{
  lo = 0;
  hi = n;
#if !CAKEFLOW_OFFLOAD
  const LoopSplit* split = use.split;
  const int team = omp_get_num_threads();
  if (team == 1 || !split || !split->ready(n) || split->threads != team) return;
  const int r = omp_get_thread_num();
  lo = split->at[r];
  hi = split->at[r + 1];
#else
  (void)use;
#endif
}

template <class Body>
inline void parallel_for(Index n, Body body)
{
  parallel_for(n, SplitUse{}, body);
}

}  // namespace cakeflow
