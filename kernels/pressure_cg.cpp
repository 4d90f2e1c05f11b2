// kernels/pressure_cg.cpp -- one conjugate-gradient iteration of the Jacobi-scaled pressure operator
// as a single streaming pass over the grid (issue 3; DESIGN sec. 4).
//
// The recurrences are Chronopoulos and Gear's (1989): both inner products of an iteration are
// formed in the same pass, so the pass can also update the direction, the solution and the residual.
// With the operator unit-diagonal (u = r) iteration i reads and writes r and p once each, reads the
// face weights once, and touches y every second iteration only:
//   p_i     = r_i + beta_i p_{i-1},   r_{i+1} = r_i - alpha_i A p_i   (A p_i evaluated here, not stored)
//   y_{i+1} = y_{i-1} + alpha_{i-1} p_{i-1} + alpha_i p_i             (on every second pass)
//   gamma_{i+1} = (r_{i+1}, r_{i+1}),   delta_{i+1} = (A r_{i+1}, r_{i+1})
// and the host forms beta_{i+1} = gamma_{i+1} / gamma_i and
// alpha_{i+1} = gamma_{i+1} / (delta_{i+1} - beta_{i+1} gamma_{i+1} / alpha_i). In exact arithmetic this
// is the Hestenes-Stiefel CG; the residual recurrence uses A p_i itself, not a recurrence for it.
//
// The pass is a wavefront over z planes: at step m, p_i (and y) is formed on plane m, A p_i (which
// needs p_i on m-1..m+1) updates r on plane m-1, and the inner products of plane m-1 follow (they
// need r_{i+1} there and on the plane below). The grid is cut into z slabs, one per task; the planes
// a slab needs from its neighbours were copied out ("published") at the end of the previous pass,
// and the planes just beyond each slab end are recomputed from them with the same arithmetic as
// their owner's, so the result does not depend on the number of slabs. Inner
// products are summed per plane, in a fixed order; the host adds the planes in order.
#include <cmath>

#include "cakeflow/fluid_kernels.hpp"

namespace cakeflow::kernels {
namespace {

CAKEFLOW_KERNEL_BEGIN

// Weights of the (unit-diagonal) 7-point operator on one plane: x- and y-faces of its cells, the
// z-faces below and above it.
struct PlaneWeights {
  const double* sx;
  const double* sy;
  const double* szb;
  const double* szt;
};

// Pointers of one row j of a plane: its cells, the rows j -+ 1 (periodic), the planes below and
// above, and the face weights. -x face of cell i is sxr[i], +x face sxr[i + 1] (sxr[0] for the last).
struct Row {
  const double *x, *xm, *xp, *xlo, *xhi;
  const double *sxr, *sym, *syp, *szb, *szt;
};

inline Row row_of(int nx, int ny, int j, const PlaneWeights& w, const double* xb, const double* xc,
                  const double* xt)
{
  const Index row = static_cast<Index>(j) * nx;
  const Index rm = static_cast<Index>(j == 0 ? ny - 1 : j - 1) * nx;
  const Index rp = static_cast<Index>(j == ny - 1 ? 0 : j + 1) * nx;
  return Row{xc + row,   xc + rm,    xc + rp,   xb + row,    xt + row,
             w.sx + row, w.sy + row, w.sy + rp, w.szb + row, w.szt + row};
}

// (A x)_i = x_i - sum_f s_f x_nb: the unit-diagonal operator on cell i of a row (neighbours im, ip
// along x). Every caller evaluates it through this one expression, so a plane recomputed by a
// neighbouring slab gets the owner's bits.
inline double stencil7(const Row& R, int i, int im, int ip)
{
  return R.x[i] - (R.sxr[i] * R.x[im] + R.sxr[ip] * R.x[ip] + R.sym[i] * R.xm[i] +
                   R.syp[i] * R.xp[i] + R.szb[i] * R.xlo[i] + R.szt[i] * R.xhi[i]);
}

// Stage 2 on row j of a plane: r_out = r_in - alpha A p_i (r_in may be r_out).
inline void row_update(int nx, int ny, int j, const PlaneWeights& w, const double* pb,
                       const double* pc, const double* pt, double alpha, const double* rin,
                       double* rout)
{
  const Row R = row_of(nx, ny, j, w, pb, pc, pt);
  const Index o = static_cast<Index>(j) * nx;
  const double* ri = rin + o;
  double* ro = rout + o;
  ro[0] = ri[0] - alpha * stencil7(R, 0, nx - 1, nx > 1 ? 1 : 0);
#pragma omp simd
  for (int i = 1; i < nx - 1; ++i) ro[i] = ri[i] - alpha * stencil7(R, i, i - 1, i + 1);
  if (nx > 1) ro[nx - 1] = ri[nx - 1] - alpha * stencil7(R, nx - 1, nx - 2, 0);
}

// Stage 3 on row j: adds (r, r) over the row to g and sum_f s_f r_a r_b over the -x, -y and -z
// faces of its cells to f. With A = I - S, (A r, r) = (r, r) - 2 sum_faces s_f r_a r_b; each cell
// carries its three lower faces (periodic wrap included), so every face of the grid is counted once
// and only r on the row below (j - 1) and on the plane below are needed.
inline void row_products(int nx, int ny, int j, const PlaneWeights& w, const double* rb,
                         const double* rc, double& g_out, double& f_out)
{
  const Index o = static_cast<Index>(j) * nx;
  const Index om = static_cast<Index>(j == 0 ? ny - 1 : j - 1) * nx;
  const double* __restrict x = rc + o;
  const double* __restrict xm = rc + om;
  const double* __restrict xlo = rb + o;
  const double* __restrict sxr = w.sx + o;
  const double* __restrict syr = w.sy + o;
  const double* __restrict szr = w.szb + o;
  double g = x[0] * x[0];
  double f = x[0] * (sxr[0] * x[nx - 1] + syr[0] * xm[0] + szr[0] * xlo[0]);
#pragma omp simd reduction(+ : g, f)
  for (int i = 1; i < nx; ++i) {
    g += x[i] * x[i];
    f += x[i] * (sxr[i] * x[i - 1] + syr[i] * xm[i] + szr[i] * xlo[i]);
  }
  g_out += g;
  f_out += f;
}

// Stage 2 over a whole plane.
inline void plane_update(int nx, int ny, const PlaneWeights& w, const double* pb, const double* pc,
                         const double* pt, double alpha, const double* rin, double* rout)
{
  for (int j = 0; j < ny; ++j) row_update(nx, ny, j, w, pb, pc, pt, alpha, rin, rout);
}

// Stage 3 over a whole plane, rows in order: gamma = (r, r), delta = (A r, r) of the plane.
inline void plane_products(int nx, int ny, const PlaneWeights& w, const double* rb,
                           const double* rc, double& gamma, double& delta)
{
  double g = 0.0, f = 0.0;
  for (int j = 0; j < ny; ++j) row_products(nx, ny, j, w, rb, rc, g, f);
  gamma = g;
  delta = g - 2.0 * f;
}

// The planes a slab publishes are k0, k1 - 2, k1 - 1; a one-plane slab (a column of one cell)
// publishes its only plane three times.
inline int clamp_plane(int k, int k0, int k1) { return k < k0 ? k0 : (k >= k1 ? k1 - 1 : k); }

CAKEFLOW_KERNEL_END

}  // namespace

namespace {

CAKEFLOW_KERNEL_BEGIN

// Everything one slab's pass reads (a plain struct, so the slab body can be a function of its own).
struct SweepArgs {
  int nx, ny, nz, ns;
  Index nxy;
  bool per, fold_y;
  double alpha, beta, alpha_prev;
  const double *sx, *sy, *sz;
  double *y, *r, *p;
  const double* in;
  double *out, *scratch, *sums;
};

// The z range of slab s and the plane arithmetic both passes share.
struct Slab {
  int nz, k0, k1;
  Index nxy;
  bool per, below, above;  // periodic column; planes exist under k0 / over k1 - 1

  Slab(const SweepArgs& A, Index s)
      : nz(A.nz), k0(static_cast<int>(s * A.nz / A.ns)),
        k1(static_cast<int>((s + 1) * A.nz / A.ns)), nxy(A.nxy), per(A.per), below(A.per || s > 0),
        above(A.per || s < A.ns - 1)
  {
  }
  bool owned(int k) const { return k >= k0 && k < k1; }
  // Plane k of a field: its own planes from the grid array, k0-2, k0-1 and k1 from ghost[0..2].
  const double* plane(const double* field, double* const ghost[3], int k) const
  {
    if (owned(k)) return field + k * nxy;
    if (k == k0 - 2) return ghost[0];
    if (k == k0 - 1) return ghost[1];
    return ghost[2];
  }
  // Weights of plane k (k may lie one or two planes below 0 in a periodic column).
  PlaneWeights weights(const SweepArgs& A, int k) const
  {
    const int kk = ((k % nz) + nz) % nz;
    const int top = (per && kk + 1 == nz) ? 0 : kk + 1;
    return PlaneWeights{A.sx + kk * nxy, A.sy + kk * nxy, A.sz + kk * nxy, A.sz + top * nxy};
  }
  // Neighbour planes along z; at a closed end the plane itself (its z weight is zero there).
  int lower(int k) const { return (per || k > 0) ? k - 1 : k; }
  int upper(int k) const { return (per || k < nz - 1) ? k + 1 : k; }
  // Copy r and p of plane b into the slots the neighbouring slabs read next pass (planes k0,
  // k1 - 2, k1 - 1 of slab s); one closed slab has no neighbours.
  void publish(const SweepArgs& A, Index s, int b, const double* rc, const double* pc) const
  {
    if (A.ns == 1 && !per) return;
    const int planes[3] = {k0, clamp_plane(k1 - 2, k0, k1), k1 - 1};
    for (int q = 0; q < 3; ++q) {
      if (planes[q] != b) continue;
      double* dr = A.out + (s * 6 + 2 * q) * nxy;
      double* dp = dr + nxy;
      for (Index i = 0; i < nxy; ++i) {
        dr[i] = rc[i];
        dp[i] = pc[i];
      }
    }
  }
};

// The pass over slab s. On x86-64 host builds GCC also emits an AVX2 version of it, chosen at load
// time on CPUs that have AVX2 (twice the SIMD width; no FMA, so no contraction either way).
CAKEFLOW_SIMD_CLONES
void sweep_slab(const SweepArgs& A, Index s)
{
  const int nx = A.nx, ny = A.ny, ns = A.ns;
  const Index nxy = A.nxy;
  const bool fold_y = A.fold_y;
  const double alpha = A.alpha, beta = A.beta, alpha_prev = A.alpha_prev;
  double* y = A.y;
  double* r = A.r;
  double* p = A.p;
  const double* in = A.in;
  double* scratch = A.scratch;
  double* sums = A.sums;
  const Slab S(A, s);
  const int k0 = S.k0, k1 = S.k1;
  const bool below = S.below;
  const Index sl = (s + ns - 1) % ns, su = (s + 1) % ns;
  // Published planes of a slab: 0: its k0, 1: k1 - 2, 2: k1 - 1; r then p.
  auto pub_r = [=](Index slab, int q) { return in + (slab * 6 + 2 * q) * nxy; };
  auto pub_p = [=](Index slab, int q) { return in + (slab * 6 + 2 * q + 1) * nxy; };
  // Scratch of this slab: p_i on k0-2, k0-1 and k1; r_{i+1} on k0-1.
  double* gp[3];
  for (int q = 0; q < 3; ++q) gp[q] = scratch + (s * 5 + q) * nxy;
  double* gr = scratch + (s * 5 + 3) * nxy;

  // p_i = r_i + beta p_{i-1}, plane by plane.
  auto form_p = [=](const double* rin, const double* pin, double* pout) {
    for (Index c = 0; c < nxy; ++c) pout[c] = rin[c] + beta * pin[c];
  };
  // Ghost planes from the neighbours' published values: below, p_i on k0-2 and k0-1 (for A p_i on
  // k0-1, whose r_{i+1} the -z faces of plane k0 need); above, p_i on k1 (for A p_i on k1-1).
  if (below) {
    form_p(pub_r(sl, 1), pub_p(sl, 1), gp[0]);
    form_p(pub_r(sl, 2), pub_p(sl, 2), gp[1]);
  }
  if (S.above) form_p(pub_r(su, 0), pub_p(su, 0), gp[2]);

  // Step m works row by row: stage 1 on row j of plane m, then stage 2 on row j of plane m - 1
  // (whose z-neighbour above is that row), then stage 3 on row j of plane m - 1 (which needs rows j
  // and j - 1 there); row 0's stage 3 waits for row ny - 1 (periodic y) and comes last.
  for (int m = k0; m <= k1; ++m) {
    const int b = m - 1;
    const bool s2 = b >= k0 || below;  // stage 2 on plane b (a ghost plane below the slab too)
    const bool own = b >= k0;
    double* pm = p + m * nxy;
    const double* rm = r + m * nxy;
    double* ym = y + m * nxy;
    const PlaneWeights wb = S.weights(A, b);
    const double* pl = s2 ? S.plane(p, gp, S.lower(b)) : nullptr;
    const double* pc = s2 ? S.plane(p, gp, b) : nullptr;
    const double* pu = s2 ? S.plane(p, gp, S.upper(b)) : nullptr;
    const double* rin = own ? r + b * nxy : (s2 ? pub_r(sl, 2) : nullptr);
    double* rout = own ? r + b * nxy : gr;
    const double* rc = own ? r + b * nxy : nullptr;
    const int lb = S.lower(b);
    const double* rl = own ? (lb >= k0 ? r + lb * nxy : (lb == b ? rc : gr)) : nullptr;
    double g = 0.0, f = 0.0;
    for (int j = 0; j < ny; ++j) {
      // Stage 1: p_i on row j of plane m; every second pass also y += alpha_{i-1} p_{i-1} + alpha_i p_i.
      if (m < k1) {
        const Index o = static_cast<Index>(j) * nx;
        if (fold_y) {
          for (Index c = o; c < o + nx; ++c) {
            const double pn = rm[c] + beta * pm[c];
            ym[c] += alpha_prev * pm[c] + alpha * pn;
            pm[c] = pn;
          }
        } else {
          for (Index c = o; c < o + nx; ++c) pm[c] = rm[c] + beta * pm[c];
        }
      }
      // Stage 2: A p_i on row j of plane b and r_{i+1} there (the ghost plane k0 - 1's into scratch).
      if (s2) row_update(nx, ny, j, wb, pl, pc, pu, alpha, rin, rout);
      // Stage 3: the inner products of row j of plane b.
      if (own && j > 0) row_products(nx, ny, j, wb, rl, rc, g, f);
    }
    if (own) {
      row_products(nx, ny, 0, wb, rl, rc, g, f);
      sums[3 * b] = g;
      sums[3 * b + 1] = g - 2.0 * f;
      S.publish(A, s, b, rc, p + b * nxy);
    }
  }
}

// The start of a solve over slab s, one pass with the same wavefront: y_0 = D^1/2 x, p_{-1} = 0,
// r_0 = D^-1/2 b - A y_0, and per plane (r_0, r_0), (A r_0, r_0) and (b', b'). x and b are only read,
// so the planes beyond the slab ends are recomputed from them (no published planes are needed).
void start_slab(const SweepArgs& A, const double* x, const double* rhs, const double* sd, Index s)
{
  const int nx = A.nx, ny = A.ny, nz = A.nz;
  const Index nxy = A.nxy;
  double* y = A.y;
  double* r = A.r;
  double* p = A.p;
  double* sums = A.sums;
  const Slab S(A, s);
  const int k0 = S.k0, k1 = S.k1;
  // Scratch: y_0 on k0-2, k0-1 and k1; r_0 on k0-1; D^-1/2 b of the plane being worked on.
  double* gy[3];
  for (int q = 0; q < 3; ++q) gy[q] = A.scratch + (s * 5 + q) * nxy;
  double* gr = A.scratch + (s * 5 + 3) * nxy;
  double* bs = A.scratch + (s * 5 + 4) * nxy;
  auto wrap = [=](int k) { return static_cast<Index>(((k % nz) + nz) % nz) * nxy; };
  auto form_y = [=](int k, double* out_plane) {
    const Index o = wrap(k);
    for (Index c = 0; c < nxy; ++c) out_plane[c] = sd[o + c] * x[o + c];
  };
  if (S.below) {
    form_y(k0 - 2, gy[0]);
    form_y(k0 - 1, gy[1]);
  }
  if (S.above) form_y(k1, gy[2]);

  for (int m = k0; m <= k1; ++m) {
    if (m < k1) {
      form_y(m, y + m * nxy);
      double* pm = p + m * nxy;
      for (Index c = 0; c < nxy; ++c) pm[c] = 0.0;
    }
    const int b = m - 1;
    if (b >= k0 || S.below) {
      const bool own = b >= k0;
      const Index o = wrap(b);
      double bb = 0.0;
      for (Index c = 0; c < nxy; ++c) {
        bs[c] = rhs[o + c] / sd[o + c];
        bb += bs[c] * bs[c];
      }
      plane_update(nx, ny, S.weights(A, b), S.plane(y, gy, S.lower(b)), S.plane(y, gy, b),
                   S.plane(y, gy, S.upper(b)), 1.0, bs, own ? r + b * nxy : gr);
      if (own) sums[3 * b + 2] = bb;
    }
    if (b >= k0) {
      const double* rc = r + b * nxy;
      const int lb = S.lower(b);
      const double* rl = lb >= k0 ? r + lb * nxy : (lb == b ? rc : gr);
      plane_products(nx, ny, S.weights(A, b), rl, rc, sums[3 * b], sums[3 * b + 1]);
      S.publish(A, s, b, rc, p + b * nxy);  // p_{-1} = 0 there already
    }
  }
}

CAKEFLOW_KERNEL_END

}  // namespace

namespace {
SweepArgs sweep_args(const CgWavefront& cw, double alpha, double beta, bool fold_y,
                     double alpha_prev, int parity)
{
  const FluidGrid g = cw.a.g;
  SweepArgs A;
  A.nx = g.nx;
  A.ny = g.ny;
  A.nz = g.nz;
  A.ns = cw.nslab;
  A.nxy = static_cast<Index>(g.nx) * g.ny;
  A.per = g.periodic_z();
  A.fold_y = fold_y;
  A.alpha = alpha;
  A.beta = beta;
  A.alpha_prev = alpha_prev;
  A.sx = cw.a.ax;
  A.sy = cw.a.ay;
  A.sz = cw.a.az;
  A.y = cw.y;
  A.r = cw.r;
  A.p = cw.p;
  A.in = cw.pub + static_cast<Index>(parity) * A.ns * 6 * A.nxy;
  A.out = cw.pub + static_cast<Index>(parity ^ 1) * A.ns * 6 * A.nxy;
  A.scratch = cw.scratch;
  A.sums = cw.plane_sums;
  return A;
}
}  // namespace

void cg_wavefront_start(const CgWavefront& cw, const double* x, const double* b,
                        const double* sqrt_d)
{
  const SweepArgs A = sweep_args(cw, 1.0, 0.0, false, 0.0, 1);  // publishes into pub[0]
  parallel_for(A.ns, [=](Index s) { start_slab(A, x, b, sqrt_d, s); });
}

void cg_wavefront_sweep(const CgWavefront& cw, double alpha, double beta, bool fold_y,
                        double alpha_prev, int parity)
{
  const SweepArgs A = sweep_args(cw, alpha, beta, fold_y, alpha_prev, parity);
  parallel_for(A.ns, [=](Index s) { sweep_slab(A, s); });
}

}  // namespace cakeflow::kernels
