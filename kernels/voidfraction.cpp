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

// Distinct neighbour offsets along a periodic axis of n cells: {-1, 0, 1}, or fewer when the wrap
// would visit a cell twice.
inline int offsets(int n, int* o)
{
  if (n >= 3) {
    o[0] = -1;
    o[1] = 0;
    o[2] = 1;
    return 3;
  }
  o[0] = 0;
  o[1] = 1;
  return n;  // n = 2: {0, 1}; n = 1: {0}
}

// Calls f(particle) for the particles of cell c's 3 x 3 x 3 neighbourhood, in a fixed order.
template <class F>
inline void for_neighbourhood(const FluidGrid& g, CellParticles s, Index c, F f)
{
  const int i = static_cast<int>(c % g.nx), j = static_cast<int>((c / g.nx) % g.ny),
            k = static_cast<int>(c / (static_cast<Index>(g.nx) * g.ny));
  int ox[3], oy[3], oz[3];
  const int nox = offsets(g.nx, ox), noy = offsets(g.ny, oy);
  int noz;
  if (g.periodic_z()) {
    noz = offsets(g.nz, oz);
  } else {
    noz = 0;
    for (int d = -1; d <= 1; ++d)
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
                    double* solid, double* solid_big, double* mass, double* mass_over_d)
{
  parallel_for(g.ncell(), [=](Index c) {
    double vs = 0.0, vb = 0.0, m = 0.0, md = 0.0;
    for_neighbourhood(g, s, c, [&](Index i) {
      const double r = p.radius[i];
      int inside = 0;
      for (int q = 0; q < kDividedPoints; ++q) {
        double ox, oy, oz;
        divided_point(q, r, ox, oy, oz);
        if (point_cell(g, p.x[i] + ox, p.y[i] + oy, p.z[i] + oz) == c) ++inside;
      }
      if (inside == 0) return;
      // Eq. 2.71: phi_i V_pi with phi_i = (points inside) / 29.
      const double phi = static_cast<double>(inside) / kDividedPoints;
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
                  CellParticles s, double* beta, double* beta_vx, double* beta_vy, double* beta_vz)
{
  parallel_for(g.ncell(), [=](Index c) {
    double b = 0.0, bx = 0.0, by = 0.0, bz = 0.0;
    for_neighbourhood(g, s, c, [&](Index i) {
      const double r = p.radius[i];
      int inside = 0;
      for (int q = 0; q < kDividedPoints; ++q) {
        double ox, oy, oz;
        divided_point(q, r, ox, oy, oz);
        if (point_cell(g, p.x[i] + ox, p.y[i] + oy, p.z[i] + oz) == c) ++inside;
      }
      if (inside == 0) return;
      const double w = pf.beta[p.id[i]] * static_cast<double>(inside) / kDividedPoints;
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

void sample_fluid(const ParticleView& p, const FluidGrid& g, const double* cux, const double* cuy,
                  const double* cuz, const double* eps, const double* dmean, const double* gpx,
                  const double* gpy, const double* gpz, const ParticleFluidView& pf)
{
  parallel_for(p.n, [=](Index i) {
    const double r = p.radius[i];
    double ux = 0, uy = 0, uz = 0, e = 0, dm = 0, gx = 0, gy = 0, gz = 0;
    for (int q = 0; q < kDividedPoints; ++q) {
      double ox, oy, oz;
      divided_point(q, r, ox, oy, oz);
      const Index c = point_cell(g, p.x[i] + ox, p.y[i] + oy, p.z[i] + oz);
      ux += cux[c];
      uy += cuy[c];
      uz += cuz[c];
      e += eps[c];
      dm += dmean[c];
      gx += gpx[c];
      gy += gpy[c];
      gz += gpz[c];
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
