// host/projection.cpp -- the pressure step: matrix-free preconditioned conjugate gradient on the
// variable-coefficient operator -div(K grad p) (DESIGN sec. 4; issue 3).
//
// Two preconditioners:
//  * Jacobi, applied as a symmetric scaling: CG runs on D^-1/2 A D^-1/2 (unit diagonal), which is
//    Jacobi-PCG in exact arithmetic with one array fewer to stream per iteration;
//  * geometric multigrid: one V-cycle of a cell-centred hierarchy (face weights averaged onto
//    coarse faces, mean restriction, piecewise-constant prolongation, red-black Gauss-Seidel
//    smoothing in symmetric order), so the preconditioner is symmetric and CG stays valid.
// Every reduction goes through fixed blocks summed in order: bitwise identical for any thread count.
#include <algorithm>
#include <cmath>
#include <sstream>

#include <omp.h>

#include "projection.hpp"

namespace cakeflow {

namespace {

// Coarsening factor along one axis: its smallest prime factor up to 7 (2 preferred); an axis of one
// cell, or with only larger prime factors, stays.
int coarsen_factor(int n)
{
  for (int f : {2, 3, 5, 7})
    if (n >= f && n % f == 0) return f;
  return 1;
}

// One CG iteration done: its count, the relative residual sqrt(rr) / |b| and its history.
void count_iteration(CgStats& st, double rr, double bnorm)
{
  ++st.iterations;
  st.relative_residual = bnorm > 0.0 ? std::sqrt(rr) / bnorm : 0.0;
  st.history.push_back(st.relative_residual);
}

}  // namespace

double* PressureSolver::dp(const std::vector<double>& v) const
{
  double* h = const_cast<double*>(v.data());
  return on_dev() ? device::device_ptr(h) : h;
}

StencilView PressureSolver::level_view(int l) const
{
  const Level& L = levels_[l];
  StencilView a;
  a.g = L.g;
  a.ax = dp(L.ax);
  a.ay = dp(L.ay);
  a.az = dp(L.az);
  a.diag = dp(L.diag);
  return a;
}

StencilView PressureSolver::scaled_stencil() const
{
  StencilView a;
  a.g = levels_[0].g;
  a.ax = dp(sx_);
  a.ay = dp(sy_);
  a.az = dp(sz_);
  a.unit_diag = true;
  return a;
}

// The hierarchy and every array of the solve, zero: halve every even axis until nothing halves or
// the level is small.
void PressureSolver::build_levels(const FluidGrid& g)
{
  const Index n = g.ncell();
  auto rb = [](const FluidGrid& q) {
    auto ok = [](int m) { return m == 1 || m % 2 == 0; };
    return ok(q.nx) && ok(q.ny) && (!q.periodic_z() || ok(q.nz));
  };
  levels_.clear();
  FluidGrid cur = g;
  int f[3] = {1, 1, 1};
  while (true) {
    Level L;
    L.g = cur;
    for (int d = 0; d < 3; ++d) L.f[d] = f[d];
    const Index nc = cur.ncell();
    L.ax.assign(nc, 0.0);
    L.ay.assign(nc, 0.0);
    L.az.assign(cur.nzface(), 0.0);
    L.diag.assign(nc, 0.0);
    if (!levels_.empty()) {
      L.x.assign(nc, 0.0);
      L.b.assign(nc, 0.0);
    }
    L.r.assign(nc, 0.0);
    levels_.push_back(std::move(L));
    levels_.back().rb = rb(cur);
    if (opt_.precond != Preconditioner::Multigrid || cur.ncell() <= 64) break;
    f[0] = coarsen_factor(cur.nx);
    f[1] = coarsen_factor(cur.ny);
    f[2] = coarsen_factor(cur.nz);
    if (f[0] == 1 && f[1] == 1 && f[2] == 1) break;
    FluidGrid next = cur;
    next.nx /= f[0];
    next.ny /= f[1];
    next.nz /= f[2];
    for (int d = 0; d < 3; ++d) next.h[d] *= f[d];
    cur = next;
  }
  sx_.assign(n, 0.0);
  sy_.assign(n, 0.0);
  sz_.assign(g.nzface(), 0.0);
  sqrt_d_.assign(n, 0.0);
  r_.assign(n, 0.0);
  z_.assign(n, 0.0);
  p0_.assign(n, 0.0);
  p1_.assign(n, 0.0);
  q_.assign(n, 0.0);
  blocks_.assign(reduction_blocks(n), 0.0);
}

// Device path: every array of the hierarchy and the solve resident from now on.
void PressureSolver::map_levels()
{
  bb_.assign(levels_[0].g.ncell(), 0.0);
  for (Level& L : levels_)
    for (auto* a : {&L.ax, &L.ay, &L.az, &L.diag, &L.x, &L.b, &L.r})
      if (!a->empty()) mirror_.add(*a);
  for (auto* a : {&sx_, &sy_, &sz_, &sqrt_d_, &r_, &z_, &p0_, &p1_, &q_, &blocks_, &bb_})
    mirror_.add(*a);
}

void PressureSolver::set_operator(const FluidGrid& g, const double* kx, const double* ky,
                                  const double* kz, const CgOptions& opt)
{
  // The device path keeps its resident hierarchy while the grid and the preconditioner stay.
  const bool keep = on_dev() && !mirror_.empty() && opt.precond == opt_.precond &&
                    levels_[0].g.nx == g.nx && levels_[0].g.ny == g.ny && levels_[0].g.nz == g.nz;
  opt_ = opt;
  // Without an outlet (p = 0) face the operator has the constants as its null space.
  singular_ = g.periodic_z() || (g.bottom != ZBoundary::Outlet && g.top != ZBoundary::Outlet);
  const Index n = g.ncell();
  if (!keep) {
    mirror_.release();
    build_levels(g);
    if (on_dev()) map_levels();
  }

  // Finest level: a = K / h^2 and its diagonal; coarser levels by averaging face weights.
  Level& L0 = levels_[0];
  kernels::poisson_stencil(g, kx, ky, kz, dp(L0.ax), dp(L0.ay), dp(L0.az), dp(L0.diag));
  for (std::size_t l = 1; l < levels_.size(); ++l) {
    Level& C = levels_[l];
    kernels::coarsen_stencil(level_view(static_cast<int>(l) - 1), C.g, C.f, dp(C.ax), dp(C.ay),
                             dp(C.az), dp(C.diag));
  }

  // Jacobi-scaled operator for the Jacobi preconditioner.
  kernels::poisson_scaled_stencil(level_view(0), dp(sx_), dp(sy_), dp(sz_));
  if (on_dev()) {
    double* sd = dp(sqrt_d_);
    const double* d = dp(L0.diag);
    parallel_for(n, [=](Index c) { sd[c] = std::sqrt(d[c]); });
  } else {
    for (Index c = 0; c < n; ++c) sqrt_d_[c] = std::sqrt(L0.diag[c]);
  }
}

double PressureSolver::sum_blocks(const std::vector<double>& blocks, Index n) const
{
  double s = 0.0;
  const Index nb = reduction_blocks(n);
  for (Index b = 0; b < nb; ++b) s += blocks[b];
  return s;
}

// sum_blocks of the block partials just written into blocks_ (on the device path copied down
// first: reduction_blocks(n) doubles).
double PressureSolver::block_sum(Index n)
{
  if (on_dev()) {
    device::to_host(blocks_.data(), reduction_blocks(n));
    ++reduction_copies_;
  }
  return sum_blocks(blocks_, n);
}

void PressureSolver::remove_mean(Index n, double* x)
{
  // Mean through fixed blocks summed in order (deterministic), then subtract.
  double s = 0.0;
  if (on_dev()) {  // the same block partials, formed on the device
    kernels::sum_blocks(n, x, dp(blocks_));
    s = block_sum(n);
  }
  for (Index b = 0; !on_dev() && b < reduction_blocks(n); ++b) {
    const Index end = std::min<Index>((b + 1) * kReductionBlock, n);
    double t = 0.0;
    for (Index c = b * kReductionBlock; c < end; ++c) t += x[c];
    s += t;
  }
  const double mean = s / static_cast<double>(n);
  parallel_for(n, [=](Index c) { x[c] -= mean; });
}

// One V-cycle on level l: the right-hand side is in levels_[l].b (level 0: r_), the correction
// goes to levels_[l].x (level 0: z_), starting from zero.
void PressureSolver::vcycle(int l)
{
  Level& L = levels_[l];
  const StencilView a = level_view(l);
  const Index n = L.g.ncell();
  double* x = l == 0 ? dp(z_) : dp(L.x);
  const double* b = l == 0 ? dp(r_) : dp(L.b);
  double* lr = dp(L.r);
  parallel_for(n, [=](Index c) { x[c] = 0.0; });
  const bool coarsest = l + 1 == static_cast<int>(levels_.size());
  const int pre = coarsest ? opt_.coarse_sweeps : opt_.pre_smooth;
  const int post = coarsest ? opt_.coarse_sweeps : opt_.post_smooth;
  // Pre-smoothing red then black; post-smoothing black then red: the cycle is symmetric. Levels
  // with odd periodic counts use damped Jacobi (symmetric by itself).
  auto smooth = [&](int sweeps, bool reverse) {
    for (int s = 0; s < sweeps; ++s) {
      if (!L.rb) {
        kernels::smooth_jacobi(a, b, x, lr, 0.8);
        continue;
      }
      kernels::smooth_rb(a, b, x, reverse ? 1 : 0);
      kernels::smooth_rb(a, b, x, reverse ? 0 : 1);
    }
  };
  smooth(pre, false);
  if (!coarsest) {
    Level& C = levels_[l + 1];
    kernels::stencil_residual(a, x, b, lr);
    kernels::restrict_mean(L.g, C.g, C.f, lr, dp(C.b));
    vcycle(l + 1);
    kernels::prolong_add(L.g, C.g, C.f, dp(C.x), x);
  }
  smooth(post, true);
}

CgStats PressureSolver::solve(const double* b, double* x)
{
  CgStats s = opt_.precond == Preconditioner::Multigrid
                  ? solve_multigrid(b, x)
                  : (on_dev() ? solve_jacobi_device(b, x) : solve_jacobi(b, x));
  if (!s.converged) {
    std::ostringstream m;
    m << "pressure CG did not converge: relative residual " << s.relative_residual << " after "
      << s.iterations << " iterations (tolerance " << opt_.tolerance << ", limit "
      << opt_.max_iterations << ")";
    throw CgNotConverged(m.str(), s);
  }
  return s;
}

// Jacobi-PCG as plain CG on the scaled system  (D^-1/2 A D^-1/2) y = D^-1/2 b,  x = D^-1/2 y, one
// streaming pass per iteration (Chronopoulos-Gear recurrences, kernels/pressure_cg.cpp).
CgStats PressureSolver::solve_jacobi(const double* b, double* x)
{
  const StencilView a = scaled_stencil();
  const FluidGrid& g = a.g;
  const Index n = g.ncell();
  const Index nxy = static_cast<Index>(g.nx) * g.ny;
  CgStats st;
  double* r = r_.data();
  double* y = z_.data();
  double* p = p0_.data();
  const double* sd = sqrt_d_.data();
  // A singular operator (constants in its null space) needs a right-hand side of zero sum.
  std::vector<double> bb;
  const double* bp = b;
  if (singular_) {
    bb.assign(b, b + n);
    remove_mean(n, bb.data());
    bp = bb.data();
  }

  // Slabs of at least two planes, one per thread unless the options fix the count.
  const int want = opt_.slabs > 0 ? opt_.slabs : omp_get_max_threads();
  kernels::CgWavefront cw;
  cw.a = a;
  cw.y = y;
  cw.r = r;
  cw.p = p;
  cw.nslab = std::max(1, std::min(want, g.nz / 2));
  pub_.resize(static_cast<std::size_t>(2 * cw.nslab * 6 * nxy));
  scratch_.resize(static_cast<std::size_t>(cw.nslab * 5 * nxy));
  plane_sums_.assign(static_cast<std::size_t>(3 * g.nz), 0.0);
  cw.pub = pub_.data();
  cw.scratch = scratch_.data();
  cw.plane_sums = plane_sums_.data();
  auto plane_sum = [&](int which) {
    double t = 0.0;
    for (int k = 0; k < g.nz; ++k) t += plane_sums_[3 * k + which];
    return t;
  };

  // y0 = D^1/2 x0, p_{-1} = 0, r0 = D^-1/2 b - A' y0, gamma_0 = (r0, r0), delta_0 = (A' r0, r0).
  kernels::cg_wavefront_start(cw, x, bp, sd);
  const double bnorm = std::sqrt(plane_sum(2));
  double gamma = plane_sum(0);
  const double delta0 = plane_sum(1);
  const double target = opt_.tolerance * (bnorm > 0.0 ? bnorm : 1.0);
  st.relative_residual = bnorm > 0.0 ? std::sqrt(gamma) / bnorm : 0.0;

  // y is updated on every second pass, for that pass and the one before it (alpha_pending).
  double alpha = gamma / delta0, beta = 0.0, alpha_pending = 0.0;
  bool pending = false;
  int parity = 0;
  while (std::sqrt(gamma) > target && st.iterations < opt_.max_iterations) {
    kernels::cg_wavefront_sweep(cw, alpha, beta, pending, alpha_pending, parity);
    pending = !pending;
    alpha_pending = alpha;
    parity ^= 1;
    const double gamma_new = plane_sum(0), delta = plane_sum(1);
    // beta_{i+1} = gamma_{i+1} / gamma_i; alpha_{i+1} = gamma_{i+1} / (p_{i+1}, A p_{i+1}), the
    // denominator expanded as delta_{i+1} - beta_{i+1} gamma_{i+1} / alpha_i.
    beta = gamma_new / gamma;
    const double pap = delta - beta * gamma_new / alpha;
    alpha = gamma_new / pap;
    gamma = gamma_new;
    count_iteration(st, gamma, bnorm);
  }
  st.converged = std::sqrt(gamma) <= target;
  // x = D^-1/2 y, with the last pass's y update if it is still pending (p holds that pass's p).
  const double ap = pending ? alpha_pending : 0.0;
  parallel_for(n, [=](Index c) { x[c] = (y[c] + ap * p[c]) / sd[c]; });
  if (singular_) remove_mean(n, x);
  return st;
}

PressureSolver::CgStart PressureSolver::cg_start(const StencilView& a, const double* b,
                                                 const double* x, CgStats& st)
{
  const Index n = a.g.ncell();
  double* r = dp(r_);
  double* blk = dp(blocks_);
  double* p = dp(p0_);
  CgStart s;
  kernels::dot_blocks(n, b, b, blk);
  s.bnorm = std::sqrt(block_sum(n));
  kernels::stencil_residual(a, x, b, r);
  kernels::dot_blocks(n, r, r, blk);
  s.rr = block_sum(n);
  s.target = opt_.tolerance * (s.bnorm > 0.0 ? s.bnorm : 1.0);
  st.relative_residual = s.bnorm > 0.0 ? std::sqrt(s.rr) / s.bnorm : 0.0;
  parallel_for(n, [=](Index c) { p[c] = 0.0; });
  return s;
}

// PCG with one multigrid V-cycle as the preconditioner. The same kernels and the same order of
// every sum on the host and the device path (there b and x are device addresses).
CgStats PressureSolver::solve_multigrid(const double* b, double* x)
{
  const StencilView a = level_view(0);
  const Index n = a.g.ncell();
  CgStats st;
  double* r = dp(r_);
  double* z = dp(z_);
  double* blk = dp(blocks_);
  double* q = dp(q_);
  std::vector<double> bb;
  double* bp;
  if (on_dev()) {
    bp = dp(bb_);
    parallel_for(n, [=](Index c) { bp[c] = b[c]; });
  } else {
    bb.assign(b, b + n);
    bp = bb.data();
  }
  if (singular_) remove_mean(n, bp);
  const CgStart s0 = cg_start(a, bp, x, st);
  const double bnorm = s0.bnorm, target = s0.target;
  double rr = s0.rr;
  double* pold = dp(p0_);
  double* pnew = dp(p1_);
  double beta = 0.0, rz = 0.0;
  while (std::sqrt(rr) > target && st.iterations < opt_.max_iterations) {
    vcycle(0);  // z = M^-1 r
    if (singular_) remove_mean(n, z);
    kernels::dot_blocks(n, r, z, blk);
    const double rz_new = block_sum(n);
    beta = st.iterations == 0 ? 0.0 : rz_new / rz;
    rz = rz_new;
    kernels::cg_direction_apply(a, z, pold, beta, pnew, q, blk);
    const double pq = block_sum(n);
    const double alpha = rz / pq;
    kernels::cg_update(n, alpha, pnew, q, x, r, blk);
    rr = block_sum(n);
    std::swap(pold, pnew);
    count_iteration(st, rr, bnorm);
  }
  st.converged = std::sqrt(rr) <= target;
  if (singular_) remove_mean(n, x);
  return st;
}

// The device form of the Jacobi path: plain CG (Hestenes-Stiefel) on the scaled system
// (D^-1/2 A D^-1/2) y = D^-1/2 b, x = D^-1/2 y, from the same kernels as the multigrid path and
// block reductions in a fixed order (two device runs are bitwise equal; against the host's
// Chronopoulos-Gear wavefront it differs by round-off within the tolerance).
CgStats PressureSolver::solve_jacobi_device(const double* b, double* x)
{
  const StencilView a = scaled_stencil();
  const Index n = a.g.ncell();
  CgStats st;
  double* r = dp(r_);
  double* y = dp(z_);
  double* q = dp(q_);
  double* blk = dp(blocks_);
  double* bs = dp(bb_);
  const double* sd = dp(sqrt_d_);
  parallel_for(n, [=](Index c) { bs[c] = b[c]; });
  if (singular_) remove_mean(n, bs);
  parallel_for(n, [=](Index c) {
    bs[c] = bs[c] / sd[c];
    y[c] = sd[c] * x[c];
  });
  const CgStart s0 = cg_start(a, bs, y, st);
  const double bnorm = s0.bnorm, target = s0.target;
  double rr = s0.rr;
  double* pold = dp(p0_);
  double* pnew = dp(p1_);
  double rr_old = rr;
  while (std::sqrt(rr) > target && st.iterations < opt_.max_iterations) {
    const double beta = st.iterations == 0 ? 0.0 : rr / rr_old;
    kernels::cg_direction_apply(a, r, pold, beta, pnew, q, blk);
    const double alpha = rr / block_sum(n);
    kernels::cg_update(n, alpha, pnew, q, y, r, blk);
    rr_old = rr;
    rr = block_sum(n);
    std::swap(pold, pnew);
    count_iteration(st, rr, bnorm);
  }
  st.converged = std::sqrt(rr) <= target;
  parallel_for(n, [=](Index c) { x[c] = y[c] / sd[c]; });
  if (singular_) remove_mean(n, x);
  return st;
}

}  // namespace cakeflow
