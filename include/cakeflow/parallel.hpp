// cakeflow/parallel.hpp -- the single macro layer between kernels and the parallel back end.
//
// Every kernel loop is written once:
//
//     CAKEFLOW_PARALLEL_FOR
//     for (Index i = 0; i < n; ++i) { ... }
//
// Host build:    `#pragma omp parallel for schedule(static)` (OpenMP threads).
// Offload build: `#pragma omp target teams distribute parallel for` (CAKEFLOW_OFFLOAD, GCC nvptx).
//                Arrays must already be resident on the device (see cakeflow::device below): the
//                loop bodies take raw pointers, which OpenMP 5 maps as zero-length array sections
//                attached to the storage entered with `target enter data`.
//
// Functions called from kernels are wrapped in CAKEFLOW_KERNEL_BEGIN / CAKEFLOW_KERNEL_END so that
// they are compiled for the device as well (`omp declare target`).
//
// Rules (DESIGN section 3): no omp atomic, no critical sections, no locks in kernels. Reductions go
// through fixed-size blocks (CAKEFLOW_BLOCK) whose partial results are combined on the host in a
// fixed order, so results are bitwise identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>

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
#define CAKEFLOW_PARALLEL_FOR CAKEFLOW_PRAGMA(omp target teams distribute parallel for)
#define CAKEFLOW_KERNEL_BEGIN CAKEFLOW_PRAGMA(omp declare target)
#define CAKEFLOW_KERNEL_END CAKEFLOW_PRAGMA(omp end declare target)
#else
#define CAKEFLOW_PARALLEL_FOR CAKEFLOW_PRAGMA(omp parallel for schedule(static))
#define CAKEFLOW_KERNEL_BEGIN
#define CAKEFLOW_KERNEL_END
#endif

// Colour-by-colour scatter loops (atomic-free binning, DESIGN sec. 3): the colours run one after
// another, the bins of one colour in parallel. On the host one thread team lives across all
// colours (a barrier between colours, no fork per colour); offloaded, each colour is one kernel.
//
//     CAKEFLOW_COLOUR_REGION
//     {
//       for (int c = 0; c < n_colours; ++c) {
//         CAKEFLOW_COLOUR_FOR
//         for (Index k = start[c]; k < start[c + 1]; ++k) { ... }
//       }
//     }
#if CAKEFLOW_OFFLOAD
#define CAKEFLOW_COLOUR_REGION
#define CAKEFLOW_COLOUR_FOR CAKEFLOW_PRAGMA(omp target teams distribute parallel for)
#else
#define CAKEFLOW_COLOUR_REGION CAKEFLOW_PRAGMA(omp parallel)
#define CAKEFLOW_COLOUR_FOR CAKEFLOW_PRAGMA(omp for schedule(static))
#endif

// A serial loop that still runs where the data lives (device in offload builds, host otherwise).
#if CAKEFLOW_OFFLOAD
#define CAKEFLOW_SERIAL_ON_DEVICE CAKEFLOW_PRAGMA(omp target)
#else
#define CAKEFLOW_SERIAL_ON_DEVICE
#endif

namespace cakeflow::device {

// Persistent device residency for one array. In a host build these are no-ops.
template <class T>
inline void enter(T* p, Index n)
{
#if CAKEFLOW_OFFLOAD
  if (n > 0) {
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
  if (n > 0) {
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
  if (n > 0) {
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
  if (n > 0) {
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
  if (p) {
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
