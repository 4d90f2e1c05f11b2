// cakeflow/grid.hpp -- the fluid grid: a uniform Cartesian MAC (staggered) grid (DESIGN sec. 2, 4).
//
// Cell (i, j, k) has index c = i + nx (j + ny k). Cell-centred fields: p, eps (void fraction), the
// implicit drag coefficient beta [kg/(m^3 s)] and the mean particle velocity of the cell (the hooks
// the coupling fills, Eq. 2.75), an explicit force density. Face-centred velocities:
//   u on x-faces: u[c] is the face between cells (i-1, j, k) and (i, j, k)     (nx ny nz values)
//   v on y-faces: v[c] is the face between cells (i, j-1, k) and (i, j, k)     (nx ny nz values)
//   w on z-faces: w[i + nx (j + ny k)], k = 0 .. nz, is the face below cell k (nx ny (nz+1) values)
// x and y are periodic (Table 4.1, vertical sides). Along z each end is a wall, a pressure outlet
// (p = 0, zero-gradient velocity) or an inlet (prescribed superficial velocity, zero-gradient p);
// or z is periodic too (used by verification problems such as the Taylor-Green vortex).
#pragma once

#include "cakeflow/parallel.hpp"

namespace cakeflow {

enum class ZBoundary : int { Wall = 0, Outlet = 1, Inlet = 2, Periodic = 3 };

struct FluidGrid {
  int nx = 1, ny = 1, nz = 1;
  double h[3] = {1, 1, 1};   // cell size per axis [m] (the fine grid has h equal on all axes)
  double lo[3] = {0, 0, 0};  // lower corner [m]
  ZBoundary bottom = ZBoundary::Wall, top = ZBoundary::Wall;

  Index ncell() const { return static_cast<Index>(nx) * ny * nz; }
  Index nzface() const { return static_cast<Index>(nx) * ny * (nz + 1); }
  Index cell(int i, int j, int k) const
  {
    return i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k);
  }
  bool periodic_z() const { return bottom == ZBoundary::Periodic; }
  double volume() const { return h[0] * h[1] * h[2]; }
};

// Raw pointers to the cell and face arrays of one grid level; what the kernels see.
struct FluidView {
  FluidGrid g;
  double* __restrict u = nullptr;              // x-face velocity [m/s]
  double* __restrict v = nullptr;              // y-face velocity
  double* __restrict w = nullptr;              // z-face velocity
  double* __restrict p = nullptr;              // pressure [Pa]
  const double* __restrict eps = nullptr;      // void fraction at t^{n+1}
  const double* __restrict eps_old = nullptr;  // void fraction at t^n
  const double* __restrict beta = nullptr;     // implicit drag coefficient [kg/(m^3 s)], Eq. 2.75
  const double* __restrict upx = nullptr;      // mean particle velocity of the cell, Eq. 2.75
  const double* __restrict upy = nullptr;
  const double* __restrict upz = nullptr;
  const double* __restrict fx = nullptr;  // explicit force density on the fluid [N/m^3]
  const double* __restrict fy = nullptr;
  const double* __restrict fz = nullptr;
};

// Face coefficients of the pressure operator, -div(K grad p) (host/projection.cpp): K on every
// x-, y- and z-face; K = 0 on walls and inlets (no pressure flux), and an outlet face carries its
// Dirichlet coupling p = 0 at half a cell.
struct PoissonView {
  FluidGrid g;
  const double* __restrict kx = nullptr;  // ncell
  const double* __restrict ky = nullptr;  // ncell
  const double* __restrict kz = nullptr;  // nzface
};

}  // namespace cakeflow
