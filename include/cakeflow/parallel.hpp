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
#include "cakeflow/loop_split.hpp"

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

// CAKEFLOW_SIMD_CLONES before a function that holds a SIMD loop: on x86-64 host builds GCC also
// emits AVX2 and AVX-512 versions of it, chosen at load time by the CPU (wider SIMD lanes; the
// files that use it are compiled without contraction, so every version rounds alike). Empty
// elsewhere.
#if !CAKEFLOW_OFFLOAD && defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CAKEFLOW_SIMD_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CAKEFLOW_SIMD_CLONES
#endif

// Streaming (non-temporal) stores of whole cache lines (x86 SSE2 host builds): a line that another
// thread reads next is written without an ownership fetch (kernels/contact_pass.cpp's halo
// records). CAKEFLOW_STREAM_STORES says whether stream_line stores non-temporally; the values
// stored are the same either way.
#if !CAKEFLOW_OFFLOAD && defined(__SSE2__)
#include <emmintrin.h>
#define CAKEFLOW_STREAM_STORES 1
#else
#define CAKEFLOW_STREAM_STORES 0
#endif

namespace cakeflow {

CAKEFLOW_KERNEL_BEGIN
// Stores v0 .. v7 to the 64-byte aligned line r (streamed where CAKEFLOW_STREAM_STORES).
inline void stream_line(double* r, double v0, double v1, double v2, double v3, double v4, double v5,
                        double v6, double v7)
{
#if CAKEFLOW_STREAM_STORES
  _mm_stream_pd(r, _mm_set_pd(v1, v0));
  _mm_stream_pd(r + 2, _mm_set_pd(v3, v2));
  _mm_stream_pd(r + 4, _mm_set_pd(v5, v4));
  _mm_stream_pd(r + 6, _mm_set_pd(v7, v6));
#else
  r[0] = v0;
  r[1] = v1;
  r[2] = v2;
  r[3] = v3;
  r[4] = v4;
  r[5] = v5;
  r[6] = v6;
  r[7] = v7;
#endif
}
// Makes the streamed stores of this thread visible before what follows (a no-op without them).
inline void stream_fence()
{
#if CAKEFLOW_STREAM_STORES
  _mm_sfence();
#endif
}
CAKEFLOW_KERNEL_END

}  // namespace cakeflow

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
    CAKEFLOW_PRAGMA(omp target enter data map(to : p [0:n]))
  }
#else
  (void)p;
  (void)n;
#endif
}

// Device storage for a host array without copying it (its contents are written there first).
template <class T>
inline void alloc(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0 && present()) {
    CAKEFLOW_PRAGMA(omp target enter data map(alloc : p [0:n]))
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
    CAKEFLOW_PRAGMA(omp target exit data map(delete : p [0:n]))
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
    CAKEFLOW_PRAGMA(omp target update to(p [0:n]))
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
    CAKEFLOW_PRAGMA(omp target update from(p [0:n]))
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
    CAKEFLOW_PRAGMA(omp target data use_device_ptr(d)) { p = d; }
  }
  return p;
#else
  return p;
#endif
}

}  // namespace cakeflow::device

namespace cakeflow {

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
// thread reads next (kernels/contact_pass.cpp) from the data it keeps; never changes what is computed.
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
