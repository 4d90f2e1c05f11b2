// kernels/contact_list.cpp -- the bookkeeping of the contact passes (kernels/contact_pass.cpp):
// the near list, the hot records, the contact history across a rebuild and the contact statistics.
//
// contact_near_list (re)makes each block's near list: the entries within a margin of touching,
// copied (owner, partner, history, flag, halo slot) into compact arrays that pass 1 streams in
// order; contact_near_writeback returns the state to the entries before a rebuild or a pack.
// hot_pack / hot_unpack fill the particles' hot records from the SoA arrays and back;
// history_pack / history_unpack carry the tangential history (Eq. 2.48) through the particles'
// slots across a neighbour-list rebuild; contact_stats counts contacts and overlaps for output.
// One writer per block or per particle; no atomics.
#include <cmath>
#include <cstdint>

#include "cakeflow/kernels.hpp"
#include "contact_pairs.hpp"
#include "geometry.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

// The near test of the entries [e, e + len): t[s] = 1 when entry e + s is within `margin` of
// interacting (gap < margin, plus the lubrication range in a liquid). Squared distances: a
// conservative superset test needs no square root.
template <bool Lube>
CAKEFLOW_SIMD_CLONES void near(const ParticleView& p, const PairView& pv, const Wrap& wrap,
                               double range, double margin, Index e, int len, int* __restrict t)
{
  const State st(p, pv, wrap);
#pragma omp simd
  for (int s = 0; s < len; ++s) {
    const Separation d = separation(st, st.owner[e + s], st.partner[e + s]);
    const double reach = d.ri + d.rj + margin + (Lube ? range * (d.ri < d.rj ? d.ri : d.rj) : 0.0);
    t[s] = d.dx * d.dx + d.dy * d.dy + d.dz * d.dz < reach * reach;
  }
}

// The kernels below keep their per-particle state in plain locals and call these functions, with
// no lambda that captures a local by reference: clang 14's OpenMP device optimizer (OpenMPOpt)
// miscompiles such a lambda in a target region (history_pack lost every pair's history on the
// x86_64 offload device; docs/performance.md, "Virtual device").

// Stores (partner, s) in the next free slot of particle i, which has m in use, unless s is zero
// (no contact, or one without history yet); flags the overflow when the slots are full. Returns
// the slots now in use.
inline int keep_slot(const SlotView& slots, Index i, int m, Id partner, double sx, double sy,
                     double sz)
{
  if (sx == 0.0 && sy == 0.0 && sz == 0.0) return m;
  if (m == slots.cap) {
    slots.overflow[i] = 1;
    return m;
  }
  const Index q = i * slots.cap + m;
  slots.id[q] = partner;
  slots.sx[q] = sx;
  slots.sy[q] = sy;
  slots.sz[q] = sz;
  return m + 1;
}

// The tangential history that particle i (m slots in use) keeps for partner; zero when none.
struct Slip {
  double sx, sy, sz;
};
inline Slip slot_history(const SlotView& slots, Index i, int m, Id partner)
{
  const Index base = i * slots.cap;
  for (int s = 0; s < m; ++s)
    if (slots.id[base + s] == partner)
      return {slots.sx[base + s], slots.sy[base + s], slots.sz[base + s]};
  return {0.0, 0.0, 0.0};
}

// overlap / min(d_i, d_j) of the pair (i, j); not positive when they do not touch.
inline double overlap_ratio(const ParticleView& p, const Box& box, Index i, Index j)
{
  const double ri = p.radius[i];
  const double dx = min_image(p.x[i] - p.x[j], box, 0);
  const double dy = min_image(p.y[i] - p.y[j], box, 1);
  const double dz = min_image(p.z[i] - p.z[j], box, 2);
  const double delta = ri + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
  return delta / (2.0 * (ri < p.radius[j] ? ri : p.radius[j]));
}
}  // namespace
CAKEFLOW_KERNEL_END

void contact_near_list(const ParticleView& p, const PairView& pv, const Box& box,
                       const LubricationParams& lub, double margin, bool live, double* x_ref,
                       double* y_ref, double* z_ref, SplitUse split)
{
  const Index n = p.n;
  const Index bs = pv.block;
  const bool lube = lub.enabled;
  const double range = lub.range;
  const Wrap wrap(box);
  if (live) contact_near_writeback(p, pv, split);
  parallel_for((n + bs - 1) / bs, split, [=](Index b) {
    const Index i0 = b * bs, i1 = i0 + bs < n ? i0 + bs : n;
    const Index base = pv.offset[i0];
    std::int32_t* __restrict out = pv.near + base;
    std::int32_t* __restrict out_i = pv.near_i + base;
    std::int32_t* __restrict out_j = pv.near_j + base;
    double* __restrict out_sx = pv.nsx + base;
    double* __restrict out_sy = pv.nsy + base;
    double* __restrict out_sz = pv.nsz + base;
    std::uint8_t* __restrict out_touch = pv.ntouch + base;
    std::int32_t* __restrict out_halo = pv.nhalo + base;
    std::uint8_t* __restrict touch = pv.touch;
    Index m = 0;
    int t[kSegment];
    for (Index e = base, e1 = pv.offset[i1]; e < e1; e += kSegment) {
      const int len = e1 - e < kSegment ? static_cast<int>(e1 - e) : kSegment;
      if (lube) near<true>(p, pv, wrap, range, margin, e, len, t);
      else near<false>(p, pv, wrap, range, margin, e, len, t);
      for (int s = 0; s < len; ++s) {
        const Index k = e + s;
        // Beyond the margin now: not interacting, and no history to keep.
        if (!t[s] && touch[k]) {
          touch[k] = 0;
          pv.sx[k] = pv.sy[k] = pv.sz[k] = 0.0;
        }
        out[m] = static_cast<std::int32_t>(k);
        out_i[m] = pv.owner[k];
        out_j[m] = pv.partner[k];
        out_sx[m] = pv.sx[k];
        out_sy[m] = pv.sy[k];
        out_sz[m] = pv.sz[k];
        out_touch[m] = touch[k];
        out_halo[m] = pv.halo_pos[k];
        m += t[s];
      }
    }
    pv.near_n[b] = static_cast<std::int32_t>(m);
    // The positions the list was made at: displacements are measured from here.
    for (Index i = i0; i < i1; ++i) {
      x_ref[i] = pv.hot[kHotRecord * i + kHotX];
      y_ref[i] = pv.hot[kHotRecord * i + kHotY];
      z_ref[i] = pv.hot[kHotRecord * i + kHotZ];
    }
  });
}

void hot_unpack(const ParticleView& p, const double* hot)
{
  parallel_for(p.n, [=](Index i) {
    const double* __restrict r = hot + kHotRecord * i;
    p.x[i] = r[kHotX];
    p.y[i] = r[kHotY];
    p.z[i] = r[kHotZ];
    p.vx[i] = r[kHotVx];
    p.vy[i] = r[kHotVy];
    p.vz[i] = r[kHotVz];
    p.wx[i] = r[kHotWx];
    p.wy[i] = r[kHotWy];
    p.wz[i] = r[kHotWz];
  });
}

void contact_near_writeback(const ParticleView& p, const PairView& pv, SplitUse split)
{
  const Index n = p.n;
  const Index bs = pv.block;
  parallel_for((n + bs - 1) / bs, split, [=](Index b) {
    const Index base = pv.offset[b * bs];
    for (Index q = base, q1 = base + pv.near_n[b]; q < q1; ++q) {
      const Index k = pv.near[q];
      pv.sx[k] = pv.nsx[q];
      pv.sy[k] = pv.nsy[q];
      pv.sz[k] = pv.nsz[q];
      pv.touch[k] = pv.ntouch[q];
    }
  });
}

void hot_pack(const ParticleView& p, double* hot)
{
  parallel_for(p.n, [=](Index i) {
    double* __restrict r = hot + kHotRecord * i;
    r[kHotX] = p.x[i];
    r[kHotY] = p.y[i];
    r[kHotZ] = p.z[i];
    r[kHotR] = p.radius[i];
    r[kHotVx] = p.vx[i];
    r[kHotVy] = p.vy[i];
    r[kHotVz] = p.vz[i];
    r[kHotM] = p.mass[i];
    r[kHotWx] = p.wx[i];
    r[kHotWy] = p.wy[i];
    r[kHotWz] = p.wz[i];
    r[11] = 0.0;
  });
}

void history_pack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh, int n_walls,
                  const SlotView& slots)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    int m = 0;
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k)
      m = keep_slot(slots, i, m, p.id[pv.j[k]], pv.sx[k], pv.sy[k], pv.sz[k]);
    for (int w = 0; w < n_walls; ++w) {
      const Index s = w * wh.stride + i;
      m = keep_slot(slots, i, m, wall_partner_id(w), wh.sx[s], wh.sy[s], wh.sz[s]);
    }
    slots.n[i] = m;
  });
}

void history_unpack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                    int n_walls, const SlotView& slots)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    const int m = slots.n[i];
    // Every entry starts as "touching", so the first force pass clears the history of the
    // entries that are not (their partner ids can repeat a slot's only by a stale match).
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) {
      const Slip h = slot_history(slots, i, m, p.id[pv.j[k]]);
      pv.sx[k] = h.sx;
      pv.sy[k] = h.sy;
      pv.sz[k] = h.sz;
      pv.touch[k] = 1;
    }
    for (int w = 0; w < kMaxWalls; ++w) {
      const Index s = w * wh.stride + i;
      const Slip h = w < n_walls ? slot_history(slots, i, m, wall_partner_id(w)) : Slip{0, 0, 0};
      wh.sx[s] = h.sx;
      wh.sy[s] = h.sy;
      wh.sz[s] = h.sz;
    }
  });
}

void list_owners(Index n, const Index* offset, const Index* j, std::int32_t* owner,
                 std::int32_t* partner)
{
  parallel_for(n, [=](Index i) {
    for (Index k = offset[i]; k < offset[i + 1]; ++k) {
      owner[k] = static_cast<std::int32_t>(i);
      partner[k] = static_cast<std::int32_t>(j[k]);
    }
  });
}

void halo_keys(Index n, const Index* offset, const Index* j, Index block, int* key)
{
  parallel_for(n, [=](Index i) {
    for (Index k = offset[i]; k < offset[i + 1]; ++k)
      key[k] = j[k] / block != i / block ? static_cast<int>(j[k]) : static_cast<int>(n);
  });
}

void halo_slots(Index n, Index entries, const Index* halo_offset, const Index* order,
                std::int32_t* halo_pos)
{
  parallel_for(entries, [=](Index q) {
    halo_pos[order[q]] = q < halo_offset[n] ? static_cast<std::int32_t>(q) : -1;
  });
}

void contact_stats(const ParticleView& p, const PairView& pv, const Box& box, const WallSet& walls,
                   int* coordination, double* max_overlap_ratio)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    int c = 0;
    double worst = 0.0;
    const double ri = p.radius[i];
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) {
      const double ratio = overlap_ratio(p, box, i, pv.j[k]);
      c += ratio > 0.0;
      worst = ratio > worst ? ratio : worst;
    }
    for (Index m = pv.rev_offset[i]; m < pv.rev_offset[i + 1]; ++m) {
      // The owner of entry k: the particle whose range of the list contains k.
      const Index k = pv.rev_k[m];
      Index lo = 0, hi = n;  // offset[lo] <= k < offset[hi]
      while (hi - lo > 1) {
        const Index mid = (lo + hi) / 2;
        if (pv.offset[mid] <= k) lo = mid;
        else hi = mid;
      }
      const double ratio = overlap_ratio(p, box, i, lo);
      c += ratio > 0.0;
      worst = ratio > worst ? ratio : worst;
    }
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] +
                          (p.y[i] - walls.oy[w]) * walls.ny[w] +
                          (p.z[i] - walls.oz[w]) * walls.nz[w];
      const double ratio = (ri - dist) / (2.0 * ri);
      worst = ratio > worst ? ratio : worst;
    }
    coordination[i] = c;
    max_overlap_ratio[i] = worst;
  });
}

void spin_damping_rate(const ParticleView& p, const PairView& pv, const Box& box,
                       const WallSet& walls, const ContactTable& tab, double* rate)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    const double ri = p.radius[i], mi = p.mass[i];
    // gamma_t of Eq. 2.49 (laws/contact.hpp) of the pair (i, j) at its present overlap.
    auto gamma_t = [&](Index j) {
      const double dx = min_image(p.x[i] - p.x[j], box, 0);
      const double dy = min_image(p.y[i] - p.y[j], box, 1);
      const double dz = min_image(p.z[i] - p.z[j], box, 2);
      const double rj = p.radius[j], mj = p.mass[j];
      const double delta = ri + rj - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (!(delta > 0.0)) return 0.0;
      const double r_eff = ri * rj / (ri + rj), m_eff = mi * mj / (mi + mj);
      return tab.pair[p.species[i] * tab.n_mat + p.species[j]].c_t *
             std::sqrt(m_eff * std::sqrt(r_eff * delta));
    };
    double sum = 0.0;
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) sum += gamma_t(pv.j[k]);
    for (Index m = pv.rev_offset[i]; m < pv.rev_offset[i + 1]; ++m) {
      const Index k = pv.rev_k[m];  // its owner: the particle whose range holds k (contact_stats)
      Index lo = 0, hi = n;
      while (hi - lo > 1) {
        const Index mid = (lo + hi) / 2;
        if (pv.offset[mid] <= k) lo = mid;
        else hi = mid;
      }
      sum += gamma_t(lo);
    }
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] +
                          (p.y[i] - walls.oy[w]) * walls.ny[w] +
                          (p.z[i] - walls.oz[w]) * walls.nz[w];
      const double delta = ri - dist;
      if (delta > 0.0)
        sum += tab.pair[p.species[i] * tab.n_mat + walls.material[w]].c_t *
               std::sqrt(mi * std::sqrt(ri * delta));
    }
    rate[i] = sum * ri * ri * p.inv_inertia[i];
  });
}

}  // namespace cakeflow::kernels
