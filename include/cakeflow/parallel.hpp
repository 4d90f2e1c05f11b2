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

#include <omp.h>

#include "cakeflow/config.hpp"

namespace cakeflow {

using Index = std::int64_t;

// Block size for deterministic reductions: partial sums are formed over fixed index blocks, never
// over "whatever a thread got", so the summation order does not depend on the thread count.
inline constexpr Index kReductionBlock = 1024;

inline Index reduction_blocks(Index n) { return (n + kReductionBlock - 1) / kReductionBlock; }

// Block size of per-block maxima (the displacement checks of the integration passes): a maximum is
// exact in any order, so these blocks only set the grain of the loop, fine enough that a run of a
// few thousand particles still spreads evenly over the threads.
inline constexpr Index kMaxBlock = 256;

inline Index max_blocks(Index n) { return (n + kMaxBlock - 1) / kMaxBlock; }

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

// The one loop of every kernel (see the top of this file). `body(i)` must only write data that
// index i owns.
template <class Body>
inline void parallel_for(Index n, Body body)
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
  if (omp_get_max_threads() == 1) {
    for (Index i = 0; i < n; ++i) body(i);
    return;
  }
  CAKEFLOW_PRAGMA(omp parallel for schedule(static))
  for (Index i = 0; i < n; ++i) body(i);
}

}  // namespace cakeflow
