// host/dem.cpp -- DEM time loop on the host: velocity Verlet around the contact kernel, with a
// skin-triggered rebuild of the bin sort and neighbour list (sec. 2.8, "cell-based algorithm").
#include "dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace cakeflow {

void DemSystem::finalize(bool forces_known)
{
  double dmax = 0.0;
  for (double r : particles.radius) dmax = std::max(dmax, 2.0 * r);
  if (skin <= 0.0) skin = 0.25 * dmax;
  // Bins at least one interaction range (d_max + skin) wide; along periodic axes a multiple of 4
  // bins or at most 3 (the rule of the colour classes that an earlier scatter used; kept, so the
  // bins, and with them the particle order and every result, stay as they were).
  const double range = dmax + skin;
  for (int d = 0; d < 3; ++d) {
    int nb = std::max(1, static_cast<int>(std::floor(box.len[d] / std::max(range, 1e-300))));
    nb = std::min(nb, 1 << 10);
    if (box.periodic[d] && nb >= 4) nb -= nb % 4;
    grid_.n[d] = nb;
  }
  // A sparse system in a large box would get more bins than particles: coarsen (bins only need to
  // be at least one range wide) until there are at most max(2^20, 4 n) of them.
  const Index max_cells = std::max<Index>(Index(1) << 20, 4 * particles.size());
  while (grid_.ncell() > max_cells) {
    int widest = 0;
    for (int d = 1; d < 3; ++d)
      if (grid_.n[d] > grid_.n[widest]) widest = d;
    int nb = std::max(1, grid_.n[widest] / 2);
    if (box.periodic[widest] && nb >= 4) nb -= nb % 4;
    grid_.n[widest] = nb;
  }
  for (int d = 0; d < 3; ++d) {
    grid_.lo[d] = box.lo[d];
    grid_.h[d] = box.len[d] / grid_.n[d];
    grid_.inv_h[d] = 1.0 / grid_.h[d];
    grid_.periodic[d] = box.periodic[d];
  }
  // Morton order of the bins: interleave the bits of (i, j, k) and rank the codes.
  const Index nc = grid_.ncell();
  std::vector<std::pair<std::uint64_t, int>> codes(static_cast<std::size_t>(nc));
  for (int k = 0; k < grid_.n[2]; ++k)
    for (int j = 0; j < grid_.n[1]; ++j)
      for (int i = 0; i < grid_.n[0]; ++i) {
        std::uint64_t code = 0;
        for (int b = 0; b < 21; ++b)
          code |= ((std::uint64_t(i) >> b & 1) << (3 * b)) |
                  ((std::uint64_t(j) >> b & 1) << (3 * b + 1)) |
                  ((std::uint64_t(k) >> b & 1) << (3 * b + 2));
        const int row = (k * grid_.n[1] + j) * grid_.n[0] + i;
        codes[row] = {code, row};
      }
  std::sort(codes.begin(), codes.end());
  cell_rank_.assign(static_cast<std::size_t>(nc), 0);
  for (Index r = 0; r < nc; ++r) cell_rank_[codes[r].second] = static_cast<int>(r);
  grid_.rank = cell_rank_.data();

  need_build_ = true;
  if (forces_known) build_neighbors();
  else compute_forces();
}

kernels::PairView DemSystem::pair_view()
{
  using device::device_ptr;
  kernels::PairView v;
  v.n = list_n_;
  v.offset = device_ptr(nb_offset_.data());
  v.j = device_ptr(nb_j_.data());
  v.rev_offset = device_ptr(rev_offset_.data());
  v.rev_k = device_ptr(rev_k_.data());
  v.block = block_;
  v.uniform_species = uniform_species_;
  v.owner = device_ptr(owner_.data());
  v.partner = device_ptr(partner_.data());
  v.touch = device_ptr(touch_.data());
  v.sx = device_ptr(hist_sx_.data());
  v.sy = device_ptr(hist_sy_.data());
  v.sz = device_ptr(hist_sz_.data());
  v.near = device_ptr(near_.data());
  v.near_i = device_ptr(near_i_.data());
  v.near_j = device_ptr(near_j_.data());
  v.nsx = device_ptr(near_sx_.data());
  v.nsy = device_ptr(near_sy_.data());
  v.nsz = device_ptr(near_sz_.data());
  v.ntouch = device_ptr(near_touch_.data());
  v.nhalo = device_ptr(near_halo_.data());
  v.near_n = device_ptr(near_n_.data());
  v.halo_pos = device_ptr(halo_pos_.data());
  v.halo_offset = device_ptr(halo_offset_.data());
  v.halo_rec = device_ptr(halo_rec_.data());
  v.hot = device_ptr(hot_.data());
  v.stamp = pass_stamp_;
  return v;
}

kernels::WallHistoryView DemSystem::wall_history_view()
{
  using device::device_ptr;
  return {device_ptr(wall_sx_.data()), device_ptr(wall_sy_.data()), device_ptr(wall_sz_.data()),
          list_n_};
}

void DemSystem::near_writeback()
{
  if (near_live_ && have_list_)
    kernels::contact_near_writeback(particles.view(), pair_view(), {&split_});
}

void DemSystem::hot_sync()
{
  if (!hot_ahead_) return;
  ParticleView v = particles.view();
  v.n = std::min<Index>(v.n, static_cast<Index>(hot_.size()) / kernels::kHotRecord);
  kernels::hot_unpack(v, device::device_ptr(hot_.data()));
  hot_ahead_ = false;
}

void DemSystem::pack_slots()
{
  hot_sync();
  near_writeback();
  if (have_list_)
    kernels::history_pack(particles.view(), pair_view(), wall_history_view(), walls.n,
                          particles.slot_view());
}

void DemSystem::pack_history()
{
  adopt_new_particles();
  pack_slots();
  sync_host();
}

void DemSystem::rebuild_neighbors()
{
  hot_sync();  // the re-sort moves the SoA arrays
  build_neighbors();
}

DemSystem::~DemSystem()
{
  // CAKEFLOW_DEM_SYNCS=1: the copies of the device path on stderr (tests/test_device.cpp).
  const char* e = std::getenv("CAKEFLOW_DEM_SYNCS");
  if (!nb_offset_.empty() && device::present() && e && e[0] == '1')  // not a moved-from system
    std::fprintf(stderr,
                 "cakeflow: dem syncs: builds %ld, maps %ld, size reads %ld, list down %ld, state "
                 "down %ld\n",
                 builds_, syncs_.maps, syncs_.size_reads, syncs_.list_down, syncs_.state_down);
  map_to_device(false);
}

void DemSystem::map_to_device(bool enter)
{
  if (!device::present() || mapped_ == enter) return;
  mapped_ = enter;
  if (enter) ++syncs_.maps;
  auto op = [enter](auto& v) {
    if (enter) device::enter(v.data(), static_cast<Index>(v.size()));
    else device::exit(v.data(), static_cast<Index>(v.size()));
  };
  if (enter) particles.device_enter();
  else particles.device_exit();
  op(nb_offset_), op(nb_j_), op(rev_offset_), op(rev_k_), op(touch_);
  op(hist_sx_), op(hist_sy_), op(hist_sz_), op(owner_), op(partner_), op(near_), op(near_i_),
      op(near_j_), op(near_n_), op(halo_pos_), op(halo_offset_), op(halo_rec_);
  op(near_sx_), op(near_sy_), op(near_sz_), op(near_touch_), op(near_halo_);
  op(wall_sx_), op(wall_sy_), op(wall_sz_), op(x0_), op(y0_), op(z0_), op(blocks_a_), op(blocks_b_);
  op(xr_), op(yr_), op(zr_), op(blocks_m_), op(blocks_r_), op(hot_);
  op(cell_rank_), op(cell_of_), op(order_), op(cell_start_), op(nb_count_), op(sort_scratch_),
      op(halo_key_), op(halo_order_);
  if (enter) list_on_host_ = true;  // mapped from the host copies
}

template <class V>
void DemSystem::resize_resident(V& v, Index n)
{
  if (static_cast<Index>(v.size()) == n) return;
  if (mapped_) device::exit(v.data(), static_cast<Index>(v.size()));
  v.resize(static_cast<std::size_t>(n));
  if (mapped_) device::alloc(v.data(), n);
}

Index DemSystem::read_size(std::vector<Index>& v, Index at)
{
  if (mapped_) {
    device::to_host(v.data() + at, 1);
    ++syncs_.size_reads;
  }
  return v[static_cast<std::size_t>(at)];
}

void DemSystem::fit_sort_scratch(Index n)
{
  const Index need = kernels::sort_by_key_scratch(n);
  if (static_cast<Index>(sort_scratch_.size()) < need) resize_resident(sort_scratch_, need);
}

void DemSystem::list_to_host()
{
  if (list_on_host_ || !mapped_) return;
  for (auto* a : {&nb_offset_, &nb_j_, &rev_offset_, &rev_k_, &cell_start_})
    device::to_host(a->data(), static_cast<Index>(a->size()));
  ++syncs_.list_down;
  list_on_host_ = true;
}

BinGrid DemSystem::device_grid()
{
  BinGrid g = grid_;
  g.rank = device::device_ptr(cell_rank_.data());
  return g;
}

void DemSystem::adopt_new_particles()
{
  if (!have_list_ || particles.size() == list_n_) return;
  list_to_host();  // the state came down with the sync_host before the edit; the list now
  {
    device::HostScope on_host;
    ParticleView v = particles.view();
    v.n = list_n_;
    const kernels::PairView pv = pair_view();
    if (!mapped_ && near_live_) kernels::contact_near_writeback(v, pv);  // sync_host did it there
    kernels::history_pack(v, pv, wall_history_view(), walls.n, particles.slot_view());
  }
  near_live_ = false;
  have_list_ = false;  // the slots hold the history; x0_ no longer fits: the next pass rebuilds
  if (!mapped_) return;
  map_to_device(false);
  map_to_device(true);  // the particles' host arrays may have moved
}

void DemSystem::sync_host()
{
  hot_sync();
  if (!device::present()) return;
  near_writeback();
  ++syncs_.state_down;
  particles.to_host();
  for (auto* v : {&hist_sx_, &hist_sy_, &hist_sz_, &wall_sx_, &wall_sy_, &wall_sz_})
    device::to_host(v->data(), static_cast<Index>(v->size()));
  device::to_host(touch_.data(), static_cast<Index>(touch_.size()));
}

void DemSystem::build_neighbors()
{
  adopt_new_particles();
  // The live history goes into the particles' slots, which move with them through the re-sort.
  pack_slots();
  // Inside a HostScope (a test that calls host kernels around a DemSystem) the rebuild works on
  // the host copies, and every array goes up after it; otherwise on the arrays where they are,
  // mapped at the first build.
  const bool host_copies = device::present() && !device::active();
  map_to_device(!host_copies);
  list_n_ = particles.size();
  sort_particles();
  const Index entries = make_list();
  make_halo_list(entries);
  reset_list_state(entries);
  need_build_ = false;
  ++builds_;
  list_on_host_ = !mapped_;
  map_to_device(true);
}

void DemSystem::sort_particles()
{
  using device::device_ptr;
  const Index n = particles.size(), nc = grid_.ncell();
  // Counting sort into bins (deterministic), then every array re-ordered for locality.
  resize_resident(cell_of_, n);
  resize_resident(order_, std::max<Index>(1, n));
  resize_resident(cell_start_, nc + 1);
  fit_sort_scratch(n);
  kernels::bin_particles(particles.view(), device_grid(), device_ptr(cell_of_.data()));
  kernels::sort_by_key(device_ptr(cell_of_.data()), n, nc, device_ptr(cell_start_.data()),
                       device_ptr(order_.data()), device_ptr(sort_scratch_.data()));
  particles.permute_resident(device_ptr(order_.data()));
  bodies.renumber(order_);  // host runs only (DemSystem refuses bodies with a device in use)
}

Index DemSystem::make_list()
{
  using device::device_ptr;
  const Index n = particles.size();
  const ParticleView v = particles.view();
  const BinGrid g = device_grid();
  resize_resident(nb_count_, std::max<Index>(1, n));
  resize_resident(nb_offset_, n + 1);
  Index* const offset = device_ptr(nb_offset_.data());
  Index* const scratch = device_ptr(sort_scratch_.data());
  kernels::neighbor_count(v, box, g, device_ptr(cell_start_.data()), skin,
                          device_ptr(nb_count_.data()));
  kernels::exclusive_scan(device_ptr(nb_count_.data()), n, offset, scratch);
  const Index entries = read_size(nb_offset_, n);
  if (entries > INT32_MAX || n > INT32_MAX)
    throw std::runtime_error("neighbour list too large for 32-bit contact indices");
  const Index ne = std::max<Index>(1, entries);
  resize_resident(nb_j_, ne);
  kernels::neighbor_fill(v, box, g, device_ptr(cell_start_.data()), skin, offset,
                         device_ptr(nb_j_.data()));
  resize_resident(owner_, ne);
  resize_resident(partner_, ne);
  kernels::list_owners(n, offset, device_ptr(nb_j_.data()), device_ptr(owner_.data()),
                       device_ptr(partner_.data()));
  // Reverse list: the entries in which each particle is the partner, in entry order (the stable
  // sort of the entries by partner: deterministic).
  fit_sort_scratch(entries);
  resize_resident(rev_offset_, n + 1);
  resize_resident(rev_k_, ne);
  kernels::sort_by_key(device_ptr(partner_.data()), entries, n, device_ptr(rev_offset_.data()),
                       device_ptr(rev_k_.data()), device_ptr(sort_scratch_.data()));
  return entries;
}

void DemSystem::make_halo_list(Index entries)
{
  using device::device_ptr;
  const Index n = particles.size(), ne = std::max<Index>(1, entries);
  // Every particle's species (the host copy is a permutation of the device's: the same answer).
  uniform_species_ = n > 0 ? particles.species[0] : -1;
  for (Index i = 1; i < n && uniform_species_ >= 0; ++i)
    if (particles.species[i] != uniform_species_) uniform_species_ = -1;
  // Blocks of up to 2048 particles, at least 8 of them (the grain of the threads' split,
  // LoopSplit) down to 128 particles: a function of n only, never of the thread count.
  block_ = contact_block > 0 ? contact_block
                             : (device::present() ? 64 : std::clamp<Index>(n / 8, 128, 2048));
  // The halo list: the entries whose partner lies in another block than the owner, grouped by
  // partner in entry order (the stable sort of the entries by that key, the others last).
  resize_resident(halo_key_, ne);
  resize_resident(halo_order_, ne);
  resize_resident(halo_offset_, n + 2);
  resize_resident(halo_pos_, ne);
  const Index* offset = device_ptr(nb_offset_.data());
  kernels::halo_keys(n, offset, device_ptr(nb_j_.data()), block_, device_ptr(halo_key_.data()));
  kernels::sort_by_key(device_ptr(halo_key_.data()), entries, n + 1,
                       device_ptr(halo_offset_.data()), device_ptr(halo_order_.data()),
                       device_ptr(sort_scratch_.data()));
  kernels::halo_slots(n, entries, device_ptr(halo_offset_.data()), device_ptr(halo_order_.data()),
                      device_ptr(halo_pos_.data()));
  const Index cross = read_size(halo_offset_, n);
  resize_resident(halo_rec_, std::max<Index>(1, cross) * kernels::kHaloRecord);
  kernels::fill_values(device_ptr(halo_rec_.data()), static_cast<Index>(halo_rec_.size()), 0.0);
  pass_stamp_ = 1.0;  // every record starts stale (stamp 0)
}

void DemSystem::reset_list_state(Index entries)
{
  using device::device_ptr;
  const Index n = particles.size(), ne = std::max<Index>(1, entries);
  const Index nblocks = (n + block_ - 1) / block_;
  // Written before they are read: the history and flags by history_unpack, the near arrays by
  // contact_near_list.
  for (auto* a : {&hist_sx_, &hist_sy_, &hist_sz_, &near_sx_, &near_sy_, &near_sz_})
    resize_resident(*a, ne);
  for (auto* a : {&touch_, &near_touch_}) resize_resident(*a, ne);
  for (auto* a : {&near_, &near_i_, &near_j_, &near_halo_}) resize_resident(*a, ne);
  resize_resident(near_n_, std::max<Index>(1, nblocks));
  for (auto* a : {&wall_sx_, &wall_sy_, &wall_sz_}) resize_resident(*a, n * kMaxWalls);
  near_live_ = false;  // the entries hold the history now (history_unpack below)
  near_valid_ = false;
  near_disp_ = 0.0;
  // The new list picks its history up from the slots by partner id.
  const ParticleView v = particles.view();
  kernels::history_unpack(v, pair_view(), wall_history_view(), walls.n, particles.slot_view());
  have_list_ = true;
  // The positions of the build, from which the skin and the near list measure displacements.
  for (auto* a : {&x0_, &y0_, &z0_, &xr_, &yr_, &zr_}) resize_resident(*a, n);
  const double* from[3] = {v.x, v.y, v.z};
  std::vector<double>* const at_build[3] = {&x0_, &y0_, &z0_};
  std::vector<double>* const at_near[3] = {&xr_, &yr_, &zr_};
  for (int d = 0; d < 3; ++d) {
    kernels::copy_values(from[d], n, device_ptr(at_build[d]->data()));
    kernels::copy_values(from[d], n, device_ptr(at_near[d]->data()));
  }
  resize_resident(blocks_a_, reduction_blocks(n));
  resize_resident(blocks_b_, reduction_blocks(n));
  resize_resident(blocks_m_, std::max<Index>(1, nblocks));
  resize_resident(blocks_r_, std::max<Index>(1, nblocks));
  for (auto* a : {&blocks_a_, &blocks_b_, &blocks_m_, &blocks_r_})
    kernels::fill_values(device_ptr(a->data()), static_cast<Index>(a->size()), 0.0);
  resize_resident(hot_, std::max<Index>(1, n) * kernels::kHotRecord);
  // One split of the blocks for the passes of a step; timed: the contact pass (phase 0) and the
  // fused end-and-open pass (phase 1).
  split_.prepare(nblocks, 2);
  kernels::hot_pack(v, device_ptr(hot_.data()));
}

bool DemSystem::displacement_exceeds_skin()
{
  const Index n = particles.size();
  if (n == 0) return false;
  if (static_cast<Index>(x0_.size()) != n) return true;  // particles added or removed
  kernels::max_displacement2_blocks(particles.view(), box, block_, device::device_ptr(x0_.data()),
                                    device::device_ptr(y0_.data()), device::device_ptr(z0_.data()),
                                    device::device_ptr(blocks_m_.data()), {&split_});
  return block_maxima_exceed_skin();
}

bool DemSystem::block_maxima_exceed_skin()
{
  device::to_host(blocks_m_.data(), static_cast<Index>(blocks_m_.size()));
  double m = 0.0;
  for (double b : blocks_m_) m = std::max(m, b);
  return 4.0 * m > skin * skin;  // moved more than skin / 2
}

kernels::DriftTrack DemSystem::drift_track()
{
  using device::device_ptr;
  return {device_ptr(x0_.data()),  device_ptr(y0_.data()),
          device_ptr(z0_.data()),  device_ptr(blocks_m_.data()),
          device_ptr(xr_.data()),  device_ptr(yr_.data()),
          device_ptr(zr_.data()),  device_ptr(blocks_r_.data()),
          device_ptr(hot_.data()), block_};
}

void DemSystem::contact_passes(double kick_dt, bool open_next)
{
  const ParticleView v = particles.view();
  kernels::PairView pv = pair_view();
  // The near list holds every pair that can interact while no particle has moved half the
  // margin from where it was when the list was made (near_disp_, from kick_drift_blocks, measures that).
  const double margin = near_margin > 0.0 ? near_margin : 0.1 * skin;
  if (!near_valid_ || near_disp_ >= 0.5 * margin) {
    kernels::contact_near_list(v, pv, box, lubrication, margin, near_live_,
                               device::device_ptr(xr_.data()), device::device_ptr(yr_.data()),
                               device::device_ptr(zr_.data()), {&split_});
    near_valid_ = true;
    near_live_ = true;
    near_disp_ = 0.0;
  }
  pass_stamp_ += 1.0;
  pv.stamp = pass_stamp_;
  kernels::contact_forces(v, pv, wall_history_view(), box, walls, table, dt, lubrication,
                          {&split_, 0});
  if (open_next) {
    kernels::contact_halo_step(v, pv, box, kick_dt, dt, gravity[0], gravity[1], gravity[2],
                               drift_track(), fluid_forces, {&split_, 1});
    opened_ = true;
    hot_ahead_ = true;
  } else {
    kernels::contact_halo(v, pv, kick_dt, gravity[0], gravity[1], gravity[2], hot_ahead_,
                          fluid_forces);
    hot_ahead_ = false;
  }
  split_.rebalance();
}

void DemSystem::place_bodies()
{
  if (bodies.size() == 0) return;
  if (device::present())
    throw std::runtime_error("multisphere bodies run on the host only in this version");
  kernels::body_close(bodies.view(), 0.0, 0.0, 0.0, 0.0);  // w from L, nothing kicked
  kernels::body_place(bodies.view(), particles.view(), box);
}

void DemSystem::step_bodies()
{
  const Index n = particles.size();
  const double gx = gravity[0], gy = gravity[1], gz = gravity[2];
  ParticleView v = particles.view();
  // Lone spheres open as in step_impl's unfused path; the sub-spheres' own kick and drift there
  // are overwritten by body_place (their inverse mass and inertia are 0).
  kernels::kick(v, 0.5 * dt, gx, gy, gz);
  kernels::drift(v, box, dt);
  kernels::body_open(bodies.view(), box, 0.5 * dt, dt, gx, gy, gz);
  kernels::body_place(bodies.view(), v, box);
  if (need_build_ || static_cast<Index>(x0_.size()) != n || displacement_exceeds_skin()) {
    build_neighbors();
  } else {
    kernels::max_displacement2_blocks(v, box, block_, xr_.data(), yr_.data(), zr_.data(),
                                      blocks_r_.data(), {&split_});
    double m = 0.0;
    for (double b : blocks_r_) m = std::max(m, b);
    near_disp_ = std::sqrt(m);
    kernels::hot_pack(v, hot_.data());
  }
  contact_passes(0.5 * dt);
  kernels::body_gather(bodies.view(), particles.view());
  kernels::body_close(bodies.view(), 0.5 * dt, gx, gy, gz);
  kernels::body_place(bodies.view(), particles.view(), box);
  ++steps_;
  time_ = time_origin_ + (steps_ - steps_origin_) * dt;
}

void DemSystem::compute_forces()
{
  place_bodies();
  if (need_build_ || displacement_exceeds_skin()) build_neighbors();
  else
    kernels::hot_pack(particles.view(), device::device_ptr(hot_.data()));  // after external edits
  near_valid_ = false;  // called after external edits too: remake the near list
  opened_ = false;
  contact_passes(0.0);
  if (bodies.size() > 0) kernels::body_gather(bodies.view(), particles.view());
}

bool DemSystem::opened_needs_build()
{
  if (particles.size() == 0) return false;
  if (block_maxima_exceed_skin()) return true;
  device::to_host(blocks_r_.data(), static_cast<Index>(blocks_r_.size()));
  double m = 0.0;
  for (double b : blocks_r_) m = std::max(m, b);
  near_disp_ = std::sqrt(m);
  return false;
}

void DemSystem::step() { step_impl(false); }

void DemSystem::advance(long nsteps)
{
  for (long s = 0; s < nsteps; ++s) step_impl(s + 1 < nsteps);
}

void DemSystem::step_impl(bool open_next)
{
  if (bodies.size() > 0) {
    step_bodies();
    return;
  }
  adopt_new_particles();  // particles added on the host since the list was built
  ParticleView v = particles.view();
  const Index n = particles.size();
  // Opening half-kick and drift (done already when the last step ended with them); with a
  // current list, in one pass with the skin check.
  bool rebuild = need_build_ || static_cast<Index>(x0_.size()) != n;
  if (opened_) {
    opened_ = false;
    rebuild = rebuild || opened_needs_build();
  } else if (!rebuild) {
    kernels::kick_drift_blocks(v, box, 0.5 * dt, dt, gravity[0], gravity[1], gravity[2],
                               drift_track(), {&split_});
    rebuild = opened_needs_build();
  } else {
    kernels::kick(v, 0.5 * dt, gravity[0], gravity[1], gravity[2]);
    kernels::drift(v, box, dt);
  }
  if (rebuild) {
    hot_sync();  // the re-sort moves the SoA arrays
    build_neighbors();
  }
  // Forces (contact, and the fluid's in a coupled run), then the closing half-kick, fused into
  // the last contact pass.
  contact_passes(0.5 * dt, open_next);
  ++steps_;
  time_ = time_origin_ + (steps_ - steps_origin_) * dt;  // no drift from summing dt
}

StepStats DemSystem::energies()
{
  const Index n = particles.size();
  StepStats s;
  if (n == 0) return s;
  if (need_build_ || static_cast<Index>(x0_.size()) != n) build_neighbors();  // sizes the blocks
  kernels::kinetic_energy_blocks(particles.view(), device::device_ptr(blocks_a_.data()),
                                 device::device_ptr(blocks_b_.data()));
  device::to_host(blocks_a_.data(), static_cast<Index>(blocks_a_.size()));
  device::to_host(blocks_b_.data(), static_cast<Index>(blocks_b_.size()));
  for (std::size_t b = 0; b < blocks_a_.size(); ++b) {
    s.ke_trans += blocks_a_[b];
    s.ke_rot += blocks_b_[b];
  }
  if (bodies.size() > 0) {  // the clumps, in body order
    std::vector<double> et(bodies.size()), er(bodies.size());
    kernels::body_energy(bodies.view(), et.data(), er.data());
    for (Index b = 0; b < bodies.size(); ++b) {
      s.ke_trans += et[b];
      s.ke_rot += er[b];
    }
  }
  return s;
}

void DemSystem::contact_stats(std::vector<int>& coordination, std::vector<double>& overlap_ratio)
{
  const Index n = particles.size();
  coordination.assign(n, 0);
  overlap_ratio.assign(n, 0.0);
  if (need_build_ || static_cast<Index>(x0_.size()) != n) build_neighbors();
  sync_host();
  list_to_host();
  device::HostScope on_host;  // diagnostics at output time: on the host copies
  kernels::contact_stats(particles.view(), pair_view(), box, walls, coordination.data(),
                         overlap_ratio.data());
}

void DemSystem::spin_damping_rate(std::vector<double>& rate)
{
  rate.assign(particles.size(), 0.0);
  if (need_build_ || static_cast<Index>(x0_.size()) != particles.size()) build_neighbors();
  sync_host();
  list_to_host();
  device::HostScope on_host;
  kernels::spin_damping_rate(particles.view(), pair_view(), box, walls, table, rate.data());
}

bool DemSystem::history_overflowed()
{
  device::to_host(particles.hist_overflow.data(), particles.size());
  for (int o : particles.hist_overflow)
    if (o) return true;
  return false;
}

}  // namespace cakeflow
