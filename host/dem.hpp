// host/dem.hpp -- the host-side DEM system (host/dem.cpp): owns particles, walls, the contact
// table, the bin grid and the neighbour list, and advances them by velocity Verlet (sec. 2.4, 2.8).
#pragma once

#include <cstdint>
#include <cstddef>
#include <functional>
#include <new>
#include <vector>

#include "cakeflow/kernels.hpp"
#include "particles.hpp"

namespace cakeflow {

// Allocates on `Align`-byte boundaries (the hot records start on a cache line).
template <class T, std::size_t Align>
struct AlignedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Align>;
  };
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Align>&) noexcept
  {
  }
  T* allocate(std::size_t n)
  {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(Align)));
  }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t(Align)); }
  template <class U>
  bool operator==(const AlignedAllocator<U, Align>&) const noexcept
  {
    return true;
  }
  template <class U>
  bool operator!=(const AlignedAllocator<U, Align>&) const noexcept
  {
    return false;
  }
};

struct StepStats {
  double ke_trans = 0.0;
  double ke_rot = 0.0;
};

class DemSystem {
 public:
  DemSystem() = default;
  // In an offload run the arrays are resident on the device from a build on: the destructor
  // releases them (a freed host buffer left mapped would collide with the next allocation). A move
  // takes the buffers and their mappings along; no copies.
  ~DemSystem();
  DemSystem(DemSystem&&) = default;
  DemSystem(const DemSystem&) = delete;
  DemSystem& operator=(const DemSystem&) = delete;
  DemSystem& operator=(DemSystem&&) = delete;

  // Set-up; call finalize() once particles, walls and the table are in place. A run resumed from
  // a checkpoint passes forces_known = true: the stored forces and history are the state after the
  // last force pass, and a new pass would advance the tangential history a second time.
  ParticleSoA particles{16};
  // Multisphere clumps (sec. 2.4.3), whose sub-spheres are particles with body >= 0. With none,
  // a step is exactly the sphere path; with any, step() integrates the bodies (step_bodies).
  BodySoA bodies;
  Box box;
  WallSet walls;
  ContactTable table;
  double dt = 1e-6;
  double gravity[3] = {0.0, 0.0, -9.81};
  double skin = 0.0;  // neighbour skin [m]; 0: 0.25 x the largest diameter
  LubricationParams
      lubrication;  // off unless a liquid case enables it (the skin must cover its range)
  // Particles per contact block (kernels/contact_pass.cpp); 0: the default, n / 8 within
  // [128, 2048] on the host, 64 on a device (a run of the binary: CAKEFLOW_CONTACT_BLOCK, read by
  // setup_dem). Results depend on it only through the order of force sums (round-off), never on
  // the thread count: a host run with 64 is bitwise the device's (tests/test_device.cpp).
  Index contact_block = 0;
  // Margin of the near list that the contact pass scans (kernels::contact_near_list) [m]; 0: a
  // tenth of the skin. It changes only how often that list is remade, never a result.
  double near_margin = 0.0;

  void finalize(bool forces_known = false);

  // One velocity-Verlet step: kick(dt/2), drift(dt), neighbour list if needed, forces, kick(dt/2).
  void step();
  // The coupling's per-particle fluid state (host/coupling.cpp; null pointers: a dry run): the
  // pass that ends a step adds the fluid force (kernels::fluid_force) to the contact force.
  ParticleFluidView fluid_forces;
  // `nsteps` steps, the same as calling step() nsteps times (bitwise), but each step but the last
  // ends in one pass with the next one's opening half-kick and drift
  // (kernels::contact_halo_step), so the particle state is streamed twice per step, not three
  // times. Nothing can observe the particles between those steps; afterwards they are as after
  // step().
  void advance(long nsteps);

  // Diagnostics (host reductions over fixed blocks: deterministic).
  StepStats energies();
  // Per-particle coordination (particle-particle contacts) and max overlap ratio.
  const BinGrid& grid() const { return grid_; }
  // The current half neighbour list (valid after a force pass), on the host: in an offload run it
  // comes down once after each rebuild, when first asked for (DeviceSyncs::list_down). Its n is
  // the particle count it was built for.
  NeighborView neighbors()
  {
    list_to_host();
    return {list_n_, nb_offset_.data(), nb_j_.data()};
  }
  // Copies the live contact history into the particles' slots (before a checkpoint is written).
  void pack_history();
  // Rebuilds the neighbour list now (re-sorting the particles), as after a checkpoint is read:
  // called before a checkpoint is written, so that a run resumed from it builds the same list from
  // the same state at the same step and continues bit for bit like the run that wrote it.
  void rebuild_neighbors();
  // Makes the host copies of the particle arrays current (offload runs keep them on the device
  // through rebuilds); call before reading particles on the host, and before editing them there:
  // particles added on the host after sync_host() (a pour's next batch) are taken up by the next
  // step or force pass, whose rebuild maps every array afresh. No-op otherwise.
  void sync_host();
  // The bin starts of the last re-sort (host copy, as neighbors()).
  const std::vector<Index>& cell_start()
  {
    list_to_host();
    return cell_start_;
  }
  // The host <-> device copies of the DEM's device path (CAKEFLOW_DEM_SYNCS=1 prints them at the
  // end of a run; tests/test_device.cpp): full maps of every array (the first build, or after the
  // host changed the particle count), the sizes a rebuild reads back (the list's entry count and
  // its cross-block count, one integer each), the list brought down for host readers (the guards,
  // output diagnostics), and the particle state brought down by sync_host.
  struct DeviceSyncs {
    long maps = 0;
    long size_reads = 0;
    long list_down = 0;
    long state_down = 0;
  };
  const DeviceSyncs& device_syncs() const { return syncs_; }
  // The number of sync_host calls that copied (an offload run's device path; 0 on the host).
  long host_syncs() const { return syncs_.state_down; }
  // The particle arrays are resident on the device (an offload run with a device, from finalize on).
  bool resident() const { return mapped_; }
  // Makes the device's particle arrays current (the hot records unpacked there) for kernels other
  // than the DEM's that read them on the device (the coupling's); copies nothing to the host.
  void sync_device() { hot_sync(); }
  void contact_stats(std::vector<int>& coordination, std::vector<double>& overlap_ratio);
  // kernels::spin_damping_rate of every particle (host copies, as contact_stats).
  void spin_damping_rate(std::vector<double>& rate);
  bool history_overflowed();

  long steps_done() const { return steps_; }
  double time() const { return time_; }
  // Restart: the clock continues from t after `steps` steps, with this system's dt (which may differ
  // from the dt that produced the checkpoint).
  void set_time(double t, long steps)
  {
    time_ = time_origin_ = t;
    steps_ = steps_origin_ = steps;
  }
  // The clock's origin: time() = time_origin() + (steps_done() - step_origin()) dt. A checkpoint
  // keeps it, so a run resumed with the same dt has the same clock to the bit.
  double time_origin() const { return time_origin_; }
  long step_origin() const { return steps_origin_; }
  void set_clock(double t_origin, long s_origin, long steps)
  {
    time_origin_ = t_origin;
    steps_origin_ = s_origin;
    steps_ = steps;
    time_ = time_origin_ + static_cast<double>(steps_ - steps_origin_) * dt;
  }
  long neighbor_builds() const { return builds_; }
  // The threads' split of the contact blocks and its smoothed block times (performance work).
  const LoopSplit& thread_split() const { return split_; }
  // Forces the neighbour list (and the bin sort) to be rebuilt before the next force pass.
  void invalidate() { need_build_ = true; }
  // Computes forces for the current state (used after set-up and after external edits).
  void compute_forces();

 private:
  // The rebuild, in kernels over the arrays where they are (the device's in an offload run):
  // the history to the slots, the bin sort and the re-order, the half list with its owners,
  // reverse and halo lists, the history back and the per-build state. The host reads back only
  // the two sizes it allocates by.
  void build_neighbors();
  void pack_slots();      // the live history into the particles' slots
  void sort_particles();  // bins, sort_by_key, permute_resident
  Index make_list();      // the half list, its owners and the reverse list; entries
  void make_halo_list(Index entries);
  void reset_list_state(Index entries);
  // Particles added or removed on the host since the list was built (after sync_host): the old
  // list's history goes to the slots of the particles it knew, then every array is mapped again.
  void adopt_new_particles();
  Index read_size(std::vector<Index>& v, Index at);  // v[at], from the device where resident
  void fit_sort_scratch(Index n);
  void list_to_host();  // the list's host copies current (offload runs)
  BinGrid device_grid();
  // Resizes an array that is resident while mapped_, its device copy reallocated uncopied.
  template <class V>
  void resize_resident(V& v, Index n);
  // Device residency (offload builds with a device): enter or leave every array kernels use.
  void map_to_device(bool enter);
  bool displacement_exceeds_skin();
  bool block_maxima_exceed_skin();
  // Contact passes; kick_dt != 0 fuses the closing half-kick into the second one, and
  // open_next also the next step's opening half-kick and drift (then opened_ is set).
  void contact_passes(double kick_dt, bool open_next = false);
  void step_impl(bool open_next);
  // One step with multisphere bodies: the lone spheres' opening kick and drift, the bodies'
  // (kernels::body_open) and their sub-spheres placed, the contact passes (which close the lone
  // spheres' step), the forces summed per body and the bodies' closing kick. No fused opening
  // of the next step: advance(n) is n of these.
  void step_bodies();
  // The bodies' angular velocity from L, their sub-spheres placed (after set-up or edits).
  void place_bodies();
  // After an opening half-kick and drift: whether the skin is used up (else near_disp_ is set).
  bool opened_needs_build();
  kernels::DriftTrack drift_track();
  bool opened_ = false;     // this step's opening half-kick and drift are done (advance)
  bool hot_ahead_ = false;  // the hot records hold x, v, w; the SoA copies are behind
  void hot_sync();          // brings the SoA copies up (hot_unpack) if they are behind

  BinGrid grid_;
  std::vector<int> cell_rank_;  // Morton order of the bins (grid_.rank)
  std::vector<int> cell_of_;
  kernels::PairView pair_view();
  kernels::WallHistoryView wall_history_view();

  std::vector<Index> cell_start_, order_, nb_offset_, nb_j_, nb_count_, rev_offset_, rev_k_;
  std::vector<Index> sort_scratch_, halo_order_;  // sort_by_key's scratch; the halo sort's order
  std::vector<int> halo_key_;                     // per entry: its key in the halo sort
  Index list_n_ = 0;                              // particles the list was built for
  bool list_on_host_ = true;                      // the host copies of the list are current
  DeviceSyncs syncs_;
  // Per neighbour-list entry: tangential history and the interaction flag; the halo list of the
  // cross-block entries by partner, with their records (kernels/contact_pass.cpp).
  std::vector<double> hist_sx_, hist_sy_, hist_sz_;
  std::vector<std::uint8_t> touch_;
  std::vector<std::int32_t> owner_, partner_, halo_pos_, near_, near_i_, near_j_, near_n_,
      near_halo_;
  // Near list (kernels::contact_near_list), made at the positions xr_, yr_, zr_: valid while the
  // largest displacement from there (near_disp_) is below half its margin.
  bool near_valid_ = false;
  double near_disp_ = 0.0;
  std::vector<double> xr_, yr_, zr_, blocks_r_;  // blocks_r_: by contact block
  // The near entries' state (history, flag), live between a near-list make and the next
  // neighbour build: near_live_ (then the entries' own arrays are stale until a writeback).
  std::vector<double> near_sx_, near_sy_, near_sz_;
  std::vector<std::uint8_t> near_touch_;
  bool near_live_ = false;
  void near_writeback();
  std::vector<Index> halo_offset_;
  std::vector<double, AlignedAllocator<double, 64>> halo_rec_;  // one cache line per record
  // The hot records (kernels::kHotRecord per particle), on cache-line boundaries.
  std::vector<double, AlignedAllocator<double, 64>> hot_;
  double pass_stamp_ = 1.0;  // stamp of the current contact pass (halo records)
  Index block_ = 1024;
  // The threads' split of the contact blocks, shared by the passes of a step and balanced by
  // their measured times (LoopSplit).
  LoopSplit split_;
  int uniform_species_ = -1;
  std::vector<double> wall_sx_, wall_sy_, wall_sz_;  // [w * n + i]
  bool have_list_ = false;
  bool mapped_ = false;  // the arrays are resident on the device (map_to_device)
  std::vector<double> x0_, y0_, z0_, blocks_a_, blocks_b_;  // energies, by kReductionBlock
  std::vector<double> blocks_m_;  // displacement maxima since the build, by contact block
  bool need_build_ = true;
  long steps_ = 0, steps_origin_ = 0;
  long builds_ = 0;
  double time_ = 0.0, time_origin_ = 0.0;
};

}  // namespace cakeflow
