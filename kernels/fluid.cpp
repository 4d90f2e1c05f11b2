// kernels/fluid.cpp -- fluid operators on the MAC grid: Model A predictor with the Eq. 2.75 drag
// split, the variable-coefficient pressure operator, projection, CG vector kernels and the
// multigrid transfer/smoothing kernels. One writer per index; no atomics; reductions by blocks.
#include <cmath>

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

// Upwind-blended interpolation of a transported quantity to a control-volume face: central
// (second order) where the cell Peclet number |vel| h / nu is below 2, tending to first-order
// upwind above (hybrid scheme), scaled by `upwind` in [0, 1].
inline double face_value(double vel, double qa, double qb, double h, double nu, double upwind)
{
  const double pe = std::fabs(vel) * h / nu;
  double w = pe > 2.0 ? upwind * (1.0 - 2.0 / pe) : 0.0;
  const double s = vel > 0.0 ? 1.0 : (vel < 0.0 ? -1.0 : 0.0);
  return 0.5 * (qa + qb) - 0.5 * s * w * (qb - qa);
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

// Horizontal momentum (u on x-faces, axis 0, or v on y-faces, axis 1) at face (i, j, k).
// `q` is the component, `qo` the other horizontal component; "m" is the cell on the minus side.
inline double predict_horizontal(const FluidView& f, const FluidProps& pr, double dt, int axis,
                                 int i, int j, int k)
{
  const FluidGrid& g = f.g;
  const double nu = pr.mu / pr.rho;
  const double* q = axis == 0 ? f.u : f.v;   // transported component (on its own faces)
  const double* qo = axis == 0 ? f.v : f.u;  // the other horizontal component
  const double ha = g.h[axis], hb = g.h[1 - axis], hz = g.h[2];
  // Index helpers in the (a, b) frame: a along `axis`, b the other horizontal axis.
  auto C = [&](int a, int b, int kk) -> Index {
    return axis == 0 ? cell_z(g, a, b, kk) : cell_z(g, b, a, kk);
  };
  const int na = axis == 0 ? g.nx : g.ny, nb = axis == 0 ? g.ny : g.nx;
  const int a = axis == 0 ? i : j, b = axis == 0 ? j : i;
  const int am = wrap_m(a, na), ap = wrap_p(a, na), bm = wrap_m(b, nb), bp = wrap_p(b, nb);

  const Index c = C(a, b, k), cm = C(am, b, k);
  const double qc = q[c];
  const double E = f.eps[c], Em = f.eps[cm];
  const double eps_f = 0.5 * (E + Em), eps_f_old = 0.5 * (f.eps_old[c] + f.eps_old[cm]);

  // Along the axis: control-volume faces at the cell centres c (plus side) and cm (minus side).
  const double vel_p = 0.5 * (qc + q[C(ap, b, k)]);
  const double vel_m = 0.5 * (q[cm] + qc);
  double adv = (E * vel_p * face_value(vel_p, qc, q[C(ap, b, k)], ha, nu, pr.upwind) -
                Em * vel_m * face_value(vel_m, q[cm], qc, ha, nu, pr.upwind)) / ha;
  double visc = (E * (q[C(ap, b, k)] - qc) - Em * (qc - q[cm])) / (ha * ha);

  // Across the other horizontal axis: edges at b +- 1/2, carried by qo.
  {
    const double vel_p2 = 0.5 * (qo[C(am, bp, k)] + qo[C(a, bp, k)]);
    const double vel_m2 = 0.5 * (qo[C(am, b, k)] + qo[C(a, b, k)]);
    const double e_p = 0.25 * (Em + E + f.eps[C(am, bp, k)] + f.eps[C(a, bp, k)]);
    const double e_m = 0.25 * (Em + E + f.eps[C(am, bm, k)] + f.eps[C(a, bm, k)]);
    const double q_p = q[C(a, bp, k)], q_m = q[C(a, bm, k)];
    adv += (e_p * vel_p2 * face_value(vel_p2, qc, q_p, hb, nu, pr.upwind) -
            e_m * vel_m2 * face_value(vel_m2, q_m, qc, hb, nu, pr.upwind)) / hb;
    visc += (e_p * (q_p - qc) - e_m * (qc - q_m)) / (hb * hb);
  }
  // Along z: edges at k +- 1/2, carried by w; ghost values outside non-periodic ends.
  {
    const double wt = 0.5 * (f.w[axis == 0 ? zface(g, am, b, k + 1) : zface(g, b, am, k + 1)] +
                             f.w[axis == 0 ? zface(g, a, b, k + 1) : zface(g, b, a, k + 1)]);
    const double wb = 0.5 * (f.w[axis == 0 ? zface(g, am, b, k) : zface(g, b, am, k)] +
                             f.w[axis == 0 ? zface(g, a, b, k) : zface(g, b, a, k)]);
    const bool top_end = !g.periodic_z() && k == g.nz - 1;
    const bool bot_end = !g.periodic_z() && k == 0;
    double e_t, e_b, q_t, q_b, qf_t, qf_b;
    if (top_end) {
      e_t = 0.5 * (Em + E);
      q_t = tangential_ghost(g.top, qc);
      qf_t = g.top == ZBoundary::Outlet ? qc : 0.0;
    } else {
      e_t = 0.25 * (Em + E + f.eps[C(am, b, k + 1)] + f.eps[C(a, b, k + 1)]);
      q_t = q[C(a, b, k + 1)];
      qf_t = face_value(wt, qc, q_t, hz, nu, pr.upwind);
    }
    if (bot_end) {
      e_b = 0.5 * (Em + E);
      q_b = tangential_ghost(g.bottom, qc);
      qf_b = g.bottom == ZBoundary::Outlet ? qc : 0.0;
    } else {
      e_b = 0.25 * (Em + E + f.eps[C(am, b, k - 1)] + f.eps[C(a, b, k - 1)]);
      q_b = q[C(a, b, k - 1)];
      qf_b = face_value(wb, q_b, qc, hz, nu, pr.upwind);
    }
    adv += (e_t * wt * qf_t - e_b * wb * qf_b) / hz;
    visc += (e_t * (q_t - qc) - e_b * (qc - q_b)) / (hz * hz);
  }

  // Eq. 2.75: drag implicit in the fluid velocity, explicit in the mean particle velocity.
  const double* up = axis == 0 ? f.upx : f.upy;
  const double* fb = axis == 0 ? f.fx : f.fy;
  const double beta_f = 0.5 * (f.beta[c] + f.beta[cm]);
  const double up_f = 0.5 * (up[c] + up[cm]);
  const double fb_f = 0.5 * (fb[c] + fb[cm]);
  const double rhs = -adv + nu * visc + eps_f * pr.g[axis] + (fb_f + beta_f * up_f) / pr.rho;
  return (eps_f_old * qc + dt * rhs) / (eps_f + dt * beta_f / pr.rho);
}

// Vertical momentum at an interior (or periodic) z-face (i, j, k), between cells k-1 and k.
inline double predict_vertical(const FluidView& f, const FluidProps& pr, double dt, int i, int j,
                               int k)
{
  const FluidGrid& g = f.g;
  const double nu = pr.mu / pr.rho;
  const double hx = g.h[0], hy = g.h[1], hz = g.h[2];
  const int im = wrap_m(i, g.nx), ip = wrap_p(i, g.nx), jm = wrap_m(j, g.ny), jp = wrap_p(j, g.ny);
  const int kb = k - 1;  // cell below (wrapped in a periodic column by cell_z / zface)
  const Index c = cell_z(g, i, j, k), cb = cell_z(g, i, j, kb);
  const Index fc = zface(g, i, j, k);
  const double wc = f.w[fc];
  const double E = f.eps[c], Eb = f.eps[cb];
  const double eps_f = 0.5 * (E + Eb), eps_f_old = 0.5 * (f.eps_old[c] + f.eps_old[cb]);

  // Along z: control-volume faces at the centres of cells k (above) and k-1 (below).
  const double w_up = f.w[zface(g, i, j, k + 1)];
  const double w_dn = f.w[k == 0 ? zface(g, i, j, g.nz - 1) : zface(g, i, j, k - 1)];
  const double vel_t = 0.5 * (wc + w_up), vel_b = 0.5 * (w_dn + wc);
  double adv = (E * vel_t * face_value(vel_t, wc, w_up, hz, nu, pr.upwind) -
                Eb * vel_b * face_value(vel_b, w_dn, wc, hz, nu, pr.upwind)) / hz;
  double visc = (E * (w_up - wc) - Eb * (wc - w_dn)) / (hz * hz);

  // Across x: edges at i +- 1/2, carried by u.
  {
    const double vel_p = 0.5 * (f.u[cell_z(g, ip, j, kb)] + f.u[cell_z(g, ip, j, k)]);
    const double vel_m = 0.5 * (f.u[cell_z(g, i, j, kb)] + f.u[cell_z(g, i, j, k)]);
    const double e_p = 0.25 * (E + Eb + f.eps[cell_z(g, ip, j, k)] + f.eps[cell_z(g, ip, j, kb)]);
    const double e_m = 0.25 * (E + Eb + f.eps[cell_z(g, im, j, k)] + f.eps[cell_z(g, im, j, kb)]);
    const double q_p = f.w[zface(g, ip, j, k)], q_m = f.w[zface(g, im, j, k)];
    adv += (e_p * vel_p * face_value(vel_p, wc, q_p, hx, nu, pr.upwind) -
            e_m * vel_m * face_value(vel_m, q_m, wc, hx, nu, pr.upwind)) / hx;
    visc += (e_p * (q_p - wc) - e_m * (wc - q_m)) / (hx * hx);
  }
  // Across y: edges at j +- 1/2, carried by v.
  {
    const double vel_p = 0.5 * (f.v[cell_z(g, i, jp, kb)] + f.v[cell_z(g, i, jp, k)]);
    const double vel_m = 0.5 * (f.v[cell_z(g, i, j, kb)] + f.v[cell_z(g, i, j, k)]);
    const double e_p = 0.25 * (E + Eb + f.eps[cell_z(g, i, jp, k)] + f.eps[cell_z(g, i, jp, kb)]);
    const double e_m = 0.25 * (E + Eb + f.eps[cell_z(g, i, jm, k)] + f.eps[cell_z(g, i, jm, kb)]);
    const double q_p = f.w[zface(g, i, jp, k)], q_m = f.w[zface(g, i, jm, k)];
    adv += (e_p * vel_p * face_value(vel_p, wc, q_p, hy, nu, pr.upwind) -
            e_m * vel_m * face_value(vel_m, q_m, wc, hy, nu, pr.upwind)) / hy;
    visc += (e_p * (q_p - wc) - e_m * (wc - q_m)) / (hy * hy);
  }

  // Eq. 2.75 split, as for the horizontal components.
  const double beta_f = 0.5 * (f.beta[c] + f.beta[cb]);
  const double up_f = 0.5 * (f.upz[c] + f.upz[cb]);
  const double fb_f = 0.5 * (f.fz[c] + f.fz[cb]);
  const double rhs = -adv + nu * visc + eps_f * pr.g[2] + (fb_f + beta_f * up_f) / pr.rho;
  return (eps_f_old * wc + dt * rhs) / (eps_f + dt * beta_f / pr.rho);
}

// Void fraction and drag coefficient seen by a z-face (the adjacent cell on a boundary face).
inline void zface_state(const FluidView& f, int i, int j, int k, double& eps, double& beta)
{
  const FluidGrid& g = f.g;
  if (!g.periodic_z() && (k == 0 || k == g.nz)) {
    const Index c = g.cell(i, j, k == 0 ? 0 : g.nz - 1);
    eps = f.eps[c];
    beta = f.beta[c];
    return;
  }
  const Index c = cell_z(g, i, j, k), cb = cell_z(g, i, j, k - 1);
  eps = 0.5 * (f.eps[c] + f.eps[cb]);
  beta = 0.5 * (f.beta[c] + f.beta[cb]);
}

inline double face_k(double eps, double beta, double rho, double dt)
{
  return eps * eps * dt / (rho * eps + dt * beta);
}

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

// ---- predictor -------------------------------------------------------------------------------

void fluid_predict(const FluidView& f, const FluidProps& pr, double dt, double* us, double* vs,
                   double* ws)
{
  const FluidGrid g = f.g;
  const Index nc = g.ncell();
  // Horizontal components on all x- and y-faces (periodic sides: every face has a momentum CV).
  parallel_for(nc, [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    us[c] = predict_horizontal(f, pr, dt, 0, i, j, k);
    vs[c] = predict_horizontal(f, pr, dt, 1, i, j, k);
  });
  // Vertical component on interior z-faces (k = 1 .. nz-1), and k = 0 in a periodic column.
  const int k0 = g.periodic_z() ? 0 : 1;
  const Index nlayer = static_cast<Index>(g.nx) * g.ny;
  const Index nfaces = nlayer * (g.nz - k0);
  parallel_for(nfaces, [=](Index t) {
    const int i = static_cast<int>(t % g.nx);
    const int j = static_cast<int>((t / g.nx) % g.ny);
    const int k = static_cast<int>(t / nlayer) + k0;
    ws[zface(g, i, j, k)] = predict_vertical(f, pr, dt, i, j, k);
  });
}

void fluid_boundary_faces(const FluidView& f, const FluidProps& pr, double* ws)
{
  const FluidGrid g = f.g;
  const Index nlayer = static_cast<Index>(g.nx) * g.ny;
  parallel_for(nlayer, [=](Index t) {
    const int i = static_cast<int>(t % g.nx), j = static_cast<int>(t / g.nx);
    if (g.periodic_z()) {
      ws[zface(g, i, j, 0) + g.nz * nlayer] = ws[zface(g, i, j, 0)];  // mirror of face 0
      return;
    }
    // Bottom face (k = 0) and top face (k = nz); into the domain is +z at the bottom, -z at the top.
    for (int end = 0; end < 2; ++end) {
      const ZBoundary b = end == 0 ? g.bottom : g.top;
      const int k = end == 0 ? 0 : g.nz;
      const Index fc = static_cast<Index>(i) + static_cast<Index>(g.nx) * (j + static_cast<Index>(g.ny) * k);
      const Index cadj = g.cell(i, j, end == 0 ? 0 : g.nz - 1);
      if (b == ZBoundary::Wall) {
        ws[fc] = 0.0;
      } else if (b == ZBoundary::Inlet) {
        ws[fc] = (end == 0 ? 1.0 : -1.0) * pr.inlet_velocity / f.eps[cadj];
      } else {  // outlet: zero gradient from the adjacent interior face; the projection corrects it
        ws[fc] = ws[fc + (end == 0 ? nlayer : -nlayer)];
      }
    }
  });
}

// ---- pressure equation -------------------------------------------------------------------------

void poisson_face_coefficients(const FluidView& f, const FluidProps& pr, double dt, double* kx,
                               double* ky, double* kz)
{
  const FluidGrid g = f.g;
  const double rho = pr.rho;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    const Index cx = g.cell(wrap_m(i, g.nx), j, k), cy = g.cell(i, wrap_m(j, g.ny), k);
    kx[c] = face_k(0.5 * (f.eps[c] + f.eps[cx]), 0.5 * (f.beta[c] + f.beta[cx]), rho, dt);
    ky[c] = face_k(0.5 * (f.eps[c] + f.eps[cy]), 0.5 * (f.beta[c] + f.beta[cy]), rho, dt);
  });
  parallel_for(g.nzface(), [=](Index t) {
    int i, j, k;
    cell_ijk(g, t, i, j, k);  // k = 0 .. nz
    const bool end = !g.periodic_z() && (k == 0 || k == g.nz);
    const ZBoundary b = k == 0 ? g.bottom : g.top;
    if (end && b != ZBoundary::Outlet) {
      kz[t] = 0.0;  // wall or inlet: the normal velocity is prescribed, no pressure flux
      return;
    }
    double eps, beta;
    zface_state(f, i, j, k, eps, beta);
    kz[t] = face_k(eps, beta, rho, dt);
  });
}

void poisson_stencil(const FluidGrid& g, const double* kx, const double* ky, const double* kz,
                     double* ax, double* ay, double* az, double* diag)
{
  const double ix2 = 1.0 / (g.h[0] * g.h[0]), iy2 = 1.0 / (g.h[1] * g.h[1]),
               iz2 = 1.0 / (g.h[2] * g.h[2]);
  parallel_for(g.ncell(), [=](Index c) {
    ax[c] = g.nx > 1 ? kx[c] * ix2 : 0.0;
    ay[c] = g.ny > 1 ? ky[c] * iy2 : 0.0;
  });
  parallel_for(g.nzface(), [=](Index t) { az[t] = kz[t] * iz2; });
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    double d = ax[c] + ax[g.cell(wrap_p(i, g.nx), j, k)] + ay[c] + ay[g.cell(i, wrap_p(j, g.ny), k)];
    // An outlet face couples to p = 0 half a cell away: twice its weight on the diagonal.
    const double wb = az[zface(g, i, j, k)], wt = az[zface(g, i, j, k + 1)];
    const bool per = g.periodic_z();
    d += (!per && k == 0) ? 2.0 * wb : wb;
    d += (!per && k == g.nz - 1) ? 2.0 * wt : wt;
    diag[c] = d;
  });
}

void poisson_scaled_stencil(const StencilView& a, double* sx, double* sy, double* sz)
{
  const FluidGrid g = a.g;
  const double* d = a.diag;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    sx[c] = a.ax[c] / std::sqrt(d[c] * d[g.cell(wrap_m(i, g.nx), j, k)]);
    sy[c] = a.ay[c] / std::sqrt(d[c] * d[g.cell(i, wrap_m(j, g.ny), k)]);
  });
  parallel_for(g.nzface(), [=](Index t) {
    int i, j, k;
    cell_ijk(g, t, i, j, k);
    const bool end = !g.periodic_z() && (k == 0 || k == g.nz);
    sz[t] = end ? 0.0 : a.az[t] / std::sqrt(d[cell_z(g, i, j, k)] * d[cell_z(g, i, j, k - 1)]);
  });
}

void projection_rhs(const FluidView& f, const double* us, const double* vs, const double* ws,
                    double dt, double* b)
{
  const FluidGrid g = f.g;
  const double ihx = 1.0 / g.h[0], ihy = 1.0 / g.h[1], ihz = 1.0 / g.h[2];
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    const Index cxp = g.cell(wrap_p(i, g.nx), j, k), cxm = g.cell(wrap_m(i, g.nx), j, k);
    const Index cyp = g.cell(i, wrap_p(j, g.ny), k), cym = g.cell(i, wrap_m(j, g.ny), k);
    const double E = f.eps[c];
    double div = ((0.5 * (E + f.eps[cxp])) * us[cxp] - (0.5 * (E + f.eps[cxm])) * us[c]) * ihx +
                 ((0.5 * (E + f.eps[cyp])) * vs[cyp] - (0.5 * (E + f.eps[cym])) * vs[c]) * ihy;
    double et, eb, beta_unused;
    zface_state(f, i, j, k + 1, et, beta_unused);
    zface_state(f, i, j, k, eb, beta_unused);
    div += (et * ws[zface(g, i, j, k + 1)] - eb * ws[zface(g, i, j, k)]) * ihz;
    b[c] = -(div + (E - f.eps_old[c]) / dt);
  });
}

void projection_correct(FluidView& f, const double* kx, const double* ky, const double* kz,
                        const double* us, const double* vs, const double* ws)
{
  const FluidGrid g = f.g;
  double* u = f.u;
  double* v = f.v;
  double* w = f.w;
  const double* p = f.p;
  const double* eps = f.eps;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    const Index cx = g.cell(wrap_m(i, g.nx), j, k), cy = g.cell(i, wrap_m(j, g.ny), k);
    u[c] = us[c] - kx[c] / (0.5 * (eps[c] + eps[cx])) * (p[c] - p[cx]) / g.h[0];
    v[c] = vs[c] - ky[c] / (0.5 * (eps[c] + eps[cy])) * (p[c] - p[cy]) / g.h[1];
  });
  const FluidView fv = f;
  parallel_for(g.nzface(), [=](Index t) {
    int i, j, k;
    cell_ijk(g, t, i, j, k);
    double e, beta_unused;
    zface_state(fv, i, j, k, e, beta_unused);
    double grad;
    if (g.periodic_z()) {
      const int kk = k == g.nz ? 0 : k;
      grad = (p[cell_z(g, i, j, kk)] - p[cell_z(g, i, j, kk - 1)]) / g.h[2];
    } else if (k == 0) {
      grad = p[g.cell(i, j, 0)] / (0.5 * g.h[2]);  // p = 0 on the face (used only on outlets)
    } else if (k == g.nz) {
      grad = -p[g.cell(i, j, g.nz - 1)] / (0.5 * g.h[2]);
    } else {
      grad = (p[g.cell(i, j, k)] - p[g.cell(i, j, k - 1)]) / g.h[2];
    }
    w[t] = ws[t] - kz[t] / e * grad;
  });
}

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
    const double hx = g.h[0], hy = g.h[1], hz = g.h[2];
    const double gx = (p[xp] - p[xm]) / (2.0 * hx), gy = (p[yp] - p[ym]) / (2.0 * hy);
    // z: mean of the two face gradients.
    const bool per = g.periodic_z();
    auto face_grad = [&](int kf) -> double {  // gradient on the face below cell kf
      if (per) return (p[cell_z(g, i, j, kf)] - p[cell_z(g, i, j, kf - 1)]) / hz;
      if (kf == 0 || kf == g.nz) {
        const ZBoundary b = kf == 0 ? g.bottom : g.top;
        if (b == ZBoundary::Outlet)
          return kf == 0 ? p[g.cell(i, j, 0)] / (0.5 * hz) : -p[g.cell(i, j, g.nz - 1)] / (0.5 * hz);
        if (g.nz < 2) return 0.0;
        const int ki = kf == 0 ? 1 : g.nz - 1;  // adjacent interior face
        return (p[g.cell(i, j, ki)] - p[g.cell(i, j, ki - 1)]) / hz;
      }
      return (p[g.cell(i, j, kf)] - p[g.cell(i, j, kf - 1)]) / hz;
    };
    const double gz = 0.5 * (face_grad(k) + face_grad(k + 1));
    // mu lap(u) of the cell-centred velocity; z ends: no slip at walls / inlets, zero gradient at outlets.
    auto lap = [&](const double* q) -> double {
      double s = (q[xp] - 2.0 * q[c] + q[xm]) / (hx * hx) + (q[yp] - 2.0 * q[c] + q[ym]) / (hy * hy);
      double up, dn;
      if (per) {
        up = q[cell_z(g, i, j, k + 1)];
        dn = q[cell_z(g, i, j, k - 1)];
      } else {
        up = k + 1 < g.nz ? q[g.cell(i, j, k + 1)] : tangential_ghost(g.top, q[c]);
        dn = k > 0 ? q[g.cell(i, j, k - 1)] : tangential_ghost(g.bottom, q[c]);
      }
      return s + (up - 2.0 * q[c] + dn) / (hz * hz);
    };
    gpx[c] = gx - mu * lap(cux);
    gpy[c] = gy - mu * lap(cuy);
    gpz[c] = gz - mu * lap(cuz);
  });
}

void continuity_residual(const FluidView& f, double dt, double* out)
{
  projection_rhs(f, f.u, f.v, f.w, dt, out);
}

// ---- operator and CG vectors -----------------------------------------------------------------

void stencil_apply(const StencilView& a, const double* x, double* y)
{
  const FluidGrid g = a.g;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    y[c] = stencil_row(a, i, j, k, [=](Index m) { return x[m]; });
  });
}

void stencil_residual(const StencilView& a, const double* x, const double* b, double* r)
{
  const FluidGrid g = a.g;
  parallel_for(g.ncell(), [=](Index c) {
    int i, j, k;
    cell_ijk(g, c, i, j, k);
    r[c] = b[c] - stencil_row(a, i, j, k, [=](Index m) { return x[m]; });
  });
}

// Block partials over whole cells along the storage order, with (i, j, k) carried along.
template <class Cell>
inline void blocked_cells(const FluidGrid& g, double* block, Cell cell)
{
  const Index n = g.ncell();
  parallel_for(reduction_blocks(n), [=](Index bidx) {
    const Index end = (bidx + 1) * kReductionBlock < n ? (bidx + 1) * kReductionBlock : n;
    double s = 0.0;
    int i, j, k;
    cell_ijk(g, bidx * kReductionBlock, i, j, k);
    for (Index c = bidx * kReductionBlock; c < end; ++c) {
      s += cell(c, i, j, k);
      if (++i == g.nx) {
        i = 0;
        if (++j == g.ny) {
          j = 0;
          ++k;
        }
      }
    }
    block[bidx] = s;
  });
}

void cg_direction_apply(const StencilView& a, const double* z, const double* p_old, double beta,
                        double* p_new, double* q, double* block_pq)
{
  blocked_cells(a.g, block_pq, [=](Index c, int i, int j, int k) {
    const double pc = z[c] + beta * p_old[c];
    const double qc = stencil_row(a, i, j, k, [=](Index m) { return z[m] + beta * p_old[m]; });
    p_new[c] = pc;
    q[c] = qc;
    return pc * qc;
  });
}

void cg_update(Index n, double alpha, const double* p, const double* q, double* x, double* r,
               double* block_rr)
{
  parallel_for(reduction_blocks(n), [=](Index b) {
    const Index end = (b + 1) * kReductionBlock < n ? (b + 1) * kReductionBlock : n;
    double s = 0.0;
    for (Index c = b * kReductionBlock; c < end; ++c) {
      x[c] += alpha * p[c];
      const double rc = r[c] - alpha * q[c];
      r[c] = rc;
      s += rc * rc;
    }
    block_rr[b] = s;
  });
}

void dot_blocks(Index n, const double* a, const double* b, double* block)
{
  parallel_for(reduction_blocks(n), [=](Index bidx) {
    const Index end = (bidx + 1) * kReductionBlock < n ? (bidx + 1) * kReductionBlock : n;
    double s = 0.0;
    for (Index c = bidx * kReductionBlock; c < end; ++c) s += a[c] * b[c];
    block[bidx] = s;
  });
}

void scale(Index n, const double* a, const double* x, double* y)
{
  parallel_for(n, [=](Index c) { y[c] = a[c] * x[c]; });
}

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
    const int kf = K * f2;  // the fine face at the bottom of coarse cell K (kf = nz_fine at the top)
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
    double d = ax[c] + ax[cg.cell(wrap_p(i, cg.nx), j, k)] + ay[c] + ay[cg.cell(i, wrap_p(j, cg.ny), k)];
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
