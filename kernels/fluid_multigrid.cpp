// kernels/fluid_multigrid.cpp -- the geometric multigrid of the pressure preconditioner
// (host/projection.cpp), matrix-free and cell-centred: red-black Gauss-Seidel and damped Jacobi
// smoothing, coarse stencils from fine ones, mean restriction and piecewise-constant prolongation.
// One writer per cell; no atomics.
#include <cmath>

#include "cakeflow/fluid_kernels.hpp"
#include "fluid_stencil.hpp"

namespace cakeflow::kernels {

// ---- multigrid ---------------------------------------------------------------------------------

void smooth_rb(const StencilView& a, const double* b, double* x, int colour)
{
  const FluidGrid g = a.g;
  // Cells of one parity only read cells of the other parity (7-point stencil, even periodic counts).
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    if (((i + j + k) & 1) != colour) return;
    const double d = a.unit_diag ? 1.0 : a.diag[c];
    const double ax_c = stencil_row(a, i, j, k, [=](Index m) { return x[m]; });
    x[c] += (b[c] - ax_c) / d;
  });
}

void smooth_jacobi(const StencilView& a, const double* b, double* x, double* tmp, double omega)
{
  const FluidGrid g = a.g;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    const double d = a.unit_diag ? 1.0 : a.diag[c];
    tmp[c] = x[c] + omega * (b[c] - stencil_row(a, i, j, k, [=](Index m) { return x[m]; })) / d;
  });
  parallel_for(g.ncell(), [=](Index c) { x[c] = tmp[c]; });
}

void coarsen_stencil(const StencilView& fine, const FluidGrid& cg, const int f[3], double* ax,
                     double* ay, double* az, double* diag)
{
  const FluidGrid fg = fine.g;
  const int f0 = f[0], f1 = f[1], f2 = f[2];
  // Along a coarsened axis the coarse spacing is f h: a = K / h^2 loses a factor f^2 there.
  const double sx = 1.0 / (f0 * f0), sy = 1.0 / (f1 * f1), sz = 1.0 / (f2 * f2);
  parallel_for(cg.ncell(), [=](Index c) {
    int I, J, K;
    cell_ijk(cg, c, I, J, K);
    double wx = 0.0, wy = 0.0;
    for (int b = 0; b < f1; ++b)
      for (int d = 0; d < f2; ++d) wx += fine.ax[fg.cell(I * f0, J * f1 + b, K * f2 + d)];
    for (int a = 0; a < f0; ++a)
      for (int d = 0; d < f2; ++d) wy += fine.ay[fg.cell(I * f0 + a, J * f1, K * f2 + d)];
    ax[c] = wx * sx / (f1 * f2);
    ay[c] = wy * sy / (f0 * f2);
  });
  parallel_for(cg.nzface(), [=](Index t) {
    int I, J, K;
    cell_ijk(cg, t, I, J, K);
    double wz = 0.0;
    const int kf =
        K * f2;  // the fine face at the bottom of coarse cell K (kf = nz_fine at the top)
    for (int a = 0; a < f0; ++a)
      for (int b = 0; b < f1; ++b)
        wz += fine.az[static_cast<Index>(I * f0 + a) +
                      static_cast<Index>(fg.nx) * ((J * f1 + b) + static_cast<Index>(fg.ny) * kf)];
    // A boundary outlet face sits half a coarse cell from the coarse centre: same rule, scaled.
    az[t] = wz * sz / (f0 * f1);
  });
  parallel_for(cg.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(cg, c, i, j, k);
    double d =
        ax[c] + ax[cg.cell(wrap_p(i, cg.nx), j, k)] + ay[c] + ay[cg.cell(i, wrap_p(j, cg.ny), k)];
    if (cg.nx == 1) d -= 2.0 * ax[c];
    if (cg.ny == 1) d -= 2.0 * ay[c];
    const double wb = az[zface(cg, i, j, k)], wt = az[zface(cg, i, j, k + 1)];
    const bool per = cg.periodic_z();
    d += (!per && k == 0) ? 2.0 * wb : wb;
    d += (!per && k == cg.nz - 1) ? 2.0 * wt : wt;
    diag[c] = d;
  });
}

void restrict_mean(const FluidGrid& fg, const FluidGrid& cg, const int f[3], const double* r,
                   double* b)
{
  const int f0 = f[0], f1 = f[1], f2 = f[2];
  const double inv = 1.0 / (f0 * f1 * f2);
  parallel_for(cg.ncell(), [=](Index c) {
    int I, J, K;
    cell_ijk(cg, c, I, J, K);
    double s = 0.0;
    for (int d = 0; d < f2; ++d)
      for (int bb = 0; bb < f1; ++bb)
        for (int a = 0; a < f0; ++a) s += r[fg.cell(I * f0 + a, J * f1 + bb, K * f2 + d)];
    b[c] = s * inv;
  });
}

void prolong_add(const FluidGrid& fg, const FluidGrid& cg, const int f[3], const double* xc,
                 double* x)
{
  const int f0 = f[0], f1 = f[1], f2 = f[2];
  parallel_for(fg.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(fg, c, i, j, k);
    x[c] += xc[cg.cell(i / f0, j / f1, k / f2)];
  });
}

}  // namespace cakeflow::kernels
