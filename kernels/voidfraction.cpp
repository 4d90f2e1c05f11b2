// kernels/voidfraction.cpp -- the divided void-fraction method (sec. 2.6, Eqs. 2.71-2.73) and its
// adjoint, the sampling of cell fields at the particles. Gather formulation: a cell sums what the
// particles of its 3 x 3 x 3 neighbourhood deposit into it; one writer per cell, fixed order.
#include <cmath>

#include "cakeflow/coupling_kernels.hpp"

namespace cakeflow::kernels {
namespace {

CAKEFLOW_KERNEL_BEGIN

// Unit directions of the 14 points of each shell: 6 axes and 8 body diagonals (sec. 2.6.2).
inline void divided_point(int q, double r, double& ox, double& oy, double& oz)
{
  if (q == 0) {
    ox = oy = oz = 0.0;
    return;
  }
  const int s = (q - 1) / 14, m = (q - 1) % 14;
  const double rad = (s == 0 ? 0.62761 : 0.90853) * r;
  if (m < 6) {
    const int axis = m / 2;
    const double sgn = (m % 2) ? -1.0 : 1.0;
    ox = axis == 0 ? sgn * rad : 0.0;
    oy = axis == 1 ? sgn * rad : 0.0;
    oz = axis == 2 ? sgn * rad : 0.0;
    return;
  }
  const int d = m - 6;  // 0..7: corners of the cube
  const double c = rad * 0.57735026918962576;  // 1/sqrt(3)
  ox = (d & 1) ? -c : c;
  oy = (d & 2) ? -c : c;
  oz = (d & 4) ? -c : c;
}

// Cell of a point: x and y wrap periodically, z is clamped into the grid (a point of a particle
// that overlaps the wall stays in the boundary cell).
inline Index point_cell(const FluidGrid& g, double x, double y, double z)
{
  int i = static_cast<int>(std::floor((x - g.lo[0]) / g.h[0]));
  int j = static_cast<int>(std::floor((y - g.lo[1]) / g.h[1]));
  int k = static_cast<int>(std::floor((z - g.lo[2]) / g.h[2]));
  i %= g.nx;
  if (i < 0) i += g.nx;
  j %= g.ny;
  if (j < 0) j += g.ny;
  if (g.periodic_z()) {
    k %= g.nz;
    if (k < 0) k += g.nz;
  } else {
    k = k < 0 ? 0 : (k >= g.nz ? g.nz - 1 : k);
  }
  return g.cell(i, j, k);
}

// Linear (cloud-in-cell) weights of a point along one axis: the two nearest cell centres a and
// a + 1 (wrapped along periodic axes) with weights 1 - f and f; along a non-periodic z the point is
// clamped between the first and last centres, so every point's weights sum to one.
inline void tent(double x, double lo, double h, int n, bool periodic, int& a, int& b, double& f)
{
  double s = (x - lo) / h - 0.5;
  if (!periodic) {
    if (n == 1) {
      a = b = 0;
      f = 0.0;
      return;
    }
    s = s < 0.0 ? 0.0 : (s > n - 1 ? n - 1 : s);
    a = static_cast<int>(std::floor(s));
    if (a > n - 2) a = n - 2;
    f = s - a;
    b = a + 1;
    return;
  }
  a = static_cast<int>(std::floor(s));
  f = s - a;
  a %= n;
  if (a < 0) a += n;
  b = a + 1 == n ? 0 : a + 1;
}

// Weight of a point in cell (i, j, k): nearest-cell (0 or 1) or the product of the tents.
inline double point_weight(const FluidGrid& g, bool linear, double x, double y, double z, int i,
                           int j, int k, Index c)
{
  if (!linear) return point_cell(g, x, y, z) == c ? 1.0 : 0.0;
  int a, b;
  double f;
  tent(x, g.lo[0], g.h[0], g.nx, true, a, b, f);
  const double wx = (a == i ? 1.0 - f : 0.0) + (b == i ? f : 0.0);
  if (wx == 0.0) return 0.0;
  tent(y, g.lo[1], g.h[1], g.ny, true, a, b, f);
  const double wy = (a == j ? 1.0 - f : 0.0) + (b == j ? f : 0.0);
  if (wy == 0.0) return 0.0;
  tent(z, g.lo[2], g.h[2], g.nz, g.periodic_z(), a, b, f);
  const double wz = (a == k ? 1.0 - f : 0.0) + (b == k ? f : 0.0);
  return wx * wy * wz;
}

// False when no point of a sphere (all within 0.90853 r of its centre) can carry weight in cell
// (i, j, k): a cheap rejection before the 29 points are visited. Nearest-cell weights need the point
// inside the cell (half-width h/2), linear weights within one h of the cell centre.
inline bool may_touch(const FluidGrid& g, bool linear, double x, double y, double z, double r, int i,
                      int j, int k)
{
  const double reach = 0.90853 * r;
  const double pos[3] = {x, y, z};
  const int idx[3] = {i, j, k};
  const int n[3] = {g.nx, g.ny, g.nz};
  for (int a = 0; a < 3; ++a) {
    const double half = linear ? g.h[a] : 0.5 * g.h[a];
    const double centre = g.lo[a] + (idx[a] + 0.5) * g.h[a];
    double dx = pos[a] - centre;
    const bool periodic = a < 2 || g.periodic_z();
    if (periodic) {
      const double len = n[a] * g.h[a];
      dx -= len * std::floor(dx / len + 0.5);
    } else if ((idx[a] == 0 && pos[a] < centre) || (idx[a] == n[a] - 1 && pos[a] > centre)) {
      continue;  // clamped points beyond the boundary centre belong to the boundary cell
    }
    if (std::fabs(dx) >= half + reach) return false;
  }
  return true;
}

// Summed weight in cell c = (i, j, k) of the 29 points of particle n: 29 phi_n (Eq. 2.71).
inline double points_in_cell(const FluidGrid& g, bool linear, const ParticleView& p, Index n, int i,
                             int j, int k, Index c)
{
  const double r = p.radius[n];
  if (!may_touch(g, linear, p.x[n], p.y[n], p.z[n], r, i, j, k)) return 0.0;
  double inside = 0.0;
  for (int q = 0; q < kDividedPoints; ++q) {
    double ox, oy, oz;
    divided_point(q, r, ox, oy, oz);
    inside += point_weight(g, linear, p.x[n] + ox, p.y[n] + oy, p.z[n] + oz, i, j, k, c);
  }
  return inside;
}

// Distinct neighbour offsets along a periodic axis of n cells: {-1, 0, 1}, or fewer when the wrap
// would visit a cell twice.
inline int offsets(int n, int reach, int* o)
{
  // -reach .. reach, without visiting a cell twice when the axis is short.
  const int m = 2 * reach + 1 < n ? 2 * reach + 1 : n;
  for (int t = 0; t < m; ++t) o[t] = t - (m - 1) / 2;
  return m;
}

// Calls f(particle) for the particles of cell c's 3 x 3 x 3 neighbourhood, in a fixed order.
template <class F>
inline void for_neighbourhood(const FluidGrid& g, CellParticles s, Index c, int reach, F f)
{
  const int i = static_cast<int>(c % g.nx), j = static_cast<int>((c / g.nx) % g.ny),
            k = static_cast<int>(c / (static_cast<Index>(g.nx) * g.ny));
  int ox[5], oy[5], oz[5];
  const int nox = offsets(g.nx, reach, ox), noy = offsets(g.ny, reach, oy);
  int noz;
  if (g.periodic_z()) {
    noz = offsets(g.nz, reach, oz);
  } else {
    noz = 0;
    for (int d = -reach; d <= reach; ++d)
      if (k + d >= 0 && k + d < g.nz) oz[noz++] = d;
  }
  for (int a = 0; a < noz; ++a) {
    const int kk = g.periodic_z() ? (k + oz[a] + g.nz) % g.nz : k + oz[a];
    for (int b = 0; b < noy; ++b) {
      const int jj = (j + oy[b] + g.ny) % g.ny;
      for (int e = 0; e < nox; ++e) {
        const int ii = (i + ox[e] + g.nx) % g.nx;
        const Index nc = g.cell(ii, jj, kk);
        for (Index t = s.cell_start[nc]; t < s.cell_start[nc + 1]; ++t) f(s.order[t]);
      }
    }
  }
}

CAKEFLOW_KERNEL_END

constexpr double kPi = 3.14159265358979323846;

}  // namespace

void deposit_volume(const ParticleView& p, const FluidGrid& g, CellParticles s, int big_species,
                    bool linear, double* solid, double* solid_big, double* mass, double* mass_over_d)
{
  parallel_for(g.ncell(), [=](Index c) {
    const int ci = static_cast<int>(c % g.nx), cj = static_cast<int>((c / g.nx) % g.ny),
              ck = static_cast<int>(c / (static_cast<Index>(g.nx) * g.ny));
    double vs = 0.0, vb = 0.0, m = 0.0, md = 0.0;
    for_neighbourhood(g, s, c, linear ? 2 : 1, [&](Index i) {
      const double inside = points_in_cell(g, linear, p, i, ci, cj, ck, c);
      if (inside == 0.0) return;
      // Eq. 2.71: phi_i V_pi with phi_i = (weight of the points in the cell) / 29.
      const double r = p.radius[i];
      const double phi = inside / kDividedPoints;
      const double v = 4.0 / 3.0 * kPi * r * r * r * phi;
      vs += v;
      if (p.species[i] == big_species) vb += v;  // Eq. 2.72: the biggest size alone
      m += p.mass[i] * phi;
      md += p.mass[i] * phi / (2.0 * r);
    });
    solid[c] = vs;
    solid_big[c] = vb;
    mass[c] = m;
    mass_over_d[c] = md;
  });
}

void deposit_drag(const ParticleView& p, const ParticleFluidView& pf, const FluidGrid& g,
                  CellParticles s, bool linear, double* beta, double* beta_vx, double* beta_vy,
                  double* beta_vz)
{
  parallel_for(g.ncell(), [=](Index c) {
    const int ci = static_cast<int>(c % g.nx), cj = static_cast<int>((c / g.nx) % g.ny),
              ck = static_cast<int>(c / (static_cast<Index>(g.nx) * g.ny));
    double b = 0.0, bx = 0.0, by = 0.0, bz = 0.0;
    for_neighbourhood(g, s, c, linear ? 2 : 1, [&](Index i) {
      const double inside = points_in_cell(g, linear, p, i, ci, cj, ck, c);
      if (inside == 0.0) return;
      const double w = pf.beta[p.id[i]] * inside / kDividedPoints;
      b += w;
      bx += w * p.vx[i];
      by += w * p.vy[i];
      bz += w * p.vz[i];
    });
    beta[c] = b;
    beta_vx[c] = bx;
    beta_vy[c] = by;
    beta_vz[c] = bz;
  });
}

void sample_fluid(const ParticleView& p, const FluidGrid& g, bool linear, const double* cux,
                  const double* cuy, const double* cuz, const double* eps, const double* dmean,
                  const double* gpx, const double* gpy, const double* gpz,
                  const ParticleFluidView& pf)
{
  parallel_for(p.n, [=](Index i) {
    const double r = p.radius[i];
    double ux = 0, uy = 0, uz = 0, e = 0, dm = 0, gx = 0, gy = 0, gz = 0;
    auto add = [&](Index c, double w) {
      ux += w * cux[c];
      uy += w * cuy[c];
      uz += w * cuz[c];
      e += w * eps[c];
      dm += w * dmean[c];
      gx += w * gpx[c];
      gy += w * gpy[c];
      gz += w * gpz[c];
    };
    for (int q = 0; q < kDividedPoints; ++q) {
      double ox, oy, oz;
      divided_point(q, r, ox, oy, oz);
      const double x = p.x[i] + ox, y = p.y[i] + oy, z = p.z[i] + oz;
      if (!linear) {
        add(point_cell(g, x, y, z), 1.0);
        continue;
      }
      int ax, bx, ay, by, az, bz;
      double fx, fy, fz;
      tent(x, g.lo[0], g.h[0], g.nx, true, ax, bx, fx);
      tent(y, g.lo[1], g.h[1], g.ny, true, ay, by, fy);
      tent(z, g.lo[2], g.h[2], g.nz, g.periodic_z(), az, bz, fz);
      const int ii[2] = {ax, bx}, jj[2] = {ay, by}, kk[2] = {az, bz};
      const double wi[2] = {1.0 - fx, fx}, wj[2] = {1.0 - fy, fy}, wk[2] = {1.0 - fz, fz};
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          for (int d = 0; d < 2; ++d) add(g.cell(ii[a], jj[b], kk[d]), wi[a] * wj[b] * wk[d]);
    }
    const double w = 1.0 / kDividedPoints;
    const Id id = p.id[i];
    pf.ux[id] = ux * w;
    pf.uy[id] = uy * w;
    pf.uz[id] = uz * w;
    pf.eps[id] = e * w;
    pf.dmean[id] = dm * w;
    // Eqs. 2.8-2.9 (Model A): -V_p grad p (Archimedes and fluid acceleration) + V_p div tau.
    const double vp = 4.0 / 3.0 * kPi * r * r * r;
    pf.fx[id] = -vp * gx * w;
    pf.fy[id] = -vp * gy * w;
    pf.fz[id] = -vp * gz * w;
  });
}

}  // namespace cakeflow::kernels
