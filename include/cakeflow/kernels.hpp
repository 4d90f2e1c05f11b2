// cakeflow/kernels.hpp -- kernel entry points. Kernels do no I/O and no allocation; the host owns
// every buffer and passes views. Each kernel states its one-writer rule.
#pragma once

#include <cstdint>

#include "cakeflow/params.hpp"
#include "cakeflow/coupling_kernels.hpp"
#include "cakeflow/laws/lubrication.hpp"
#include "cakeflow/particles.hpp"

namespace cakeflow {

// Uniform bin grid over the box, at least one interaction range per bin. Along periodic axes the
// bin count is a multiple of 4 or at most 3 (host/dem.cpp).
struct BinGrid {
  double lo[3] = {0, 0, 0};
  double h[3] = {1, 1, 1};
  double inv_h[3] = {1, 1, 1};
  int n[3] = {1, 1, 1};
  int periodic[3] = {0, 0, 0};
  // Storage order of the bins: rank[(k n1 + j) n0 + i] is the position of bin (i, j, k) along a
  // Morton (Z-order) curve, so bins that touch in space sit close in memory in every direction.
  const int* __restrict rank = nullptr;
  Index ncell() const { return static_cast<Index>(n[0]) * n[1] * n[2]; }
  int bin(int i, int j, int k) const { return rank[(static_cast<Index>(k) * n[1] + j) * n[0] + i]; }
};

// Half neighbour list in CSR form: the partners of i are j[offset[i] .. offset[i+1]), each pair
// listed once, with the particle of lower persistent id (which also owns the pair's history).
struct NeighborView {
  Index n = 0;
  const Index* __restrict offset = nullptr;
  const Index* __restrict j = nullptr;
};

namespace kernels {

// --- binning.cpp -----------------------------------------------------------------------------
// Bin of every particle (one writer: particle i writes cell_of[i]).
void bin_particles(const ParticleView& p, const BinGrid& g, int* cell_of);
// Stable counting sort by bin. Serial and deterministic; cell_start has ncell+1 entries, order[k] is
// the old index of the particle that goes to position k. O(n + ncell).
void counting_sort(const int* cell_of, Index n, Index ncell, Index* cell_start, Index* order);
// The device-capable stable sort (kernels run where parallel_for runs: host threads, or the device
// with the arrays resident there). sort_by_key gives exactly counting_sort's result: order[k] is
// the old index of the element that goes to position k (stable: equal keys keep their relative
// order), start[c] (nkey + 1 entries) the first position of key c, start[nkey] = n. Keys in
// [0, nkey). An LSD radix sort over 8-bit digits with per-block histograms and a block-ordered
// scan: no atomics, the same output for any thread count. scratch: sort_by_key_scratch(n) entries.
Index sort_by_key_scratch(Index n);
void sort_by_key(const int* key, Index n, Index nkey, Index* start, Index* order, Index* scratch);
// Exclusive prefix sum: out[i] = in[0] + ... + in[i-1] for i <= m (out has m + 1 entries; out may
// be in). Blocks of kReductionBlock, their totals scanned in block order. scratch:
// exclusive_scan_scratch(m) entries.
Index exclusive_scan_scratch(Index m);
void exclusive_scan(const Index* in, Index m, Index* out, Index* scratch);
// Neighbour candidates j within r_i + r_j + skin with id_j > id_i (half list), for particles
// sorted by bin (cell_start from counting_sort after the permutation is applied). Pass 1 counts,
// pass 2 fills at `offset`.
void neighbor_count(const ParticleView& p, const Box& box, const BinGrid& g,
                    const Index* cell_start, double skin, Index* count);
void neighbor_fill(const ParticleView& p, const Box& box, const BinGrid& g, const Index* cell_start,
                   double skin, const Index* offset, Index* j_out);

// The re-sort of resident arrays (the order from sort_by_key, a device address where the arrays
// are resident): a[k * per + s] becomes a[order[k] * per + s], through scratch (n * per entries);
// one writer per k. copy_values and fill_values: dst[i] = src[i], dst[i] = value.
void permute_in_place(double* a, const Index* order, Index n, int per, double* scratch);
void permute_in_place(Id* a, const Index* order, Index n, int per, Id* scratch);
void permute_in_place(int* a, const Index* order, Index n, int per, int* scratch);
void copy_values(const double* src, Index n, double* dst);
void fill_values(double* dst, Index n, double value);

// --- contact_pass.cpp, contact_list.cpp --------------------------------------------------------
// The half neighbour list with its per-entry state, and the contact blocks.
//
// Entry k (owner i, partner j[k]) carries the pair's tangential displacement s[k] (Eq. 2.48) and
// touch[k], 1 while the pair interacts (in contact, or inside the lubrication range). Particles
// are cut into fixed blocks of `block` consecutive indices (a constant, never the thread count).
// A pair whose owner and partner lie in one block is summed inside that block; for every other
// entry, halo_pos[k] >= 0 is a slot in the halo list, which holds the entries by partner:
// slots halo_offset[j] .. halo_offset[j+1] are the cross-block entries in which j is the
// partner, in entry order, and halo_rec[kHaloRecord * m ...] holds the force on the owner, the
// torque on the partner and the stamp of the contact pass that wrote slot m (an older stamp: the
// pair did not interact in this pass). rev_k[rev_offset[j] .. rev_offset[j+1]) lists every entry
// in which j is the partner (diagnostics).
//
// The near list of a block (entries within a margin of interacting) is a compact copy: near[q]
// is the entry, near_i/near_j its owner and partner, and ns*, ntouch, nhalo its history, flag and
// halo slot while the copy is live; contact_near_writeback returns them to the entries.
inline constexpr int kHaloRecord = 8;  // fx, fy, fz, tx, ty, tz, stamp, pad: one cache line

// The particles' hot record: what the contact pass reads of a particle, kHotRecord doubles from
// hot[kHotRecord * i] (x, y, z, r, vx, vy, vz, m, wx, wy, wz, pad), kept in step with the SoA arrays
// by the pass that moves the particles (kick_drift_blocks, contact_halo_step) or by hot_pack. A
// partner then costs the contact pass two adjacent cache lines instead of one line in each of
// eleven arrays, and a block streams one record array instead of eleven.
inline constexpr int kHotRecord = 12;
enum HotField : int {
  kHotX = 0,
  kHotY,
  kHotZ,
  kHotR,
  kHotVx,
  kHotVy,
  kHotVz,
  kHotM,
  kHotWx,
  kHotWy,
  kHotWz
};

struct PairView {
  Index n = 0;
  Index block = 1;
  int uniform_species = -1;  // >= 0: every particle is of this species
  const Index* __restrict offset = nullptr;
  const Index* __restrict j = nullptr;
  const std::int32_t* __restrict owner = nullptr;    // per entry: i (32-bit, for SIMD gathers)
  const std::int32_t* __restrict partner = nullptr;  // per entry: j[k] in 32 bits
  const Index* __restrict rev_offset = nullptr;
  const Index* __restrict rev_k = nullptr;
  std::uint8_t* __restrict touch = nullptr;
  double* __restrict sx = nullptr;
  double* __restrict sy = nullptr;
  double* __restrict sz = nullptr;
  std::int32_t* __restrict near = nullptr;    // per block: its near entries, from offset[first]
  std::int32_t* __restrict near_i = nullptr;  // ... their owners and partners, alongside (read in
  std::int32_t* __restrict near_j = nullptr;  //     order, not gathered by entry)
  double* __restrict nsx = nullptr;           // ... their history, interaction flag and halo
  double* __restrict nsy = nullptr;           //     slot (the live copy, see above)
  double* __restrict nsz = nullptr;
  std::uint8_t* __restrict ntouch = nullptr;
  std::int32_t* __restrict nhalo = nullptr;
  std::int32_t* __restrict near_n = nullptr;  // per block: how many
  const std::int32_t* __restrict halo_pos = nullptr;
  const Index* __restrict halo_offset = nullptr;
  double* __restrict halo_rec = nullptr;
  const double* __restrict hot = nullptr;  // the particles' hot records (kHotRecord)
  double stamp =
      1.0;  // this contact pass's stamp (above every earlier one since the list was built)
};

// Tangential displacement of particle i's wall contacts: [w * stride + i] (stride = n), so a
// pass over the particles streams only the walls that exist.
struct WallHistoryView {
  double* __restrict sx = nullptr;
  double* __restrict sy = nullptr;
  double* __restrict sz = nullptr;
  Index stride = 0;
};

// Contact forces (Eqs. 2.36-2.56) in two passes, atomic-free and with no barrier inside a pass:
//  pass 1 (contact_forces): one writer per block. A block tests every list entry its particles
//    own for contact (a distance check), collects the touching pairs into a short compact run,
//    evaluates the law on the run at once (SIMD), and adds each pair's force and torques to its
//    own particles; for a partner in another block it writes the pair's halo record instead.
//    Walls are added per particle. f and t of the block's particles are set, not accumulated.
//  pass 2 (contact_halo): one writer per particle. j adds -f and the torque of the halo records
//    in which it is the partner, in slot order, and (kick_dt != 0) applies the closing half-kick
//    of velocity Verlet, v += kick_dt (f/m + g), w += kick_dt t/I, exactly as kick() does.
// Pair forces are exactly antisymmetric and every sum has an order fixed by the lists and the
// block size: bitwise identical results for any thread count.
void contact_forces(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                    const Box& box, const WallSet& walls, const ContactTable& tab, double dt,
                    const LubricationParams& lub, SplitUse split = {});
// from_hot: the hot records are ahead of the SoA arrays (after contact_halo_step); x, v, w are
// copied from them first. fluid (pointers set: a coupled run): the fluid force at the half-step
// velocity (fluid_force) joins the contact force before the kick.
void contact_halo(const ParticleView& p, const PairView& pv, double kick_dt, double gx, double gy,
                  double gz, bool from_hot = false, const ParticleFluidView& fluid = {});
// Fills the hot records from the SoA arrays, and back (x, v, w) (one writer per particle).
void hot_pack(const ParticleView& p, double* hot);
void hot_unpack(const ParticleView& p, const double* hot);
// The near list of every block (one writer per block): the entries whose pair is within
// `margin` of interacting (gap < margin; in a liquid gap < margin + the lubrication range),
// copied with their state into the compact near arrays. Pass 1 works on these alone; the other
// entries are cleared here (not touching, no history). Valid while no particle has moved
// margin / 2 since it was made: the positions it was made at go to x_ref (one writer per
// particle), and kick_drift_blocks measures displacements from there. `live`: the near arrays
// hold the current state (written back to the entries first).
void contact_near_list(const ParticleView& p, const PairView& pv, const Box& box,
                       const LubricationParams& lub, double margin, bool live, double* x_ref,
                       double* y_ref, double* z_ref, SplitUse split = {});
// Returns the near arrays' history and flags to their entries (one writer per block).
void contact_near_writeback(const ParticleView& p, const PairView& pv, SplitUse split = {});

// History across a rebuild: pack the touching entries and wall contacts of each particle into its
// slots (before the particles are re-sorted), unpack them by partner id into the new list.
void history_pack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh, int n_walls,
                  const SlotView& slots);
void history_unpack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                    int n_walls, const SlotView& slots);

// The list's bookkeeping after neighbor_fill (n particles, one writer per particle or position):
// the owner and partner of every entry in 32 bits; the key of every entry for the halo sort
// (its partner when that lies in another block of `block` particles, else n); and from that
// sort (sort_by_key with n + 1 keys: halo_offset, order) the halo slot of every entry, its
// position in the order for a cross-block entry (q < halo_offset[n]), else -1.
void list_owners(Index n, const Index* offset, const Index* j, std::int32_t* owner,
                 std::int32_t* partner);
void halo_keys(Index n, const Index* offset, const Index* j, Index block, int* key);
void halo_slots(Index n, Index entries, const Index* halo_offset, const Index* order,
                std::int32_t* halo_pos);

// Diagnostics at output time: number of particle-particle contacts of each particle and the
// largest overlap / min(d_i, d_j) over its contacts (walls included). Gather form.
void contact_stats(const ParticleView& p, const PairView& pv, const Box& box, const WallSet& walls,
                   int* coordination, double* max_overlap_ratio);
// The rate [1/s] at which the tangential dashpots of its contacts (Eq. 2.49, at their present
// overlaps) damp a particle's spin, sum(gamma_t) R^2 / I. The explicit step integrates that decay
// stably only while rate * dt < 2 (docs/physics.md, time step). Gather form, as contact_stats.
void spin_damping_rate(const ParticleView& p, const PairView& pv, const Box& box,
                       const WallSet& walls, const ContactTable& tab, double* rate);

// --- integrate.cpp ---------------------------------------------------------------------------
// Velocity Verlet (kick-drift-kick). Kick: v += dt_k (f/m + g), w += dt_k t/I (sphere, Eq. 2.33
// in the global frame). Drift: x += dt v, wrapped into the box along periodic axes.
void kick(const ParticleView& p, double dt_k, double gx, double gy, double gz);
void drift(const ParticleView& p, const Box& box, double dt);
// The opening half of a step in one pass: kick(dt_k), drift(dt), and per-block maxima of the
// squared displacement since the last neighbour build (as max_displacement2_blocks), and the
// same from the positions x_ref the contact near list was made at.
// The moved particles' hot records are written alongside.
// The blocks are the contact blocks (PairView::block particles), so the passes of a step share
// their split of the threads (SplitUse); a maximum is exact in any order, so their size is free.
struct DriftTrack {
  const double *x0, *y0, *z0;  // positions at the last neighbour build
  double* block_max;           // out: per block, max |x - x0|^2
  const double *xr, *yr, *zr;  // positions the near list was made at
  double* block_max_ref;       // out: per block, max |x - xr|^2
  double* hot;                 // out: the hot records (kHotRecord)
  Index block;                 // particles per block
};
void kick_drift_blocks(const ParticleView& p, const Box& box, double dt_k, double dt, double gx,
                       double gy, double gz, const DriftTrack& track, SplitUse split = {});
// The end of one step and the opening of the next in one pass over the particles (by block):
// the halo sums of contact_halo (f and t are not stored: the next contact pass sets them), the
// closing half-kick kick_dt of this step, then exactly kick_drift_blocks(kick_dt, dt)
// of the next. The state is read from and written to the hot records only: the SoA x, v, w stay
// behind (hot_unpack, or contact_halo with from_hot, brings them up), and the end-of-step
// velocities are never stored, so only a step with no observer after it (DemSystem::advance)
// ends this way. fluid: as in contact_halo.
void contact_halo_step(const ParticleView& p, const PairView& pv, const Box& box, double kick_dt,
                       double dt, double gx, double gy, double gz, const DriftTrack& track,
                       const ParticleFluidView& fluid = {}, SplitUse split = {});
// Per-block maxima (blocks of `block` particles) of the squared displacement since the last
// neighbour build (min image).
void max_displacement2_blocks(const ParticleView& p, const Box& box, Index block, const double* x0,
                              const double* y0, const double* z0, double* block_max,
                              SplitUse split = {});
// Per-block translational and rotational kinetic energy of the lone spheres (sub-spheres of a
// body, body >= 0, count in rigid_body_energy instead).
void kinetic_energy_blocks(const ParticleView& p, double* block_trans, double* block_rot);

// --- rigid_body.cpp --------------------------------------------------------------------------
// Multisphere bodies (sec. 2.4.3), one writer per body (a body writes its own state and the
// state of its own sub-spheres; a sub-sphere belongs to one body). Velocity Verlet for the centre
// of mass; for the rotation the symmetric splitting of the free rotor into rotations about the
// principal axes (the NO_SQUISH scheme of Miller et al., J. Chem. Phys. 116 (2002) 8649; the
// splitting of Dullweber, Leimkuhler and McLachlan, J. Chem. Phys. 107 (1997) 5840): the torque
// kicks the space-frame angular momentum L (dL/dt = T is Eq. 2.33 in the space frame), and the
// torque-free flow of Eq. 2.33 in the body frame, I dw/dt + w x (I w) = 0 (the gyroscopic term),
// is composed of exact rotations about body axes 1, 2, 3, 2, 1 for dt/2, dt/2, dt, dt/2, dt/2,
// each leaving L unchanged. Symplectic and time-reversible; |L| is kept to round-off and the
// energy error stays bounded, O((w dt)^2).
//
// Opening: V += dt_k (F/M + g), L += dt_k T, the rotation for dt, X += dt V (wrapped along
// periodic axes); w from the new orientation and L.
void body_open(const BodyView& b, const Box& box, double dt_k, double dt, double gx, double gy,
               double gz);
// Closing: V += dt_k (F/M + g), L += dt_k T; w from L.
void body_close(const BodyView& b, double dt_k, double gx, double gy, double gz);
// Sub-sphere state from the bodies: x = X + R(q) b (wrapped), v = V + w x R(q) b, w.
void body_place(const BodyView& b, const ParticleView& p, const Box& box);
// Eqs. 2.62-2.64 with the lever arms: F = sum f_s, T = sum (R(q) b_s x f_s + t_s), over the
// sub-spheres in member order (fixed: any thread count gives the same bits).
void body_gather(const BodyView& b, const ParticleView& p);
// Per body: translational and rotational kinetic energy (1/2 M V^2, 1/2 L . w).
void body_energy(const BodyView& b, double* trans, double* rot);

}  // namespace kernels
}  // namespace cakeflow
