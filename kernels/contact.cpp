// kernels/contact.cpp -- particle-particle and particle-wall contact forces (sec. 2.4.2).
//
// Two passes over the half neighbour list (each pair listed once, under its lower-id owner):
//   owner_forces    one writer per particle and per list entry: i evaluates the law of
//                   Eqs. 2.36-2.56 once for each pair it owns, updates the entry's tangential
//                   history (Eq. 2.48), stores the pair force and partner torque in the entry's
//                   record, adds its wall contacts and sets its own f and t;
//   partner_forces  one writer per particle: j adds -f (and the torque) of the entries where it
//                   is the partner, found through the reverse list.
// No atomics, no colours, no barriers inside a pass; the order of every sum is fixed by the lists.
#include <cmath>

#include "cakeflow/kernels.hpp"
#include "contact_law.hpp"
#include "geometry.hpp"
#include "lubrication_law.hpp"

namespace cakeflow::kernels {

void owner_forces(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                  const Box& box, const WallSet& walls, const ContactTable& tab, double dt,
                  const LubricationSet& lub)
{
  const Index n = p.n;
  lubrication::LubricationParams lp;
  lp.mu = lub.mu;
  lp.cutoff = lub.cutoff;
  lp.roughness = lub.roughness;
  lp.range = lub.range;
  lp.amplification = lub.amplification != 0;
  const bool lube = lub.enabled != 0;
  parallel_for(n, [=](Index i) {
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
    const double vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
    const double wxi = p.wx[i], wyi = p.wy[i], wzi = p.wz[i];
    const double mi = p.mass[i];
    const int si = p.species[i];
    double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;

    // Pairs owned by i (Eqs. 2.36-2.56); n points from j to i.
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) {
      double* __restrict r = pv.rec + k * kPairRecord;
      const Index j = pv.j[k];
      const double dx = min_image(xi - p.x[j], box, 0);
      const double dy = min_image(yi - p.y[j], box, 1);
      const double dz = min_image(zi - p.z[j], box, 2);
      const double rj = p.radius[j];
      const double rsum = ri + rj;
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= rsum * rsum) {
        // Not touching: the contact (if any) has ended and its history is forgotten.
        for (int c = 0; c < kPairRecord; ++c) r[c] = 0.0;
        // Eq. 2.34 in a liquid: the lubrication force along n while the gap is in range.
        if (lube) {
          const double dist = std::sqrt(r2);
          const double gap = dist - rsum;
          if (gap < lp.range * (ri < rj ? ri : rj)) {
            const double nx = dx / dist, ny = dy / dist, nz = dz / dist;
            const double vn = -((vxi - p.vx[j]) * nx + (vyi - p.vy[j]) * ny + (vzi - p.vz[j]) * nz);
            const double f = lubrication::sphere_sphere(ri, rj, gap, vn, lp);
            r[kFx] = f * nx; r[kFy] = f * ny; r[kFz] = f * nz;
            fxi += r[kFx]; fyi += r[kFy]; fzi += r[kFz];
          }
        }
        continue;
      }
      const double dist = std::sqrt(r2);
      const double inv = 1.0 / dist;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // Eq. 2.42, from j to i
      const double delta = rsum - dist;                          // Eq. 2.36
      const double r_eff = ri * rj / rsum;                       // Eq. 2.41
      const double mj = p.mass[j];
      const double m_eff = mi * mj / (mi + mj);                  // Eq. 2.44
      // Surface velocity of i relative to j at the contact: v_i - v_j - (R_i w_i + R_j w_j) x n.
      const double wjx = p.wx[j], wjy = p.wy[j], wjz = p.wz[j];
      const double wsx = ri * wxi + rj * wjx, wsy = ri * wyi + rj * wjy, wsz = ri * wzi + rj * wjz;
      const double vrx = vxi - p.vx[j] - (wsy * nz - wsz * ny);
      const double vry = vyi - p.vy[j] - (wsz * nx - wsx * nz);
      const double vrz = vzi - p.vz[j] - (wsx * ny - wsy * nx);
      double sx = r[kSx], sy = r[kSy], sz = r[kSz];
      const PairForce pf =
          hertz_mindlin(tab.at(si, p.species[j]), nx, ny, nz, delta, r_eff, m_eff, ri, rj, vrx, vry,
                        vrz, wxi - wjx, wyi - wjy, wzi - wjz, dt, sx, sy, sz);
      r[kSx] = sx; r[kSy] = sy; r[kSz] = sz;
      double lx = 0.0, ly = 0.0, lz = 0.0;
      if (lube) {  // Eq. 2.34 through the roughness overlap (sec. 2.4.1)
        const double vn = -(vrx * nx + vry * ny + vrz * nz);
        const double f = lubrication::sphere_sphere(ri, rj, -delta, vn, lp);
        lx = f * nx; ly = f * ny; lz = f * nz;
      }
      r[kFx] = pf.fx + lx; r[kFy] = pf.fy + ly; r[kFz] = pf.fz + lz;
      fxi += lx; fyi += ly; fzi += lz;
      r[kTbx] = pf.tbx; r[kTby] = pf.tby; r[kTbz] = pf.tbz;
      fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
      txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
    }

    // Particle-wall contacts: same law, the wall's own material pair, R* = R_i, m* = m_i.
    for (int w = 0; w < walls.n; ++w) {
      const Index s = i * kMaxWalls + w;
      const double nx = walls.nx[w], ny = walls.ny[w], nz = walls.nz[w];
      const double dist = (xi - walls.ox[w]) * nx + (yi - walls.oy[w]) * ny + (zi - walls.oz[w]) * nz;
      const double delta = ri - dist;
      if (lube && delta < lp.roughness * ri && -delta < lp.range * ri) {
        // Eq. 2.34 sphere-wall (R* = R_i), before and through the roughness overlap.
        const double vn = -(vxi * nx + vyi * ny + vzi * nz);
        const double f = lubrication::sphere_wall(ri, -delta, vn, lp);
        fxi += f * nx; fyi += f * ny; fzi += f * nz;
      }
      if (delta <= 0.0) {
        wh.sx[s] = wh.sy[s] = wh.sz[s] = 0.0;
        continue;
      }
      const double wsx = ri * wxi, wsy = ri * wyi, wsz = ri * wzi;
      const double vrx = vxi - (wsy * nz - wsz * ny);
      const double vry = vyi - (wsz * nx - wsx * nz);
      const double vrz = vzi - (wsx * ny - wsy * nx);
      double sx = wh.sx[s], sy = wh.sy[s], sz = wh.sz[s];
      const PairForce pf = hertz_mindlin(tab.at(si, walls.material[w]), nx, ny, nz, delta, ri, mi,
                                         ri, 0.0, vrx, vry, vrz, wxi, wyi, wzi, dt, sx, sy, sz);
      wh.sx[s] = sx; wh.sy[s] = sy; wh.sz[s] = sz;
      fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
      txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
    }
    p.fx[i] = fxi; p.fy[i] = fyi; p.fz[i] = fzi;
    p.tx[i] = txi; p.ty[i] = tyi; p.tz[i] = tzi;
  });
}

void partner_forces(const ParticleView& p, const PairView& pv)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    // Newton's third law: -f of every pair where i is the partner, and that pair's torque on i.
    double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
    for (Index m = pv.rev_offset[i]; m < pv.rev_offset[i + 1]; ++m) {
      const double* __restrict r = pv.rec + pv.rev_k[m] * kPairRecord;
      fxi -= r[kFx]; fyi -= r[kFy]; fzi -= r[kFz];
      txi += r[kTbx]; tyi += r[kTby]; tzi += r[kTbz];
    }
    p.fx[i] += fxi; p.fy[i] += fyi; p.fz[i] += fzi;
    p.tx[i] += txi; p.ty[i] += tyi; p.tz[i] += tzi;
  });
}

void history_pack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh, int n_walls,
                  const SlotView& slots)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    int m = 0;
    const Index base = i * slots.cap;
    auto keep = [&](Id partner, double sx, double sy, double sz) {
      if (sx == 0.0 && sy == 0.0 && sz == 0.0) return;  // no contact (or one without history yet)
      if (m == slots.cap) {
        slots.overflow[i] = 1;
        return;
      }
      slots.id[base + m] = partner;
      slots.sx[base + m] = sx;
      slots.sy[base + m] = sy;
      slots.sz[base + m] = sz;
      ++m;
    };
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) {
      const double* r = pv.rec + k * kPairRecord;
      keep(p.id[pv.j[k]], r[kSx], r[kSy], r[kSz]);
    }
    for (int w = 0; w < n_walls; ++w) {
      const Index s = i * kMaxWalls + w;
      keep(wall_partner_id(w), wh.sx[s], wh.sy[s], wh.sz[s]);
    }
    slots.n[i] = m;
  });
}

void history_unpack(const ParticleView& p, const PairView& pv, const WallHistoryView& wh,
                    int n_walls, const SlotView& slots)
{
  const Index n = p.n;
  parallel_for(n, [=](Index i) {
    const Index base = i * slots.cap;
    const int m = slots.n[i];
    auto find = [&](Id partner, double& sx, double& sy, double& sz) {
      sx = sy = sz = 0.0;
      for (int s = 0; s < m; ++s)
        if (slots.id[base + s] == partner) {
          sx = slots.sx[base + s];
          sy = slots.sy[base + s];
          sz = slots.sz[base + s];
          return;
        }
    };
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) {
      double* r = pv.rec + k * kPairRecord;
      find(p.id[pv.j[k]], r[kSx], r[kSy], r[kSz]);
    }
    for (int w = 0; w < kMaxWalls; ++w) {
      const Index s = i * kMaxWalls + w;
      if (w < n_walls) find(wall_partner_id(w), wh.sx[s], wh.sy[s], wh.sz[s]);
      else wh.sx[s] = wh.sy[s] = wh.sz[s] = 0.0;
    }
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
    auto pair = [&](Index j) {
      const double dx = min_image(p.x[i] - p.x[j], box, 0);
      const double dy = min_image(p.y[i] - p.y[j], box, 1);
      const double dz = min_image(p.z[i] - p.z[j], box, 2);
      const double delta = ri + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (delta <= 0.0) return;
      ++c;
      const double ratio = delta / (2.0 * (ri < p.radius[j] ? ri : p.radius[j]));
      worst = ratio > worst ? ratio : worst;
    };
    for (Index k = pv.offset[i]; k < pv.offset[i + 1]; ++k) pair(pv.j[k]);
    for (Index m = pv.rev_offset[i]; m < pv.rev_offset[i + 1]; ++m) {
      // The owner of entry k: the particle whose range of the list contains k.
      const Index k = pv.rev_k[m];
      Index lo = 0, hi = n;  // offset[lo] <= k < offset[hi]
      while (hi - lo > 1) {
        const Index mid = (lo + hi) / 2;
        if (pv.offset[mid] <= k) lo = mid;
        else hi = mid;
      }
      pair(lo);
    }
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] + (p.y[i] - walls.oy[w]) * walls.ny[w] +
                          (p.z[i] - walls.oz[w]) * walls.nz[w];
      const double ratio = (ri - dist) / (2.0 * ri);
      worst = ratio > worst ? ratio : worst;
    }
    coordination[i] = c;
    max_overlap_ratio[i] = worst;
  });
}

}  // namespace cakeflow::kernels
