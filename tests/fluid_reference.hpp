// tests/fluid_reference.hpp -- an independent, assembled version of the pressure operator
// -div(K grad p) as an Eigen::SparseMatrix (issue 3, item 4). Written from the definitions, not
// from the kernels: face void fraction and drag coefficient are the means of the two cells (the
// adjacent cell on a boundary face), K = eps^2 dt / (rho eps + dt beta), zero flux through walls
// and inlets, p = 0 half a cell outside an outlet. Used by the unit tests and the CG benchmark.
#pragma once

#include <vector>

#include <Eigen/Sparse>

#include "cakeflow/grid.hpp"

namespace cftest {

using SpMat = Eigen::SparseMatrix<double, Eigen::RowMajor>;

inline SpMat assemble_pressure_operator(const cakeflow::FluidGrid& g,
                                        const std::vector<double>& eps,
                                        const std::vector<double>& beta, double rho, double dt)
{
  using cakeflow::Index;
  using cakeflow::ZBoundary;
  const Index n = g.ncell();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(7 * n));
  auto K = [&](Index a, Index b) {
    const double e = 0.5 * (eps[a] + eps[b]), be = 0.5 * (beta[a] + beta[b]);
    return e * e * dt / (rho * e + dt * be);
  };
  auto couple = [&](Index c, Index nb, double w) {  // w (p_c - p_nb) in row c
    t.emplace_back(c, c, w);
    t.emplace_back(c, nb, -w);
  };
  const bool pz = g.bottom == ZBoundary::Periodic;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const Index c = g.cell(i, j, k);
        if (g.nx > 1) {
          const double hx2 = g.h[0] * g.h[0];
          const Index e = g.cell((i + 1) % g.nx, j, k), w = g.cell((i + g.nx - 1) % g.nx, j, k);
          couple(c, e, K(c, e) / hx2);
          couple(c, w, K(c, w) / hx2);
        }
        if (g.ny > 1) {
          const double hy2 = g.h[1] * g.h[1];
          const Index nn = g.cell(i, (j + 1) % g.ny, k), s = g.cell(i, (j + g.ny - 1) % g.ny, k);
          couple(c, nn, K(c, nn) / hy2);
          couple(c, s, K(c, s) / hy2);
        }
        const double hz2 = g.h[2] * g.h[2];
        for (int side = 0; side < 2; ++side) {  // 0: below, 1: above
          const int kn = side == 0 ? k - 1 : k + 1;
          if (kn >= 0 && kn < g.nz) {
            const Index nb = g.cell(i, j, kn);
            couple(c, nb, K(c, nb) / hz2);
          } else if (pz) {
            const Index nb = g.cell(i, j, (kn + g.nz) % g.nz);
            couple(c, nb, K(c, nb) / hz2);
          } else {
            const ZBoundary b = side == 0 ? g.bottom : g.top;
            if (b == ZBoundary::Outlet) {
              const double e = eps[c], be = beta[c];
              // p = 0 on the face, half a cell away: 2 K / h^2 on the diagonal.
              t.emplace_back(c, c, 2.0 * (e * e * dt / (rho * e + dt * be)) / hz2);
            }
          }
        }
      }
  SpMat A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

}  // namespace cftest
