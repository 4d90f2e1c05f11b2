// cakeflow/particles.hpp -- structure-of-arrays particle storage (DESIGN section 2).
//
// ParticleSoA owns one contiguous std::vector per field; kernels never see it. They receive a
// ParticleView: a POD of raw pointers, passed by value into (target) regions, so no kernel captures
// `this` and the same view works on the host and on a device.
//
// Contact history (Eq. 2.48): between neighbour-list rebuilds the tangential displacement lives
// beside each neighbour-list entry (DemSystem); across a rebuild it is carried in per-particle slots
// here: `hist_cap` fixed slots holding the partner's persistent id (particles id >= 0, walls
// id = -1 - wall_index) and the displacement vector. Slots move with their particle when the
// particles are re-sorted, and the new list picks them up by id. Buffer hist_cur (0) is the one in
// use; the second buffer is kept for the checkpoint format.
#pragma once

#include <cstdint>
#include <vector>

#include "cakeflow/parallel.hpp"

namespace cakeflow {

using Id = std::int64_t;

// Partner id used for wall contacts in the history slots.
inline constexpr Id wall_partner_id(int wall) { return -1 - static_cast<Id>(wall); }

struct ParticleView {
  Index n = 0;
  const Id* __restrict id = nullptr;
  const int* __restrict species = nullptr;
  const int* __restrict body = nullptr;
  double* __restrict x = nullptr;
  double* __restrict y = nullptr;
  double* __restrict z = nullptr;
  double* __restrict vx = nullptr;
  double* __restrict vy = nullptr;
  double* __restrict vz = nullptr;
  double* __restrict wx = nullptr;
  double* __restrict wy = nullptr;
  double* __restrict wz = nullptr;
  double* __restrict fx = nullptr;
  double* __restrict fy = nullptr;
  double* __restrict fz = nullptr;
  double* __restrict tx = nullptr;
  double* __restrict ty = nullptr;
  double* __restrict tz = nullptr;
  const double* __restrict radius = nullptr;
  const double* __restrict mass = nullptr;
  const double* __restrict inv_mass = nullptr;
  const double* __restrict inv_inertia = nullptr;  // 1 / (2/5 m R^2) for a solid sphere
};

// Per-particle contact-history slots: the state that survives a neighbour-list rebuild. Slot s of
// particle i holds the partner id and the tangential displacement of one contact that i owns.
struct SlotView {
  int cap = 0;
  int* __restrict n = nullptr;
  Id* __restrict id = nullptr;
  double* __restrict sx = nullptr;
  double* __restrict sy = nullptr;
  double* __restrict sz = nullptr;
  int* __restrict overflow = nullptr;  // per particle: 1 when more contacts than slots were needed
};

class ParticleSoA {
 public:
  explicit ParticleSoA(int hist_cap = 16) : hist_cap_(hist_cap) {}

  Index size() const { return static_cast<Index>(id.size()); }
  int hist_cap() const { return hist_cap_; }

  // Appends one sphere at rest; inertia of a solid sphere, 2/5 m R^2.
  void add(Id pid, int sp, double px, double py, double pz, double r, double density);
  void clear();
  void reserve(Index n);

  // Applies a permutation: new index k holds old particle perm[k] (all fields, history included).
  void permute(const std::vector<Index>& perm);

  ParticleView view();
  SlotView slot_view();

  // Calls f(pointer, count) for every array, so device residency is managed in one place:
  // device_enter() after (re)allocation, device_exit() before it, to_host()/to_device() around
  // host-side work (output, sorting). All are no-ops in a host build.
  template <class F>
  void for_each_array(F&& f)
  {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius,
                    &mass, &inv_mass, &inv_inertia})
      f(v->data(), static_cast<Index>(v->size()));
    f(id.data(), static_cast<Index>(id.size()));
    for (auto* v : {&species, &body, &hist_overflow, &hist_n[0], &hist_n[1]})
      f(v->data(), static_cast<Index>(v->size()));
    for (int b = 0; b < 2; ++b) {
      f(hist_id[b].data(), static_cast<Index>(hist_id[b].size()));
      for (auto* v : {&hist_sx[b], &hist_sy[b], &hist_sz[b]})
        f(v->data(), static_cast<Index>(v->size()));
    }
  }
  void device_enter()
  {
    for_each_array([](auto* p, Index n) { device::enter(p, n); });
  }
  void device_exit()
  {
    for_each_array([](auto* p, Index n) { device::exit(p, n); });
  }
  void to_host()
  {
    for_each_array([](auto* p, Index n) { device::to_host(p, n); });
  }
  void to_device()
  {
    for_each_array([](auto* p, Index n) { device::to_device(p, n); });
  }

  // Per-particle fields (public: the host owns them, kernels get views).
  std::vector<Id> id;
  std::vector<int> species, body;
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> radius, mass, inv_mass, inv_inertia;

  // History slots, size n * hist_cap (two buffers) and per-particle counts.
  std::vector<int> hist_n[2];
  std::vector<Id> hist_id[2];
  std::vector<double> hist_sx[2], hist_sy[2], hist_sz[2];
  std::vector<int> hist_overflow;
  int hist_cur = 0;

 private:
  int hist_cap_;
};

}  // namespace cakeflow
