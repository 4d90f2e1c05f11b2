// kernels/fluid_stencil.hpp -- index helpers of the MAC grid shared by the fluid kernels
// (kernels/fluid_predictor.cpp, fluid_poisson.cpp, fluid_multigrid.cpp and the cell fields of
// kernels/voidfraction.cpp): periodic neighbours, z-face and clamped cell indices, the z-end ghost
// rule and one row of a 7-point stencil. Kernel-private; each including file gets its own copy
// (internal linkage), so the helpers are inlined where they are used.
#pragma once

#include "cakeflow/fluid_kernels.hpp"

namespace cakeflow::kernels {
namespace {

CAKEFLOW_KERNEL_BEGIN

// Periodic neighbours along x and y.
inline int wrap_m(int i, int n) { return i == 0 ? n - 1 : i - 1; }
inline int wrap_p(int i, int n) { return i == n - 1 ? 0 : i + 1; }

// z-face index of the face below cell k (k = 0 .. nz); the top face of a periodic column is face 0.
inline Index zface(const FluidGrid& g, int i, int j, int k)
{
  if (k == g.nz && g.periodic_z()) k = 0;
  return i + static_cast<Index>(g.nx) * (j + static_cast<Index>(g.ny) * k);
}

// Cell-centred value, with the z index clamped at non-periodic ends or wrapped in a periodic column.
inline Index cell_z(const FluidGrid& g, int i, int j, int k)
{
  if (g.periodic_z()) {
    if (k < 0) k += g.nz;
    if (k >= g.nz) k -= g.nz;
  }
  return g.cell(i, j, k);
}

// Tangential velocity just outside a z end, for the viscous and advective stencils: no slip at a
// wall or an inlet (flow normal to the inlet), zero gradient at an outlet.
inline double tangential_ghost(ZBoundary b, double q) { return b == ZBoundary::Outlet ? q : -q; }

// (A x)_c of a 7-point stencil at cell (i, j, k), reading x through `get(index)`.
template <class Get>
inline double stencil_row(const StencilView& a, int i, int j, int k, Get get)
{
  const FluidGrid& g = a.g;
  const Index c = g.cell(i, j, k);
  const Index cxp = g.cell(wrap_p(i, g.nx), j, k), cxm = g.cell(wrap_m(i, g.nx), j, k);
  const Index cyp = g.cell(i, wrap_p(j, g.ny), k), cym = g.cell(i, wrap_m(j, g.ny), k);
  const double d = a.unit_diag ? 1.0 : a.diag[c];
  double s = d * get(c);
  if (g.nx > 1) s -= a.ax[c] * get(cxm) + a.ax[cxp] * get(cxp);
  if (g.ny > 1) s -= a.ay[c] * get(cym) + a.ay[cyp] * get(cyp);
  const bool per = g.periodic_z();
  if (k > 0 || per) s -= a.az[zface(g, i, j, k)] * get(cell_z(g, i, j, k - 1));
  if (k < g.nz - 1 || per) s -= a.az[zface(g, i, j, k + 1)] * get(cell_z(g, i, j, k + 1));
  return s;
}

inline void cell_ijk(const FluidGrid& g, Index c, int& i, int& j, int& k)
{
  i = static_cast<int>(c % g.nx);
  const Index r = c / g.nx;
  j = static_cast<int>(r % g.ny);
  k = static_cast<int>(r / g.ny);
}

CAKEFLOW_KERNEL_END

}  // namespace
}  // namespace cakeflow::kernels
