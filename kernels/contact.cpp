// kernels/contact.cpp -- particle-particle and particle-wall contact forces (sec. 2.4.2).
//
// Coloured half-list scatter (DESIGN sec. 3). Each pair is listed once, under its lower-id
// particle i, which evaluates the law once and adds +f to itself and -f to its partner j, so pair
// forces are exactly antisymmetric. Blocks of bins run colour by colour; within a colour no two
// blocks reach a common particle, so every f[k], t[k] has a single writer and no atomics are needed.
// i is the only writer of its own history slots (the pairs it owns and its walls, Eq. 2.48).
#include <cmath>

#include "cakeflow/kernels.hpp"
#include "contact_law.hpp"
#include "geometry.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

// The stored tangential displacement of i's contact with `partner`, or zero for a new contact.
// Contacts keep their order between steps, so the slot `guess` is tried first.
inline void find_history(const HistoryView& h, Index i, Id partner, int guess, double& sx,
                         double& sy, double& sz)
{
  const Index base = i * h.cap;
  const int m = h.cur_n[i];
  for (int k = 0; k < m; ++k) {
    const int s = (guess + k) < m ? guess + k : guess + k - m;
    if (h.cur_id[base + s] == partner) {
      sx = h.cur_sx[base + s];
      sy = h.cur_sy[base + s];
      sz = h.cur_sz[base + s];
      return;
    }
  }
  sx = sy = sz = 0.0;
}

inline void store_history(const HistoryView& h, Index i, int& slots, Id partner, double sx,
                          double sy, double sz)
{
  if (slots < h.cap) {
    const Index s = i * h.cap + slots;
    h.next_id[s] = partner;
    h.next_sx[s] = sx;
    h.next_sy[s] = sy;
    h.next_sz[s] = sz;
    ++slots;
  } else {
    h.overflow[i] = 1;
  }
}

// All contacts owned by particle i: pairs of its half list, then the walls.
inline void contacts_of(const ParticleView& p, const HistoryView& h, const NeighborView& nl,
                        const Box& box, const WallSet& walls, const ContactTable& tab, double dt,
                        Index i)
{
  const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
  const double vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
  const double wxi = p.wx[i], wyi = p.wy[i], wzi = p.wz[i];
  const double mi = p.mass[i];
  const int si = p.species[i];
  double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
  int slots = 0;

  // Particle-particle contacts (Eqs. 2.36-2.56); n points from j to i.
  for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
    const Index j = nl.j[k];
    const double dx = min_image(xi - p.x[j], box, 0);
    const double dy = min_image(yi - p.y[j], box, 1);
    const double dz = min_image(zi - p.z[j], box, 2);
    const double rj = p.radius[j];
    const double rsum = ri + rj;
    const double r2 = dx * dx + dy * dy + dz * dz;
    if (r2 >= rsum * rsum) continue;
    const double dist = std::sqrt(r2);
    const double inv = 1.0 / dist;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;  // Eq. 2.42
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
    const Id partner = p.id[j];
    double sx, sy, sz;
    find_history(h, i, partner, slots, sx, sy, sz);
    const PairForce pf =
        hertz_mindlin(tab.at(si, p.species[j]), nx, ny, nz, delta, r_eff, m_eff, ri, rj, vrx,
                      vry, vrz, wxi - wjx, wyi - wjy, wzi - wjz, dt, sx, sy, sz);
    fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
    txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
    // Scatter to the partner: its only writer in this colour.
    p.fx[j] -= pf.fx; p.fy[j] -= pf.fy; p.fz[j] -= pf.fz;
    p.tx[j] += pf.tbx; p.ty[j] += pf.tby; p.tz[j] += pf.tbz;
    store_history(h, i, slots, partner, sx, sy, sz);
  }

  // Particle-wall contacts: same law, the wall's own material pair, R* = R_i, m* = m_i.
  for (int w = 0; w < walls.n; ++w) {
    const double nx = walls.nx[w], ny = walls.ny[w], nz = walls.nz[w];
    const double dist = (xi - walls.ox[w]) * nx + (yi - walls.oy[w]) * ny + (zi - walls.oz[w]) * nz;
    const double delta = ri - dist;
    if (delta <= 0.0) continue;
    const double wsx = ri * wxi, wsy = ri * wyi, wsz = ri * wzi;
    const double vrx = vxi - (wsy * nz - wsz * ny);
    const double vry = vyi - (wsz * nx - wsx * nz);
    const double vrz = vzi - (wsx * ny - wsy * nx);
    const Id partner = wall_partner_id(w);
    double sx, sy, sz;
    find_history(h, i, partner, slots, sx, sy, sz);
    const PairForce pf = hertz_mindlin(tab.at(si, walls.material[w]), nx, ny, nz, delta, ri,
                                       mi, ri, 0.0, vrx, vry, vrz, wxi, wyi, wzi, dt,
                                       sx, sy, sz);
    fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
    txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
    store_history(h, i, slots, partner, sx, sy, sz);
  }

  h.next_n[i] = slots;
  p.fx[i] += fxi; p.fy[i] += fyi; p.fz[i] += fzi;
  p.tx[i] += txi; p.ty[i] += tyi; p.tz[i] += tzi;
}

}  // namespace
CAKEFLOW_KERNEL_END

void zero_forces(const ParticleView& p)
{
  const Index n = p.n;
  CAKEFLOW_PARALLEL_FOR
  for (Index i = 0; i < n; ++i) {
    p.fx[i] = 0.0; p.fy[i] = 0.0; p.fz[i] = 0.0;
    p.tx[i] = 0.0; p.ty[i] = 0.0; p.tz[i] = 0.0;
  }
}

void contact_forces(const ParticleView& p, const HistoryView& h, const NeighborView& nl,
                    const ColourView& col, const Box& box, const WallSet& walls,
                    const ContactTable& tab, double dt)
{
  CAKEFLOW_COLOUR_REGION
  {
    for (int c = 0; c < col.n_colours; ++c) {
      const Index b0 = col.start[c], b1 = col.start[c + 1];
      CAKEFLOW_COLOUR_FOR
      for (Index b = b0; b < b1; ++b)
        for (Index q = col.block_start[b]; q < col.block_start[b + 1]; ++q) {
          const Index cell = col.cells[q];
          for (Index i = col.cell_start[cell]; i < col.cell_start[cell + 1]; ++i)
            contacts_of(p, h, nl, box, walls, tab, dt, i);
        }
    }
  }
}

void contact_stats(const ParticleView& p, const NeighborView& nl, const ColourView& col,
                   const Box& box, const WallSet& walls, int* coordination,
                   double* max_overlap_ratio)
{
  const Index n = p.n;
  CAKEFLOW_PARALLEL_FOR
  for (Index i = 0; i < n; ++i) {
    coordination[i] = 0;
    max_overlap_ratio[i] = 0.0;
  }
  CAKEFLOW_COLOUR_REGION
  {
    for (int c = 0; c < col.n_colours; ++c) {
      const Index b0 = col.start[c], b1 = col.start[c + 1];
      CAKEFLOW_COLOUR_FOR
      for (Index b = b0; b < b1; ++b)
      for (Index q = col.block_start[b]; q < col.block_start[b + 1]; ++q) {
        const Index cell = col.cells[q];
        for (Index i = col.cell_start[cell]; i < col.cell_start[cell + 1]; ++i) {
          const double ri = p.radius[i];
          for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
            const Index j = nl.j[k];
            const double dx = min_image(p.x[i] - p.x[j], box, 0);
            const double dy = min_image(p.y[i] - p.y[j], box, 1);
            const double dz = min_image(p.z[i] - p.z[j], box, 2);
            const double delta = ri + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
            if (delta <= 0.0) continue;
            const double ratio = delta / (2.0 * (ri < p.radius[j] ? ri : p.radius[j]));
            ++coordination[i];
            ++coordination[j];
            if (ratio > max_overlap_ratio[i]) max_overlap_ratio[i] = ratio;
            if (ratio > max_overlap_ratio[j]) max_overlap_ratio[j] = ratio;
          }
          for (int w = 0; w < walls.n; ++w) {
            const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] +
                                (p.y[i] - walls.oy[w]) * walls.ny[w] +
                                (p.z[i] - walls.oz[w]) * walls.nz[w];
            const double ratio = (ri - dist) / (2.0 * ri);
            if (ratio > max_overlap_ratio[i]) max_overlap_ratio[i] = ratio;
          }
        }
      }
    }
  }
}

}  // namespace cakeflow::kernels
