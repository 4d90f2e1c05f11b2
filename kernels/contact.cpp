// kernels/contact.cpp -- particle-particle and particle-wall contact forces (sec. 2.4.2).
//
// Gather form: particle i loops over its neighbour list and the walls and sums the forces and
// torques acting on itself (Eqs. 2.32, 2.33). It is the only writer of f[i], t[i] and of its own
// history slots, so no atomics or colours are needed. A pair is always evaluated in canonical
// orientation (lower id = a), so i and j compute bitwise identical forces (antisymmetric) and keep
// bitwise identical copies of the shared tangential history (Eq. 2.48).
#include <cmath>

#include "contact_law.hpp"
#include "cakeflow/kernels.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

inline double min_image(double d, const Box& box, int axis)
{
  if (box.periodic[axis]) d -= box.len[axis] * std::nearbyint(d / box.len[axis]);
  return d;
}

// History lookup: the stored tangential displacement of i's contact with `partner`, or zero.
inline void find_history(const HistoryView& h, Index i, Id partner, double& sx, double& sy,
                         double& sz)
{
  const Index base = i * h.cap;
  const int m = h.cur_n[i];
  for (int s = 0; s < m; ++s)
    if (h.cur_id[base + s] == partner) {
      sx = h.cur_sx[base + s];
      sy = h.cur_sy[base + s];
      sz = h.cur_sz[base + s];
      return;
    }
  sx = sy = sz = 0.0;
}

}  // namespace
CAKEFLOW_KERNEL_END

void contact_forces(const ParticleView& p, const HistoryView& h, const NeighborView& nl,
                    const Box& box, const WallSet& walls, const ContactTable& tab, double dt)
{
  const Index n = p.n;
  CAKEFLOW_PARALLEL_FOR
  for (Index i = 0; i < n; ++i) {
    const Id idi = p.id[i];
    double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
    int slots = 0;
    const Index base = i * h.cap;

    // Particle-particle contacts (Eqs. 2.36-2.56).
    for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const Index j = nl.j[k];
      const bool i_is_a = idi < p.id[j];
      const Index a = i_is_a ? i : j, b = i_is_a ? j : i;
      const double dx = min_image(p.x[a] - p.x[b], box, 0);
      const double dy = min_image(p.y[a] - p.y[b], box, 1);
      const double dz = min_image(p.z[a] - p.z[b], box, 2);
      const double ra = p.radius[a], rb = p.radius[b];
      const double rsum = ra + rb;
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= rsum * rsum) continue;
      const double dist = std::sqrt(r2);
      const double inv = 1.0 / dist;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;   // Eq. 2.42 (b -> a)
      const double delta = rsum - dist;                           // Eq. 2.36
      const double r_eff = ra * rb / rsum;                        // Eq. 2.41
      const double m_eff = p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]);  // Eq. 2.44
      // Surface velocity of a relative to b at the contact point: v_a - v_b - (R_a w_a + R_b w_b) x n.
      const double wsx = ra * p.wx[a] + rb * p.wx[b];
      const double wsy = ra * p.wy[a] + rb * p.wy[b];
      const double wsz = ra * p.wz[a] + rb * p.wz[b];
      const double vrx = p.vx[a] - p.vx[b] - (wsy * nz - wsz * ny);
      const double vry = p.vy[a] - p.vy[b] - (wsz * nx - wsx * nz);
      const double vrz = p.vz[a] - p.vz[b] - (wsx * ny - wsy * nx);
      const Id partner = p.id[j];
      double sx, sy, sz;
      find_history(h, i, partner, sx, sy, sz);
      const PairForce pf = hertz_mindlin(tab.at(p.species[a], p.species[b]), nx, ny, nz, delta,
                                         r_eff, m_eff, ra, rb, vrx, vry, vrz, p.wx[a] - p.wx[b],
                                         p.wy[a] - p.wy[b], p.wz[a] - p.wz[b], dt, sx, sy, sz);
      if (i_is_a) {
        fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
        txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
      } else {
        fxi -= pf.fx; fyi -= pf.fy; fzi -= pf.fz;
        txi += pf.tbx; tyi += pf.tby; tzi += pf.tbz;
      }
      if (slots < h.cap) {
        h.next_id[base + slots] = partner;
        h.next_sx[base + slots] = sx;
        h.next_sy[base + slots] = sy;
        h.next_sz[base + slots] = sz;
        ++slots;
      } else {
        h.overflow[i] = 1;
      }
    }

    // Particle-wall contacts: same law, the wall's own material pair, R* = R_i, m* = m_i.
    const double ri = p.radius[i];
    for (int w = 0; w < walls.n; ++w) {
      const double nx = walls.nx[w], ny = walls.ny[w], nz = walls.nz[w];
      const double dist =
          (p.x[i] - walls.ox[w]) * nx + (p.y[i] - walls.oy[w]) * ny + (p.z[i] - walls.oz[w]) * nz;
      const double delta = ri - dist;
      if (delta <= 0.0) continue;
      const double wsx = ri * p.wx[i], wsy = ri * p.wy[i], wsz = ri * p.wz[i];
      const double vrx = p.vx[i] - (wsy * nz - wsz * ny);
      const double vry = p.vy[i] - (wsz * nx - wsx * nz);
      const double vrz = p.vz[i] - (wsx * ny - wsy * nx);
      const Id partner = wall_partner_id(w);
      double sx, sy, sz;
      find_history(h, i, partner, sx, sy, sz);
      const PairForce pf =
          hertz_mindlin(tab.at(p.species[i], walls.material[w]), nx, ny, nz, delta, ri, p.mass[i],
                        ri, 0.0, vrx, vry, vrz, p.wx[i], p.wy[i], p.wz[i], dt, sx, sy, sz);
      fxi += pf.fx; fyi += pf.fy; fzi += pf.fz;
      txi += pf.tax; tyi += pf.tay; tzi += pf.taz;
      if (slots < h.cap) {
        h.next_id[base + slots] = partner;
        h.next_sx[base + slots] = sx;
        h.next_sy[base + slots] = sy;
        h.next_sz[base + slots] = sz;
        ++slots;
      } else {
        h.overflow[i] = 1;
      }
    }

    h.next_n[i] = slots;
    p.fx[i] = fxi; p.fy[i] = fyi; p.fz[i] = fzi;
    p.tx[i] = txi; p.ty[i] = tyi; p.tz[i] = tzi;
  }
}

void contact_stats(const ParticleView& p, const NeighborView& nl, const Box& box,
                   const WallSet& walls, int* coordination, double* max_overlap_ratio)
{
  const Index n = p.n;
  CAKEFLOW_PARALLEL_FOR
  for (Index i = 0; i < n; ++i) {
    int c = 0;
    double worst = 0.0;
    const double ri = p.radius[i];
    for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const Index j = nl.j[k];
      const double dx = min_image(p.x[i] - p.x[j], box, 0);
      const double dy = min_image(p.y[i] - p.y[j], box, 1);
      const double dz = min_image(p.z[i] - p.z[j], box, 2);
      const double rsum = ri + p.radius[j];
      const double delta = rsum - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (delta <= 0.0) continue;
      ++c;
      const double dmin = 2.0 * (ri < p.radius[j] ? ri : p.radius[j]);
      worst = delta / dmin > worst ? delta / dmin : worst;
    }
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] +
                          (p.y[i] - walls.oy[w]) * walls.ny[w] + (p.z[i] - walls.oz[w]) * walls.nz[w];
      const double delta = ri - dist;
      if (delta > 0.0) worst = delta / (2.0 * ri) > worst ? delta / (2.0 * ri) : worst;
    }
    coordination[i] = c;
    max_overlap_ratio[i] = worst;
  }
}

}  // namespace cakeflow::kernels
