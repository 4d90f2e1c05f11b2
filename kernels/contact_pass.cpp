// kernels/contact_pass.cpp -- the contact passes: particle-particle and particle-wall contact
// forces (sec. 2.4.2) and Newton's third law for the cross-block pairs.
//
// Two passes over the half neighbour list (each pair listed once, under its lower-id owner):
//   contact_forces  one writer per block of `pv.block` consecutive particles. The block checks the
//                   distance of every pair of its near list (interacting(): SIMD lanes); the
//                   touching pairs go into a short run (a Chunk, on the stack), and when the run
//                   is full the contact law of Eqs. 2.36-2.56 is evaluated over it at once
//                   (law_run: SIMD lanes, the pairs' state gathered from the hot records);
//                   then the run's forces are added: to both particles when the partner is in
//                   the block, to the owner and the pair's stamped halo record otherwise. Walls
//                   are added per particle.
//   contact_halo    one writer per particle: j adds -f (and the torque) of the halo records where
//                   it is the partner that carry this pass's stamp, and optionally the closing
//                   half-kick.
// The near list the first pass streams, and the list's state across rebuilds, are made in
// kernels/contact_list.cpp.
// No atomics, no colours, no barriers inside a pass; the order of every sum is fixed by the lists
// and the block size, never by the thread count.
//
// Halo records that another host thread reads next are written with streaming stores
// (stream_line, cakeflow/parallel.hpp): a full cache line each, so the writer needs no ownership
// fetch of a line that the other core holds from the last step, and the reader's sequential pass
// fetches it from memory. On the AMD EPYC VM of docs/performance.md that took about 40 us a step
// off thread 0's contact pass at 12,000 spheres. The values, and so the results, are the same as
// with plain stores.
#include <cmath>
#include <cstdint>

#include "cakeflow/kernels.hpp"
#include "cakeflow/laws/contact.hpp"
#include "cakeflow/laws/lubrication.hpp"
#include "cakeflow/laws/verlet.hpp"
#include "contact_pairs.hpp"
#include "halo.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

// Pairs per run: long enough for SIMD lanes and to amortize the call, short enough that a run
// (about 17 kB) stays in L1. A device thread keeps a much shorter one on its stack.
#if CAKEFLOW_OFFLOAD
constexpr int kRun = 8;
#else
constexpr int kRun = 128;
#endif

// A run of interacting pairs of one block: their entries, and what the law made of them (owner,
// partner, force on the owner, torques on owner and partner, new tangential history).
struct Chunk {
  std::int32_t k[kRun], i[kRun], j[kRun];
  double fx[kRun], fy[kRun], fz[kRun];
  double tax[kRun], tay[kRun], taz[kRun];
  double tbx[kRun], tby[kRun], tbz[kRun];
  double sx[kRun], sy[kRun], sz[kRun];
};

// Distance check (Eq. 2.36: delta > 0; in a liquid also the lubrication range of Eq. 2.34) of
// the near pairs (is[s], js[s]), s in [0, len): t[s] = 1 when the pair interacts. One flat loop
// with the owner and partner read in order, so it runs in SIMD lanes.
template <bool Lube>
CAKEFLOW_SIMD_CLONES void interacting(const ParticleView& p, const PairView& pv, const Wrap& wrap,
                                      double range, const std::int32_t* __restrict is,
                                      const std::int32_t* __restrict js, int len, int* __restrict t)
{
  const State st(p, pv, wrap);
#pragma omp simd
  for (int s = 0; s < len; ++s) {
    const Separation d = separation(st, is[s], js[s]);
    const double rsum = d.ri + d.rj;
    const double r2 = d.dx * d.dx + d.dy * d.dy + d.dz * d.dz;
    int on = r2 < rsum * rsum;
    if (Lube) on |= std::sqrt(r2) - rsum < range * (d.ri < d.rj ? d.ri : d.rj);
    t[s] = on;
  }
}

// What the law needs of a pair (i, j) in contact or near it: n from j to i (Eq. 2.42), |d|, the
// overlap (Eq. 2.36), R* (Eq. 2.41), m* (Eq. 2.44), the velocity of i's surface relative to j's
// at the contact, v_i - v_j - (R_i w_i + R_j w_j) x n, and w_i - w_j.
struct Kinematics {
  double nx, ny, nz, dist, delta, r_eff, m_eff, ri, rj;
  double vrx, vry, vrz, wrx, wry, wrz;
};
__attribute__((always_inline)) inline Kinematics kinematics(const State& st, int i, int j)
{
  Kinematics g;
  const Separation d = separation(st, i, j);
  const double rsum = d.ri + d.rj;
  g.ri = d.ri;
  g.rj = d.rj;
  g.dist = std::sqrt(d.dx * d.dx + d.dy * d.dy + d.dz * d.dz);
  // 1 / |d|, R* and m* from one reciprocal: the divider bounds the SIMD law.
  const double mi = st.at(i, kHotM), mj = st.at(j, kHotM);
  const double msum = mi + mj;
  const double q = 1.0 / (g.dist * rsum * msum);
  const double inv = rsum * msum * q;
  g.nx = d.dx * inv;
  g.ny = d.dy * inv;
  g.nz = d.dz * inv;
  g.delta = rsum - g.dist;
  g.r_eff = d.ri * d.rj * (msum * g.dist * q);  // r_i r_j / (r_i + r_j)
  g.m_eff = mi * mj * (rsum * g.dist * q);      // m_i m_j / (m_i + m_j)
  const double wxi = st.at(i, kHotWx), wyi = st.at(i, kHotWy), wzi = st.at(i, kHotWz);
  const double wxj = st.at(j, kHotWx), wyj = st.at(j, kHotWy), wzj = st.at(j, kHotWz);
  const double wsx = d.ri * wxi + d.rj * wxj, wsy = d.ri * wyi + d.rj * wyj,
               wsz = d.ri * wzi + d.rj * wzj;
  g.vrx = st.at(i, kHotVx) - st.at(j, kHotVx) - (wsy * g.nz - wsz * g.ny);
  g.vry = st.at(i, kHotVy) - st.at(j, kHotVy) - (wsz * g.nx - wsx * g.nz);
  g.vrz = st.at(i, kHotVz) - st.at(j, kHotVz) - (wsx * g.ny - wsy * g.nx);
  g.wrx = wxi - wxj;
  g.wry = wyi - wyj;
  g.wrz = wzi - wzj;
  return g;
}

// Stores the law's results for pair m of a run.
__attribute__((always_inline)) inline void store(Chunk& __restrict c, int m, const PairForce& pf,
                                                 double fnx, double fny, double fnz, double sx,
                                                 double sy, double sz)
{
  c.sx[m] = sx;
  c.sy[m] = sy;
  c.sz[m] = sz;
  c.fx[m] = pf.fx + fnx;
  c.fy[m] = pf.fy + fny;
  c.fz[m] = pf.fz + fnz;
  c.tax[m] = pf.tax;
  c.tay[m] = pf.tay;
  c.taz[m] = pf.taz;
  c.tbx[m] = pf.tbx;
  c.tby[m] = pf.tby;
  c.tbz[m] = pf.tbz;
}

// Eqs. 2.36-2.56 for every pair of a run of touching pairs (dry). The loop body is the law of one
// pair, free of branches, so the compiler maps consecutive pairs onto SIMD lanes; the particles'
// hot records and the stored history come in by index (gathers).
template <bool Uniform>
__attribute__((always_inline)) inline void law_loop(const ParticleView& p, const PairView& pv,
                                                    const Wrap& wrap, const ContactTable& tab,
                                                    double dt, Chunk& __restrict c, int cnt)
{
  const State st(p, pv, wrap);
  const int* __restrict species = p.species;
  const double* __restrict hx = pv.nsx;
  const double* __restrict hy = pv.nsy;
  const double* __restrict hz = pv.nsz;
  const PairLaw* __restrict laws = tab.pair;
  const int n_mat = tab.n_mat;
  // One particle species: its law is loop-invariant (broadcast, not gathered per pair).
  const PairLaw one = laws[(Uniform ? pv.uniform_species : 0) * (n_mat + 1)];
#pragma omp simd simdlen(16)
  for (int m = 0; m < cnt; ++m) {
    const int k = c.k[m], i = c.i[m], j = c.j[m];
    const Kinematics g = kinematics(st, i, j);
    double sx = hx[k], sy = hy[k], sz = hz[k];
    const PairForce pf = hertz_mindlin(Uniform ? one : laws[species[i] * n_mat + species[j]], g.nx,
                                       g.ny, g.nz, g.delta, g.r_eff, g.m_eff, g.ri, g.rj, g.vrx,
                                       g.vry, g.vrz, g.wrx, g.wry, g.wrz, dt, sx, sy, sz);
    store(c, m, pf, 0.0, 0.0, 0.0, sx, sy, sz);
  }
}

CAKEFLOW_SIMD_CLONES void law_run(const ParticleView& p, const PairView& pv, const Wrap& wrap,
                                  const ContactTable& tab, double dt, Chunk& __restrict c, int cnt)
{
  if (pv.uniform_species >= 0) law_loop<true>(p, pv, wrap, tab, dt, c, cnt);
  else law_loop<false>(p, pv, wrap, tab, dt, c, cnt);
}

// The same in a liquid: a pair in the run is either in contact (the law plus Eq. 2.34 through the
// roughness overlap, sec. 2.4.1) or a lubrication-only pair inside the range (Eq. 2.34 along n,
// no torque, no history). Scalar: liquid runs are dominated by the fluid, not by this loop.
void law_run_lubricated(const ParticleView& p, const PairView& pv, const Wrap& wrap,
                        const ContactTable& tab, double dt, const LubricationParams& lp, Chunk& c,
                        int cnt)
{
  const State st(p, pv, wrap);
  for (int m = 0; m < cnt; ++m) {
    const int k = c.k[m], i = c.i[m], j = c.j[m];
    const Kinematics g = kinematics(st, i, j);
    const double vn = -(g.vrx * g.nx + g.vry * g.ny + g.vrz * g.nz);  // approach speed
    const double f = lubrication::sphere_sphere(g.ri, g.rj, -g.delta, vn, lp);
    if (g.delta <= 0.0) {  // inside the range, not in contact: Eq. 2.34 alone
      const PairForce none{0, 0, 0, 0, 0, 0, 0, 0, 0};
      store(c, m, none, f * g.nx, f * g.ny, f * g.nz, 0.0, 0.0, 0.0);
      continue;
    }
    double sx = pv.nsx[k], sy = pv.nsy[k], sz = pv.nsz[k];
    const PairForce pf = hertz_mindlin(tab.pair[p.species[i] * tab.n_mat + p.species[j]], g.nx,
                                       g.ny, g.nz, g.delta, g.r_eff, g.m_eff, g.ri, g.rj, g.vrx,
                                       g.vry, g.vrz, g.wrx, g.wry, g.wrz, dt, sx, sy, sz);
    store(c, m, pf, f * g.nx, f * g.ny, f * g.nz, sx, sy, sz);
  }
}

// Evaluates a run and adds its results: history back to the entries, force and torque to the
// owner, and to the partner when it is in this block, else into its halo record (streamed when
// the partner is outside this thread's particles [own_lo, own_hi)).
inline void flush_run(const ParticleView& p, const PairView& pv, const Wrap& wrap,
                      const ContactTable& tab, double dt, bool lube, const LubricationParams& lp,
                      Chunk& __restrict c, int cnt, Index own_lo, Index own_hi)
{
  if (cnt == 0) return;
  if (lube) law_run_lubricated(p, pv, wrap, tab, dt, lp, c, cnt);
  else law_run(p, pv, wrap, tab, dt, c, cnt);
  double* __restrict fx = p.fx;
  double* __restrict fy = p.fy;
  double* __restrict fz = p.fz;
  double* __restrict tx = p.tx;
  double* __restrict ty = p.ty;
  double* __restrict tz = p.tz;
  double* __restrict hx = pv.nsx;
  double* __restrict hy = pv.nsy;
  double* __restrict hz = pv.nsz;
  const std::int32_t* __restrict halo_pos = pv.nhalo;
  double* __restrict halo_rec = pv.halo_rec;
  const double stamp = pv.stamp;
  // The run is sorted by owner and no pair is its own partner: the owner's sums stay in registers
  // while it owns the pairs, added in the same order as one at a time.
  Index cur = c.i[0];
  double ofx = fx[cur], ofy = fy[cur], ofz = fz[cur], otx = tx[cur], oty = ty[cur], otz = tz[cur];
  for (int m = 0; m < cnt; ++m) {
    const Index i = c.i[m], j = c.j[m], k = c.k[m];
    if (i != cur) {
      fx[cur] = ofx;
      fy[cur] = ofy;
      fz[cur] = ofz;
      tx[cur] = otx;
      ty[cur] = oty;
      tz[cur] = otz;
      cur = i;
      ofx = fx[i];
      ofy = fy[i];
      ofz = fz[i];
      otx = tx[i];
      oty = ty[i];
      otz = tz[i];
    }
    hx[k] = c.sx[m];
    hy[k] = c.sy[m];
    hz[k] = c.sz[m];
    ofx += c.fx[m];
    ofy += c.fy[m];
    ofz += c.fz[m];
    otx += c.tax[m];
    oty += c.tay[m];
    otz += c.taz[m];
    const std::int32_t h = halo_pos[k];
    if (h < 0) {  // Newton's third law inside the block
      fx[j] -= c.fx[m];
      fy[j] -= c.fy[m];
      fz[j] -= c.fz[m];
      tx[j] += c.tbx[m];
      ty[j] += c.tby[m];
      tz[j] += c.tbz[m];
    } else {
      double* __restrict r = halo_rec + static_cast<Index>(h) * kHaloRecord;
      if (CAKEFLOW_STREAM_STORES && (j < own_lo || j >= own_hi)) {
        // another thread reads it: stream, no ownership fetch
        stream_line(r, c.fx[m], c.fy[m], c.fz[m], c.tbx[m], c.tby[m], c.tbz[m], stamp, 0.0);
        continue;
      }
      r[0] = c.fx[m];
      r[1] = c.fy[m];
      r[2] = c.fz[m];
      r[3] = c.tbx[m];
      r[4] = c.tby[m];
      r[5] = c.tbz[m];
      r[6] = stamp;
    }
  }
  fx[cur] = ofx;
  fy[cur] = ofy;
  fz[cur] = ofz;
  tx[cur] = otx;
  ty[cur] = oty;
  tz[cur] = otz;
}

// Particle-wall contacts of particle i: the same law with the wall's own material pair,
// R* = R_i, m* = m_i; in a liquid Eq. 2.34 sphere-wall before and through the roughness overlap.
inline void wall_forces(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                        const WallSet& walls, const ContactTable& tab, double dt, bool lube,
                        const LubricationParams& lp, Index i)
{
  double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
  const double* __restrict hr = pv.hot + kHotRecord * i;
  const double xi = hr[kHotX], yi = hr[kHotY], zi = hr[kHotZ], ri = hr[kHotR];
  const double vxi = hr[kHotVx], vyi = hr[kHotVy], vzi = hr[kHotVz];
  const double wxi = hr[kHotWx], wyi = hr[kHotWy], wzi = hr[kHotWz];
  for (int w = 0; w < walls.n; ++w) {
    const Index s = w * wh.stride + i;
    const double nx = walls.nx[w], ny = walls.ny[w], nz = walls.nz[w];
    const double dist = (xi - walls.ox[w]) * nx + (yi - walls.oy[w]) * ny + (zi - walls.oz[w]) * nz;
    const double delta = ri - dist;
    if (lube && delta < lp.roughness * ri && -delta < lp.range * ri) {
      const double vn = -(vxi * nx + vyi * ny + vzi * nz);
      const double f = lubrication::sphere_wall(ri, -delta, vn, lp);
      fxi += f * nx;
      fyi += f * ny;
      fzi += f * nz;
    }
    if (delta <= 0.0) {
      if (wh.sx[s] != 0.0 || wh.sy[s] != 0.0 || wh.sz[s] != 0.0)
        wh.sx[s] = wh.sy[s] = wh.sz[s] = 0.0;
      continue;
    }
    const double wsx = ri * wxi, wsy = ri * wyi, wsz = ri * wzi;
    const double vrx = vxi - (wsy * nz - wsz * ny);
    const double vry = vyi - (wsz * nx - wsx * nz);
    const double vrz = vzi - (wsx * ny - wsy * nx);
    double sx = wh.sx[s], sy = wh.sy[s], sz = wh.sz[s];
    const PairForce pf =
        hertz_mindlin(tab.at(p.species[i], walls.material[w]), nx, ny, nz, delta, ri, hr[kHotM], ri,
                      0.0, vrx, vry, vrz, wxi, wyi, wzi, dt, sx, sy, sz);
    wh.sx[s] = sx;
    wh.sy[s] = sy;
    wh.sz[s] = sz;
    fxi += pf.fx;
    fyi += pf.fy;
    fzi += pf.fz;
    txi += pf.tax;
    tyi += pf.tay;
    tzi += pf.taz;
  }
  p.fx[i] = fxi;
  p.fy[i] = fyi;
  p.fz[i] = fzi;
  p.tx[i] = txi;
  p.ty[i] = tyi;
  p.tz[i] = tzi;
}

}  // namespace
CAKEFLOW_KERNEL_END

void contact_forces(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                    const Box& box, const WallSet& walls, const ContactTable& tab, double dt,
                    const LubricationParams& lub, SplitUse split)
{
  const Index n = p.n;
  const Index bs = pv.block;
  const LubricationParams lp = lub;
  const bool lube = lub.enabled;
  const Wrap wrap(box);
  const Index nblocks = (n + bs - 1) / bs;
  parallel_for(nblocks, split, [=](Index b) {
    const Index i0 = b * bs, i1 = i0 + bs < n ? i0 + bs : n;
    Index blo, bhi;
    own_blocks(split, nblocks, blo, bhi);
    const Index own_lo = blo * bs, own_hi = bhi * bs;
    // Walls first: they set f and t of the block's particles; the pairs then add to them.
    for (Index i = i0; i < i1; ++i) wall_forces(p, pv, wh, walls, tab, dt, lube, lp, i);
    std::uint8_t* __restrict touch = pv.ntouch;
    Chunk c;
    int cnt = 0;
    int t[kSegment];
    const Index base = pv.offset[i0], nn = pv.near_n[b];
    for (Index e = 0; e < nn; e += kSegment) {
      const int len = nn - e < kSegment ? static_cast<int>(nn - e) : kSegment;
      const std::int32_t* is = pv.near_i + base + e;
      const std::int32_t* js = pv.near_j + base + e;
      if (lube) interacting<true>(p, pv, wrap, lp.range, is, js, len, t);
      else interacting<false>(p, pv, wrap, lp.range, is, js, len, t);
      // Collect the interacting near entries into runs; a contact that has ended forgets its
      // history.
      for (int s = 0; s < len; ++s) {
        const Index q = base + e + s;
        if (touch[q] & ~t[s]) pv.nsx[q] = pv.nsy[q] = pv.nsz[q] = 0.0;
        touch[q] = static_cast<std::uint8_t>(t[s]);
        c.k[cnt] = static_cast<std::int32_t>(q);
        c.i[cnt] = is[s];
        c.j[cnt] = js[s];
        cnt += t[s];
        if (cnt == kRun) {
          flush_run(p, pv, wrap, tab, dt, lube, lp, c, cnt, own_lo, own_hi);
          cnt = 0;
        }
      }
    }
    flush_run(p, pv, wrap, tab, dt, lube, lp, c, cnt, own_lo, own_hi);
    stream_fence();  // the streamed records are visible before the pass ends
  });
}

void contact_halo(const ParticleView& p, const PairView& pv, double kick_dt, double gx, double gy,
                  double gz, bool from_hot, const ParticleFluidView& fluid)
{
  const ParticleFluidView pf = fluid;
  const bool coupled = pf.beta != nullptr;
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    if (from_hot) {  // the hot records are ahead of the SoA copies (contact_halo_step)
      const double* __restrict r = pv.hot + kHotRecord * i;
      p.x[i] = r[kHotX];
      p.y[i] = r[kHotY];
      p.z[i] = r[kHotZ];
      p.vx[i] = r[kHotVx];
      p.vy[i] = r[kHotVy];
      p.vz[i] = r[kHotVz];
      p.wx[i] = r[kHotWx];
      p.wy[i] = r[kHotWy];
      p.wz[i] = r[kHotWz];
    }
    const HaloSum h = halo_sum(pv, i);
    double fx = p.fx[i] + h.fx, fy = p.fy[i] + h.fy, fz = p.fz[i] + h.fz;
    const double tx = p.tx[i] + h.tx, ty = p.ty[i] + h.ty, tz = p.tz[i] + h.tz;
    if (coupled) {  // drag at the half-step velocity, pressure gradient and stress (Eqs. 2.8-2.16)
      const FluidForce ff = fluid_force(pf, p.id[i], p.vx[i], p.vy[i], p.vz[i]);
      fx += ff.x;
      fy += ff.y;
      fz += ff.z;
    }
    p.fx[i] = fx;
    p.fy[i] = fy;
    p.fz[i] = fz;
    p.tx[i] = tx;
    p.ty[i] = ty;
    p.tz[i] = tz;
    if (kick_dt != 0.0) {  // closing half-kick of velocity Verlet (Eqs. 2.32, 2.33), as kick()
      double vx = p.vx[i], vy = p.vy[i], vz = p.vz[i], wx = p.wx[i], wy = p.wy[i], wz = p.wz[i];
      verlet::kick(kick_dt, p.inv_mass[i], p.inv_inertia[i], fx, fy, fz, tx, ty, tz, gx, gy, gz, vx,
                   vy, vz, wx, wy, wz);
      p.vx[i] = vx;
      p.vy[i] = vy;
      p.vz[i] = vz;
      p.wx[i] = wx;
      p.wy[i] = wy;
      p.wz[i] = wz;
    }
  });
}

}  // namespace cakeflow::kernels
