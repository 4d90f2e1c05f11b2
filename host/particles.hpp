// host/particles.hpp -- ParticleSoA: the host's structure-of-arrays particle storage (DESIGN
// section 2), implemented in host/particles.cpp.
//
// ParticleSoA owns one contiguous std::vector per field; kernels never see it. They receive a
// ParticleView (cakeflow/particles.hpp): a POD of raw pointers, passed by value into (target)
// regions, so no kernel captures `this` and the same view works on the host and on a device.
//
// Contact history (Eq. 2.48): between neighbour-list rebuilds the tangential displacement lives
// beside each neighbour-list entry (DemSystem); across a rebuild it is carried in per-particle slots
// here: `hist_cap` fixed slots holding the partner's persistent id (particles id >= 0, walls
// id = -1 - wall_index) and the displacement vector. Slots move with their particle when the
// particles are re-sorted, and the new list picks them up by id. Buffer hist_cur (0) is the one in
// use; the second buffer is kept for the checkpoint format.
#pragma once

#include <array>
#include <vector>

#include "cakeflow/parallel.hpp"
#include "cakeflow/particles.hpp"

namespace cakeflow {

class ParticleSoA {
 public:
  explicit ParticleSoA(int hist_cap = 16) : hist_cap_(hist_cap) {}

  Index size() const { return static_cast<Index>(id.size()); }
  int hist_cap() const { return hist_cap_; }

  // Appends one sphere at rest; inertia of a solid sphere, 2/5 m R^2.
  void add(Id pid, int sp, double px, double py, double pz, double r, double density);
  void clear();
  void reserve(Index n);

  // Applies a permutation: new index k holds old particle order[k] (all fields, the current
  // history buffer included), on the arrays where they are (the device's copies while resident,
  // else the host's); `order` (size() entries) is an address there. kernels::permute_in_place.
  void permute_resident(const Index* order);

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
  // device_exit releases what device_enter mapped, by the addresses it mapped: a host edit that
  // reallocated an array (particles added after sync_host) leaves no stale mapping behind.
  void device_enter();
  void device_exit();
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
  // body: the rigid body of a sub-sphere (BodySoA index), -1 for a lone sphere.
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
  struct Mapped {
    unsigned char* at;
    Index bytes;
  };
  std::vector<Mapped> mapped_;  // what device_enter mapped (empty: nothing resident)
  // permute_resident's scratch, resident alongside while mapped_ is not empty.
  std::vector<double> scratch_d_;
  std::vector<Id> scratch_id_;
  std::vector<int> scratch_i_;
  template <class T>
  void fit_scratch(std::vector<T>& v, Index n);
};

// Multisphere rigid bodies (sec. 2.4.3): one entry per clump, never re-sorted (its index is the
// `body` of its sub-spheres in ParticleSoA). The members are the clump's sub-spheres in the fixed
// order of its species' shape; member holds their current particle indices, renewed after every
// re-sort of the particles (renumber). Kernels see a BodyView.
class BodySoA {
 public:
  Index size() const { return static_cast<Index>(x.size()); }
  // Appends a body at centre of mass (px, py, pz) with orientation q (unit, body -> space), at
  // rest, of mass m and principal moments i; its sub-spheres are added to `p` as particles with
  // ids next_id, next_id + 1, ..., at the body-frame offsets `offsets` (x, y, z, r each). A
  // sub-sphere's mass is the body's (the contact law's effective mass, Eq. 2.44) and its inverse
  // mass and inertia are 0 (the body moves it).
  void add(ParticleSoA& p, Id& next_id, int species, const double pos[3], const double q[4],
           double m, const double i[3], const std::vector<std::array<double, 4>>& offsets);
  // After a permutation of the particles (new index k holds old particle perm[k]).
  void renumber(const std::vector<Index>& perm);
  void clear();
  BodyView view();

  std::vector<double> x, y, z, vx, vy, vz, q0, q1, q2, q3, lx, ly, lz, wx, wy, wz;
  std::vector<double> fx, fy, fz, tx, ty, tz, inv_mass, i1, i2, i3;
  std::vector<int> species;
  std::vector<Index> member_offset{0}, member;
  std::vector<double> bx, by, bz;
};

}  // namespace cakeflow
