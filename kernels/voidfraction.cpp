// kernels/voidfraction.cpp -- the divided void-fraction method (sec. 2.6, Eqs. 2.71-2.73) and its
// adjoint, the sampling of cell fields at the particles, with the cell-centred fields it samples
// (cell_fields: velocity and grad p - div tau, Eqs. 2.8-2.9). Scatter formulation over coloured blocks of
// cells: every particle visits its 29 points once and adds their weights to the cells they fall in;
// blocks of one colour are far enough apart that no two write the same cell, so a colour runs in
// parallel without atomics, and every cell sums its contributions in one fixed order (colour,
// block, cell, particle in cell order, point) whatever the number of threads.
#include <cmath>

#include "cakeflow/coupling_kernels.hpp"
#include "cakeflow/laws/sphere.hpp"
#include "fluid_stencil.hpp"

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
  const int d = m - 6;                         // 0..7: corners of the cube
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

// The cells and weights of point q of the 29 of a sphere at (x, y, z) of radius r: its one cell
// (weight 1; returns 1) or its 8 nearest cell centres (trilinear weights summing to 1; returns 8),
// in the order every kernel adds them. Plain outputs, no callback: a kernel body keeps its sums in
// locals and loops over these (no lambda capturing a local by reference runs on a device;
// docs/architecture.md, "Offload").
inline int point_weights(const FluidGrid& g, bool linear, double x, double y, double z, double r,
                         int q, Index cells[8], double wts[8])
{
  double ox, oy, oz;
  divided_point(q, r, ox, oy, oz);
  const double px = x + ox, py = y + oy, pz = z + oz;
  if (!linear) {
    cells[0] = point_cell(g, px, py, pz);
    wts[0] = 1.0;
    return 1;
  }
  int ax, bx, ay, by, az, bz;
  double fx, fy, fz;
  tent(px, g.lo[0], g.h[0], g.nx, true, ax, bx, fx);
  tent(py, g.lo[1], g.h[1], g.ny, true, ay, by, fy);
  tent(pz, g.lo[2], g.h[2], g.nz, g.periodic_z(), az, bz, fz);
  const int ii[2] = {ax, bx}, jj[2] = {ay, by}, kk[2] = {az, bz};
  const double wi[2] = {1.0 - fx, fx}, wj[2] = {1.0 - fy, fy}, wk[2] = {1.0 - fz, fz};
  int m = 0;
  for (int c = 0; c < 2; ++c)
    for (int b = 0; b < 2; ++b)
      for (int a = 0; a < 2; ++a, ++m) {
        cells[m] = g.cell(ii[a], jj[b], kk[c]);
        wts[m] = wi[a] * wj[b] * wk[c];
      }
  return m;
}

// Unwrapped index of the cell (linear: of the lower of the two centres) a point's weight starts
// at along one axis, and its weight split f, as tent() / point_cell() assign them but without the
// periodic wrap: a particle's own points then fall in a 4-cell window from that of its centre.
inline int unwrapped_start(double x, double lo, double h, int n, bool periodic, bool linear,
                           double& f)
{
  double s = (x - lo) / h - (linear ? 0.5 : 0.0);
  f = 0.0;
  if (!periodic) {
    if (!linear) {
      const int k = static_cast<int>(std::floor(s));
      return k < 0 ? 0 : (k >= n ? n - 1 : k);
    }
    if (n == 1) return 0;
    s = s < 0.0 ? 0.0 : (s > n - 1 ? n - 1 : s);
    int a = static_cast<int>(std::floor(s));
    if (a > n - 2) a = n - 2;
    f = s - a;
    return a;
  }
  const int a = static_cast<int>(std::floor(s));
  if (linear) f = s - a;
  return a;
}

// The particle's own solid fraction in what it samples: the mean over its 29 points of the solid
// fraction its own deposition puts in their cells, V_p / (29^2 V_cell) sum_c W_c^2 with W_c the
// sum of its points' weights in cell c (a 4 x 4 x 4 window of cells around it holds them all, as
// R < h; deposition_reach).
inline double own_solid_fraction(const FluidGrid& g, bool linear, double x, double y, double z,
                                 double r)
{
  double W[64];
  for (double& w : W) w = 0.0;
  double f0;
  const int bi = unwrapped_start(x, g.lo[0], g.h[0], g.nx, true, linear, f0) - 1;
  const int bj = unwrapped_start(y, g.lo[1], g.h[1], g.ny, true, linear, f0) - 1;
  const int bk = unwrapped_start(z, g.lo[2], g.h[2], g.nz, g.periodic_z(), linear, f0) - 1;
  for (int q = 0; q < kDividedPoints; ++q) {
    double ox, oy, oz, fx, fy, fz;
    divided_point(q, r, ox, oy, oz);
    const int a = unwrapped_start(x + ox, g.lo[0], g.h[0], g.nx, true, linear, fx) - bi;
    const int b = unwrapped_start(y + oy, g.lo[1], g.h[1], g.ny, true, linear, fy) - bj;
    const int c = unwrapped_start(z + oz, g.lo[2], g.h[2], g.nz, g.periodic_z(), linear, fz) - bk;
    const int m = linear ? 2 : 1;
    for (int kc = 0; kc < m; ++kc)
      for (int jb = 0; jb < m; ++jb)
        for (int ia = 0; ia < m; ++ia) {
          const int ii = a + ia, jj = b + jb, kk = c + kc;
          if (ii < 0 || ii > 3 || jj < 0 || jj > 3 || kk < 0 || kk > 3) continue;
          const double w = (ia ? fx : (linear ? 1.0 - fx : 1.0)) *
                           (jb ? fy : (linear ? 1.0 - fy : 1.0)) *
                           (kc ? fz : (linear ? 1.0 - fz : 1.0));
          W[ii + 4 * (jj + 4 * kk)] += w;
        }
  }
  double s2 = 0.0;
  for (double w : W) s2 += w * w;
  return sphere_volume(r) * s2 / (double(kDividedPoints) * kDividedPoints * g.volume());
}

// The self-overlap of a particle's 29-point weights along each axis: O_d = sum_n W_d(n)^2, W_d(n)
// the share of its points' weight on the n-th cell centre along d (1 at a cell centre with R -> 0,
// 1/2 on a face with linear weights). The self-induced velocity of the grid depends on them
// (kSelfInduced*).
inline void axis_overlaps(const FluidGrid& g, bool linear, double x, double y, double z, double r,
                          double O[3])
{
  const double c[3] = {x, y, z};
  for (int d = 0; d < 3; ++d) {
    double W[4] = {0.0, 0.0, 0.0, 0.0}, f0;
    const bool per = d < 2 || g.periodic_z();
    const int n = d == 0 ? g.nx : (d == 1 ? g.ny : g.nz);
    const int base = unwrapped_start(c[d], g.lo[d], g.h[d], n, per, linear, f0) - 1;
    for (int q = 0; q < kDividedPoints; ++q) {
      double o[3], f;
      divided_point(q, r, o[0], o[1], o[2]);
      const int a = unwrapped_start(c[d] + o[d], g.lo[d], g.h[d], n, per, linear, f) - base;
      if (a >= 0 && a <= 3) W[a] += linear ? 1.0 - f : 1.0;
      if (linear && a + 1 >= 0 && a + 1 <= 3) W[a + 1] += f;
    }
    O[d] = 0.0;
    for (double w : W) O[d] += w * w / (double(kDividedPoints) * kDividedPoints);
  }
}

// Colour blocks along one axis of n cells. A particle writes only cells within `reach` of its own
// cell (with the wrap on a periodic axis), so blocks of at least 2 reach cells whose colours
// alternate keep same-coloured blocks one whole block apart: their write ranges cannot meet.
// On a periodic axis with an odd number of blocks the last block borders block 0 across the wrap
// and gets a third colour; one block only (a short axis) means no concurrency along that axis.
struct AxisBlocks {
  int n = 1, nb = 1, colors = 1;
  bool third = false;
  AxisBlocks(int cells, int reach, bool periodic) : n(cells)
  {
    nb = cells / (2 * reach);
    if (nb < 1) nb = 1;
    third = periodic && nb > 1 && nb % 2 == 1;
    colors = nb == 1 ? 1 : (third ? 3 : 2);
  }
  int count(int colour) const
  {
    if (colors == 1) return nb;
    if (third) return colour == 2 ? 1 : (nb - 1) / 2;
    return colour == 0 ? (nb + 1) / 2 : nb / 2;
  }
  int block(int colour, int t) const { return colour == 2 ? nb - 1 : 2 * t + colour; }
  // Blocks cover [start(b), start(b + 1)); every block has at least 2 reach cells.
  int start(int b) const { return static_cast<int>(static_cast<long>(b) * n / nb); }
};

// Cells a particle's points can reach from the cell of its centre along an axis of spacing h:
// nearest-cell points lie within 0.90853 r_max; linear weights add the half cell of the tent.
inline int deposition_reach(double r_max, double h, bool linear)
{
  const double rho = 0.90853 * r_max / h;
  return 1 + static_cast<int>(std::floor(linear ? rho + 0.5 : rho));
}

CAKEFLOW_KERNEL_END

// Calls f(particle) for every particle of the cell-sorted list s, colour by colour; the blocks of one
// colour run in parallel, each visiting its cells and their particles in order.
template <class F>
void for_particles_coloured(const ParticleView& p, const FluidGrid& g, CellParticles s, bool linear,
                            F f)
{
  double r_max = s.r_max;  // the host's copy of the radii, when not given
  if (!(r_max > 0.0))
    for (Index i = 0; i < p.n; ++i) r_max = p.radius[i] > r_max ? p.radius[i] : r_max;
  const AxisBlocks bx(g.nx, deposition_reach(r_max, g.h[0], linear), true);
  const AxisBlocks by(g.ny, deposition_reach(r_max, g.h[1], linear), true);
  const AxisBlocks bz(g.nz, deposition_reach(r_max, g.h[2], linear), g.periodic_z());
  for (int cz = 0; cz < bz.colors; ++cz)
    for (int cy = 0; cy < by.colors; ++cy)
      for (int cx = 0; cx < bx.colors; ++cx) {
        const Index mx = bx.count(cx), my = by.count(cy), mz = bz.count(cz);
        parallel_for(mx * my * mz, [=](Index t) {
          const int ib = bx.block(cx, static_cast<int>(t % mx));
          const int jb = by.block(cy, static_cast<int>((t / mx) % my));
          const int kb = bz.block(cz, static_cast<int>(t / (mx * my)));
          for (int k = bz.start(kb); k < bz.start(kb + 1); ++k)
            for (int j = by.start(jb); j < by.start(jb + 1); ++j)
              for (int i = bx.start(ib); i < bx.start(ib + 1); ++i) {
                const Index c = g.cell(i, j, k);
                for (Index u = s.cell_start[c]; u < s.cell_start[c + 1]; ++u) f(s.order[u]);
              }
        });
      }
}

void zero(Index n, double* a, double* b, double* c, double* d)
{
  parallel_for(n, [=](Index i) { a[i] = b[i] = c[i] = d[i] = 0.0; });
}

void zero(Index n, double* a, double* b, double* c)
{
  parallel_for(n, [=](Index i) { a[i] = b[i] = c[i] = 0.0; });
}

}  // namespace

void particle_cells(const ParticleView& p, const FluidGrid& g, int* cell_of)
{
  parallel_for(p.n, [=](Index i) {
    int ci = static_cast<int>(std::floor((p.x[i] - g.lo[0]) / g.h[0]));
    int cj = static_cast<int>(std::floor((p.y[i] - g.lo[1]) / g.h[1]));
    int ck = static_cast<int>(std::floor((p.z[i] - g.lo[2]) / g.h[2]));
    ci = ci < 0 ? 0 : (ci > g.nx - 1 ? g.nx - 1 : ci);
    cj = cj < 0 ? 0 : (cj > g.ny - 1 ? g.ny - 1 : cj);
    ck = ck < 0 ? 0 : (ck > g.nz - 1 ? g.nz - 1 : ck);
    cell_of[i] = static_cast<int>(g.cell(ci, cj, ck));
  });
}

void void_fraction_cells(const FluidGrid& g, double eps_min, bool first, const double* solid,
                         const double* mass, const double* mass_over_d, double* eps,
                         double* eps_old, double* dmean)
{
  const double vcell = g.volume();
  parallel_for(g.ncell(), [=](Index c) {
    const double e0 = 1.0 - solid[c] / vcell;
    const double e = e0 < eps_min ? eps_min : e0;
    eps_old[c] = first ? e : eps[c];
    eps[c] = e;
    dmean[c] = mass_over_d[c] > 0.0 ? mass[c] / mass_over_d[c] : 0.0;
  });
}

void cell_drag_fields(const FluidGrid& g, const double* beta_sum, const double* beta_vx,
                      const double* beta_vy, const double* beta_vz, double* beta, double* upx,
                      double* upy, double* upz)
{
  const double vcell = g.volume();
  parallel_for(g.ncell(), [=](Index c) {
    const double b = beta_sum[c];
    beta[c] = b / vcell;
    upx[c] = b > 0.0 ? beta_vx[c] / b : 0.0;
    upy[c] = b > 0.0 ? beta_vy[c] / b : 0.0;
    upz[c] = b > 0.0 ? beta_vz[c] / b : 0.0;
  });
}

void deposit_volume(const ParticleView& p, const FluidGrid& g, CellParticles s, bool linear,
                    double* solid, double* mass, double* mass_over_d, const double* volume,
                    const double* pmass)
{
  zero(g.ncell(), solid, mass, mass_over_d);
  for_particles_coloured(p, g, s, linear, [=](Index i) {
    // Eq. 2.71: each point carries V_p / 29 (and m / 29, m / (29 d) for Eqs. 2.15-2.16).
    const double r = p.radius[i];
    const Id id = p.id[i];
    const double v = (volume ? volume[id] : sphere_volume(r)) / kDividedPoints;
    const double m = (pmass ? pmass[id] : p.mass[i]) / kDividedPoints, md = m / (2.0 * r);
    for (int q = 0; q < kDividedPoints; ++q) {
      Index cells[8];
      double wts[8];
      const int nw = point_weights(g, linear, p.x[i], p.y[i], p.z[i], r, q, cells, wts);
      for (int k = 0; k < nw; ++k) {
        const Index c = cells[k];
        const double w = wts[k];
        solid[c] += v * w;
        mass[c] += m * w;
        mass_over_d[c] += md * w;
      }
    }
  });
}

void deposit_drag(const ParticleView& p, const ParticleFluidView& pf, const FluidGrid& g,
                  CellParticles s, bool linear, double* beta, double* beta_vx, double* beta_vy,
                  double* beta_vz, const double* dux, const double* duy, const double* duz)
{
  zero(g.ncell(), beta, beta_vx, beta_vy, beta_vz);
  for_particles_coloured(p, g, s, linear, [=](Index i) {
    const Id id = p.id[i];
    const double b = pf.beta[id] / kDividedPoints;
    // the reaction to beta (u + delta - v): the fluid sees the particle at v - delta
    const double vx = p.vx[i] - (dux ? dux[id] : 0.0), vy = p.vy[i] - (duy ? duy[id] : 0.0),
                 vz = p.vz[i] - (duz ? duz[id] : 0.0);
    for (int q = 0; q < kDividedPoints; ++q) {
      Index cells[8];
      double wts[8];
      const int nw = point_weights(g, linear, p.x[i], p.y[i], p.z[i], p.radius[i], q, cells, wts);
      for (int k = 0; k < nw; ++k) {
        const Index c = cells[k];
        const double w = wts[k];
        beta[c] += b * w;
        beta_vx[c] += b * w * vx;
        beta_vy[c] += b * w * vy;
        beta_vz[c] += b * w * vz;
      }
    }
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
    for (int q = 0; q < kDividedPoints; ++q) {
      Index cells[8];
      double wts[8];
      const int nw = point_weights(g, linear, p.x[i], p.y[i], p.z[i], r, q, cells, wts);
      for (int k = 0; k < nw; ++k) {
        const Index c = cells[k];
        const double w = wts[k];
        ux += w * cux[c];
        uy += w * cuy[c];
        uz += w * cuz[c];
        e += w * eps[c];
        dm += w * dmean[c];
        gx += w * gpx[c];
        gy += w * gpy[c];
        gz += w * gpz[c];
      }
    }
    const double w = 1.0 / kDividedPoints;
    const Id id = p.id[i];
    pf.ux[id] = ux * w;
    pf.uy[id] = uy * w;
    pf.uz[id] = uz * w;
    pf.eps[id] = e * w;
    pf.dmean[id] = dm * w;
    // Eqs. 2.8-2.9 (Model A): -V_p grad p (Archimedes and fluid acceleration) + V_p div tau.
    const double vp = pf.volume ? pf.volume[id] : sphere_volume(r);
    pf.fx[id] = -vp * gx * w;
    pf.fy[id] = -vp * gy * w;
    pf.fz[id] = -vp * gz * w;
  });
}

// The width of the finite-Re reduction 1 / (1 + Re_sigma / 2), Re_sigma = rho |u - v| sigma / mu,
// sigma = kSelfInducedOseen h (docs/physics.md).
constexpr double kSelfInducedOseen = 1.3;

void correct_self_induced(const ParticleView& p, const FluidGrid& g, bool linear,
                          const DragParams& d, const ParticleFluidView& pf, double* dux,
                          double* duy, double* duz, double* deps)
{
  const double h = std::cbrt(g.volume());
  parallel_for(p.n, [=](Index i) {
    const Id id = p.id[i];
    dux[id] = duy[id] = duz[id] = 0.0;
    if (deps) deps[id] = 0.0;
    // dilute weight: 1 for a particle alone in its cells, 0 from kSelfInducedDilute of others' solid
    const double own = own_solid_fraction(g, linear, p.x[i], p.y[i], p.z[i], p.radius[i]);
    const double other = 1.0 - pf.eps[id] - own;
    const double w = other <= 0.0 ? 1.0 : 1.0 - other / kSelfInducedDilute;
    if (!(w > 0.0)) return;
    // The particle's own volume, the same artifact for the void fraction: a point particle's
    // closure is fitted to the eps of the others (its isolated limit is eps -> 1, Eqs. 2.13, 2.31),
    // but its own deposition is sampled back by its own points (phi_own, 0.003 at h/d_p 3), which
    // Beetstra's 1.5 sqrt(1 - eps) near eps = 1 feels as 8 % more drag: a grid artifact of
    // point-particle coupling like the self-induced velocity (Balachandar, Liu and Lakhote 2019;
    // Evrard, Denner and van Wachem 2020, J. Comput. Phys. X 8, discuss the particle's own
    // volume in the void fraction its closure sees; docs/physics.md). The law is evaluated at
    // eps + w phi_own (1 - others alone; unchanged in a bed, w = 0), the fluid keeps the sampled
    // eps in its continuity and takes the reaction of the drag so evaluated (deposit_drag).
    const double shift = w * own < 1.0 - pf.eps[id] ? w * own : 1.0 - pf.eps[id];
    pf.eps[id] += shift;
    if (deps) deps[id] = shift;
    const double b = pf.beta[id];
    if (!(b > 0.0)) return;
    double O[3];
    axis_overlaps(g, linear, p.x[i], p.y[i], p.z[i], p.radius[i], O);
    const double s[3] = {pf.ux[id] - p.vx[i], pf.uy[id] - p.vy[i], pf.uz[id] - p.vz[i]};
    const double slip = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    double* out[3] = {dux, duy, duz};
    for (int a = 0; a < 3; ++a) {
      // the grid's Stokes self-induced velocity of component a per unit force, U F / (mu h)
      const double U = kSelfInducedTransverse * O[(a + 1) % 3] * O[(a + 2) % 3] +
                       kSelfInducedAxial * O[a] + kSelfInducedBase;
      const double re_per_speed = d.rho * kSelfInducedOseen * h / d.mu;  // Re_sigma / |slip|
      // undisturbed slip s / (1 - alpha), alpha = w U beta / (mu h (1 + Re_sigma / 2)) at the
      // undisturbed slip (fixed point; capped at 0.5, far beyond the 0.1 of Re -> 0)
      double alpha = 0.0;
      for (int it = 0; it < 4; ++it) {
        alpha = w * U * b / (d.mu * h * (1.0 + 0.5 * re_per_speed * slip / (1.0 - alpha)));
        alpha = alpha > 0.5 ? 0.5 : alpha;
      }
      out[a][id] = alpha / (1.0 - alpha) * s[a];
    }
    pf.ux[id] += dux[id];
    pf.uy[id] += duy[id];
    pf.uz[id] += duz[id];
  });
}

// ---- cell-centred fields for the sampling ----------------------------------------------------

namespace {
CAKEFLOW_KERNEL_BEGIN

// The z gradient of p on the face below cell kf of column (i, j): an outlet face sees p = 0 half a
// cell away; a wall or inlet face takes the gradient of the adjacent interior face.
inline double face_grad_z(const FluidGrid& g, const double* p, int i, int j, int kf)
{
  const double hz = g.h[2];
  if (g.periodic_z()) return (p[cell_z(g, i, j, kf)] - p[cell_z(g, i, j, kf - 1)]) / hz;
  if (kf == 0 || kf == g.nz) {
    const ZBoundary b = kf == 0 ? g.bottom : g.top;
    if (b == ZBoundary::Outlet)
      return kf == 0 ? p[g.cell(i, j, 0)] / (0.5 * hz) : -p[g.cell(i, j, g.nz - 1)] / (0.5 * hz);
    if (g.nz < 2) return 0.0;
    const int ki = kf == 0 ? 1 : g.nz - 1;  // adjacent interior face
    return (p[g.cell(i, j, ki)] - p[g.cell(i, j, ki - 1)]) / hz;
  }
  return (p[g.cell(i, j, kf)] - p[g.cell(i, j, kf - 1)]) / hz;
}

// A cell, its x and y neighbours (wrapped) and its indices.
struct CellNeighbours {
  Index c, xp, xm, yp, ym;
  int i, j, k;
};

// lap(q) of a cell-centred field; z ends: no slip at walls / inlets, zero gradient at outlets.
inline double cell_laplacian(const FluidGrid& g, const double* q, const CellNeighbours& n)
{
  const double hx = g.h[0], hy = g.h[1], hz = g.h[2];
  const Index c = n.c;
  double s =
      (q[n.xp] - 2.0 * q[c] + q[n.xm]) / (hx * hx) + (q[n.yp] - 2.0 * q[c] + q[n.ym]) / (hy * hy);
  double up, dn;
  if (g.periodic_z()) {
    up = q[cell_z(g, n.i, n.j, n.k + 1)];
    dn = q[cell_z(g, n.i, n.j, n.k - 1)];
  } else {
    up = n.k + 1 < g.nz ? q[g.cell(n.i, n.j, n.k + 1)] : tangential_ghost(g.top, q[c]);
    dn = n.k > 0 ? q[g.cell(n.i, n.j, n.k - 1)] : tangential_ghost(g.bottom, q[c]);
  }
  return s + (up - 2.0 * q[c] + dn) / (hz * hz);
}

CAKEFLOW_KERNEL_END
}  // namespace

void cell_fields(const FluidView& f, const FluidProps& pr, double* cux, double* cuy, double* cuz,
                 double* gpx, double* gpy, double* gpz)
{
  const FluidGrid g = f.g;
  const double* p = f.p;
  const double mu = pr.mu;
  // Cell-centred velocity first (the stress term below differentiates it).
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    cux[c] = 0.5 * (f.u[c] + f.u[g.cell(wrap_p(i, g.nx), j, k)]);
    cuy[c] = 0.5 * (f.v[c] + f.v[g.cell(i, wrap_p(j, g.ny), k)]);
    cuz[c] = 0.5 * (f.w[zface(g, i, j, k)] + f.w[zface(g, i, j, k + 1)]);
  });
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    const Index xp = g.cell(wrap_p(i, g.nx), j, k), xm = g.cell(wrap_m(i, g.nx), j, k);
    const Index yp = g.cell(i, wrap_p(j, g.ny), k), ym = g.cell(i, wrap_m(j, g.ny), k);
    const double hx = g.h[0], hy = g.h[1];
    const double gx = (p[xp] - p[xm]) / (2.0 * hx), gy = (p[yp] - p[ym]) / (2.0 * hy);
    // z: mean of the two face gradients.
    const double gz = 0.5 * (face_grad_z(g, p, i, j, k) + face_grad_z(g, p, i, j, k + 1));
    const CellNeighbours nb{c, xp, xm, yp, ym, i, j, k};
    gpx[c] = gx - mu * cell_laplacian(g, cux, nb);
    gpy[c] = gy - mu * cell_laplacian(g, cuy, nb);
    gpz[c] = gz - mu * cell_laplacian(g, cuz, nb);
  });
}

}  // namespace cakeflow::kernels
