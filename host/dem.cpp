// host/dem.cpp -- DEM time loop on the host: velocity Verlet around the contact kernel, with a
// skin-triggered rebuild of the bin sort and neighbour list (sec. 2.8, "cell-based algorithm").
#include "dem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  v.n = particles.size();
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
          particles.size()};
}

void DemSystem::near_writeback()
{
  if (near_live_ && have_list_)
    kernels::contact_near_writeback(particles.view(), pair_view(), {&split_});
}

void DemSystem::hot_sync()
{
  if (!hot_ahead_) return;
  kernels::hot_unpack(particles.view(), device::device_ptr(hot_.data()));
  hot_ahead_ = false;
}

void DemSystem::pack_history()
{
  hot_sync();
  near_writeback();
  if (have_list_)
    kernels::history_pack(particles.view(), pair_view(), wall_history_view(), walls.n,
                          particles.slot_view());
  sync_host();
}

void DemSystem::rebuild_neighbors()
{
  hot_sync();  // the re-sort moves the SoA arrays
  build_neighbors();
}

DemSystem::~DemSystem() { map_to_device(false); }

void DemSystem::map_to_device(bool enter)
{
  if (!device::present() || mapped_ == enter) return;
  mapped_ = enter;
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
}

void DemSystem::sync_host()
{
  hot_sync();
  if (!device::present()) return;
  ++host_syncs_;
  near_writeback();
  particles.to_host();
  for (auto* v : {&hist_sx_, &hist_sy_, &hist_sz_, &wall_sx_, &wall_sy_, &wall_sz_})
    device::to_host(v->data(), static_cast<Index>(v->size()));
  device::to_host(touch_.data(), static_cast<Index>(touch_.size()));
}

void DemSystem::build_neighbors()
{
  const Index n = particles.size();
  // The live history goes into the particles' slots, which move with them through the re-sort.
  pack_history();
  // Offload runs: the re-sort and the list building happen on the host copies (pack_history
  // brought them up to date), then every array goes back to the device with its new size.
  map_to_device(false);
  device::HostScope on_host;
  // Counting sort into bins (deterministic), then reorder every array for locality.
  cell_of_.resize(n);
  order_.resize(n);
  cell_start_.resize(grid_.ncell() + 1);
  ParticleView v = particles.view();
  kernels::bin_particles(v, grid_, cell_of_.data());
  kernels::counting_sort(cell_of_.data(), n, grid_.ncell(), cell_start_.data(), order_.data());
  particles.permute(order_);
  bodies.renumber(order_);
  v = particles.view();

  nb_count_.resize(n);
  kernels::neighbor_count(v, box, grid_, cell_start_.data(), skin, nb_count_.data());
  nb_offset_.resize(n + 1);
  nb_offset_[0] = 0;
  for (Index i = 0; i < n; ++i) nb_offset_[i + 1] = nb_offset_[i] + nb_count_[i];
  const Index entries = nb_offset_[n];
  nb_j_.resize(std::max<Index>(1, entries));
  kernels::neighbor_fill(v, box, grid_, cell_start_.data(), skin, nb_offset_.data(), nb_j_.data());

  // Reverse list: the entries in which each particle is the partner, in entry order (a stable
  // counting sort by partner: deterministic).
  rev_offset_.assign(n + 1, 0);
  for (Index k = 0; k < entries; ++k) ++rev_offset_[nb_j_[k] + 1];
  for (Index i = 0; i < n; ++i) rev_offset_[i + 1] += rev_offset_[i];
  rev_k_.resize(std::max<Index>(1, entries));
  {
    std::vector<Index> cursor(rev_offset_.begin(), rev_offset_.end() - 1);
    for (Index k = 0; k < entries; ++k) rev_k_[cursor[nb_j_[k]]++] = k;
  }
  for (auto* a : {&hist_sx_, &hist_sy_, &hist_sz_}) a->assign(std::max<Index>(1, entries), 0.0);
  touch_.assign(std::max<Index>(1, entries), 1);
  for (auto* a : {&wall_sx_, &wall_sy_, &wall_sz_}) a->assign(n * kMaxWalls, 0.0);

  // Contact blocks and the halo list: the entries whose partner lies in another block than the
  // owner, grouped by partner in entry order (a stable counting sort: deterministic).
  uniform_species_ = n > 0 ? particles.species[0] : -1;
  for (Index i = 1; i < n && uniform_species_ >= 0; ++i)
    if (particles.species[i] != uniform_species_) uniform_species_ = -1;
  // Blocks of up to 2048 particles, at least 8 of them (the grain of the threads' split,
  // LoopSplit) down to 128 particles: a function of n only, never of the thread count.
  block_ = contact_block > 0 ? contact_block
                             : (device::present() ? 64 : std::clamp<Index>(n / 8, 128, 2048));
  if (entries > INT32_MAX || n > INT32_MAX)
    throw std::runtime_error("neighbour list too large for 32-bit contact indices");
  owner_.resize(std::max<Index>(1, entries));
  partner_.resize(std::max<Index>(1, entries));
  for (Index i = 0; i < n; ++i)
    for (Index k = nb_offset_[i]; k < nb_offset_[i + 1]; ++k) {
      owner_[k] = static_cast<std::int32_t>(i);
      partner_[k] = static_cast<std::int32_t>(nb_j_[k]);
    }
  halo_pos_.assign(std::max<Index>(1, entries), -1);
  halo_offset_.assign(n + 1, 0);
  for (Index i = 0; i < n; ++i)
    for (Index k = nb_offset_[i]; k < nb_offset_[i + 1]; ++k)
      if (nb_j_[k] / block_ != i / block_) ++halo_offset_[nb_j_[k] + 1];
  for (Index i = 0; i < n; ++i) halo_offset_[i + 1] += halo_offset_[i];
  {
    std::vector<Index> cursor(halo_offset_.begin(), halo_offset_.end() - 1);
    for (Index i = 0; i < n; ++i)
      for (Index k = nb_offset_[i]; k < nb_offset_[i + 1]; ++k)
        if (nb_j_[k] / block_ != i / block_)
          halo_pos_[k] = static_cast<std::int32_t>(cursor[nb_j_[k]]++);
  }
  halo_rec_.assign(std::max<Index>(1, halo_offset_[n]) * kernels::kHaloRecord, 0.0);
  pass_stamp_ = 1.0;  // every record starts stale (stamp 0)
  for (auto* a : {&near_, &near_i_, &near_j_, &near_halo_})
    a->assign(std::max<Index>(1, entries), 0);
  for (auto* a : {&near_sx_, &near_sy_, &near_sz_}) a->assign(std::max<Index>(1, entries), 0.0);
  near_touch_.assign(std::max<Index>(1, entries), 0);
  near_live_ = false;  // the entries hold the history now (history_unpack below)
  near_n_.assign(std::max<Index>(1, (n + block_ - 1) / block_), 0);
  near_valid_ = false;
  near_disp_ = 0.0;
  // The new list picks its history up from the slots by partner id.
  kernels::history_unpack(v, pair_view(), wall_history_view(), walls.n, particles.slot_view());
  have_list_ = true;

  x0_ = particles.x;
  y0_ = particles.y;
  z0_ = particles.z;
  blocks_a_.assign(reduction_blocks(n), 0.0);
  blocks_b_.assign(reduction_blocks(n), 0.0);
  const Index nblocks = (n + block_ - 1) / block_;
  blocks_m_.assign(std::max<Index>(1, nblocks), 0.0);
  blocks_r_.assign(std::max<Index>(1, nblocks), 0.0);
  xr_ = x0_;
  yr_ = y0_;
  zr_ = z0_;
  hot_.resize(std::max<Index>(1, n) * kernels::kHotRecord);
  // One split of the blocks for the passes of a step; timed: the contact pass (phase 0) and the
  // fused end-and-open pass (phase 1).
  split_.prepare(nblocks, 2);
  kernels::hot_pack(v, hot_.data());
  need_build_ = false;
  ++builds_;
  map_to_device(true);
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
  if (need_build_) build_neighbors();  // sizes the block arrays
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
  if (need_build_) build_neighbors();
  sync_host();
  device::HostScope on_host;  // diagnostics at output time: on the host copies
  kernels::contact_stats(particles.view(), pair_view(), box, walls, coordination.data(),
                         overlap_ratio.data());
}

void DemSystem::spin_damping_rate(std::vector<double>& rate)
{
  rate.assign(particles.size(), 0.0);
  if (need_build_) build_neighbors();
  sync_host();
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
