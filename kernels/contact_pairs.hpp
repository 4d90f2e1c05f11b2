// kernels/contact_pairs.hpp -- the pair geometry that the contact pass (kernels/contact_pass.cpp)
// and the near list (kernels/contact_list.cpp) share: the box's minimum image in registers (Wrap),
// the particle state a pair reads from the hot records (State) and the separation of a pair.
// Kernel-private; each including file gets its own copy (internal linkage), so the hot helpers are
// inlined where they are used.
#pragma once

#include <cstdint>

#include "cakeflow/kernels.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

// Entries per distance-check segment: long enough for SIMD lanes, short enough to stay in L1. A
// device thread keeps a much shorter one on its stack.
#if CAKEFLOW_OFFLOAD
constexpr int kSegment = 8;
#else
constexpr int kSegment = 256;
#endif

// Minimum image along the three axes with the box constants in registers (geometry.hpp's rule:
// one conditional shift, odd in d, so a pair's difference is exactly minus its reverse). A wall
// axis gets an infinite half-length, so the same selects leave d unchanged there.
struct Wrap {
  double len[3], half[3];
  explicit Wrap(const Box& box)
  {
    for (int a = 0; a < 3; ++a) {
      len[a] = box.len[a];
      half[a] = box.periodic[a] ? 0.5 * box.len[a] : __builtin_inf();
    }
  }
  double operator()(double d, int a) const
  {
    return d > half[a] ? d - len[a] : (d < -half[a] ? d + len[a] : d);
  }
};

// The particle state a pair reads, as plain pointers in registers (copied from the views once
// per loop, so the stores of a loop body cannot make the compiler reload them).
struct State {
  const double* hot;
  const std::int32_t *owner, *partner;
  Wrap wrap;
  State(const ParticleView&, const PairView& pv, const Wrap& w)
      : hot(pv.hot), owner(pv.owner), partner(pv.partner), wrap(w)
  {
  }
  // Field f of particle i's hot record.
  double at(int i, int f) const { return hot[kHotRecord * static_cast<Index>(i) + f]; }
};

// Minimum-image separation d = x_i - x_j of a pair and the radii.
struct Separation {
  double dx, dy, dz, ri, rj;
};
__attribute__((always_inline)) inline Separation separation(const State& st, int i, int j)
{
  return {st.wrap(st.at(i, kHotX) - st.at(j, kHotX), 0),
          st.wrap(st.at(i, kHotY) - st.at(j, kHotY), 1),
          st.wrap(st.at(i, kHotZ) - st.at(j, kHotZ), 2), st.at(i, kHotR), st.at(j, kHotR)};
}

}  // namespace
CAKEFLOW_KERNEL_END

}  // namespace cakeflow::kernels
