// host/fluid.cpp -- FluidSolver: one projection step of Model A on the MAC grid (sec. 2.3, 2.7).
//
// The fluid kernels run on the host threads in this version (device::HostScope): their arrays are
// not yet resident on an offload device (the coupling issue maps them with the particles).
#include <algorithm>
#include <cmath>

#include "fluid.hpp"

namespace cakeflow {

FluidSolver::FluidSolver(const FluidGrid& g, const FluidProps& pr, const CgOptions& cg)
    : grid(g), props(pr), cg_opt_(cg)
{
  const Index nc = g.ncell(), nz = g.nzface();
  u.assign(nc, 0.0);
  v.assign(nc, 0.0);
  w.assign(nz, 0.0);
  p.assign(nc, 0.0);
  eps.assign(nc, 1.0);
  eps_old.assign(nc, 1.0);
  beta.assign(nc, 0.0);
  for (auto* a : {&upx, &upy, &upz, &fx, &fy, &fz}) a->assign(nc, 0.0);
  us_.assign(nc, 0.0);
  vs_.assign(nc, 0.0);
  ws_.assign(nz, 0.0);
  kx_.assign(nc, 0.0);
  ky_.assign(nc, 0.0);
  kz_.assign(nz, 0.0);
  rhs_.assign(nc, 0.0);
}

FluidView FluidSolver::view()
{
  FluidView f;
  f.g = grid;
  f.u = u.data();
  f.v = v.data();
  f.w = w.data();
  f.p = p.data();
  f.eps = eps.data();
  f.eps_old = eps_old.data();
  f.beta = beta.data();
  f.upx = upx.data();
  f.upy = upy.data();
  f.upz = upz.data();
  f.fx = fx.data();
  f.fy = fy.data();
  f.fz = fz.data();
  return f;
}

const CgStats& FluidSolver::step(double dt)
{
  device::HostScope host;
  FluidView f = view();
  // Predictor: explicit advection and viscous stress, drag implicit in u (Eq. 2.75 split).
  kernels::fluid_predict(f, props, dt, us_.data(), vs_.data(), ws_.data());
  kernels::fluid_boundary_faces(f, props, dt, ws_.data());
  // Pressure equation div(K grad p) = div(eps u*) + d eps/dt, solved from the last pressure.
  kernels::poisson_face_coefficients(f, props, dt, kx_.data(), ky_.data(), kz_.data());
  kernels::projection_rhs(f, us_.data(), vs_.data(), ws_.data(), dt, rhs_.data());
  {
    double s = 0.0;
    for (double b : rhs_) s += b * b;
    pre_div_ = std::sqrt(s);
  }
  solver_.set_operator(grid, kx_.data(), ky_.data(), kz_.data(), cg_opt_);
  cg_stats_ = solver_.solve(rhs_.data(), p.data());
  // Correction: u = u* - (K / eps) grad p.
  kernels::projection_correct(f, kx_.data(), ky_.data(), kz_.data(), us_.data(), vs_.data(),
                              ws_.data());
  return cg_stats_;
}

double FluidSolver::continuity_norm(double dt) const
{
  device::HostScope host;
  FluidSolver& self = const_cast<FluidSolver&>(*this);
  std::vector<double> r(grid.ncell(), 0.0);
  kernels::continuity_residual(self.view(), dt, r.data());
  double s = 0.0;
  for (double x : r) s += x * x;
  return std::sqrt(s);
}

double FluidSolver::max_speed() const
{
  double m = 0.0;
  for (const auto* a : {&u, &v, &w})
    for (double x : *a) m = std::max(m, std::fabs(x));
  return m;
}

double FluidSolver::viscous_dt() const
{
  const double nu = props.mu / props.rho;
  double inv_h2 = 0.0;
  for (int d = 0; d < 3; ++d) inv_h2 += 1.0 / (grid.h[d] * grid.h[d]);
  return kViscousSafety / (2.0 * nu * inv_h2);
}

double FluidSolver::stable_dt(double courant) const
{
  double cfl = 0.0;  // max over faces of |u| / h, per axis (Eq. 2.66)
  for (double x : u) cfl = std::max(cfl, std::fabs(x) / grid.h[0]);
  for (double x : v) cfl = std::max(cfl, std::fabs(x) / grid.h[1]);
  for (double x : w) cfl = std::max(cfl, std::fabs(x) / grid.h[2]);
  const double dt_cfl = cfl > 0.0 ? courant / (kCflAxes * cfl) : 1e300;
  return std::min(viscous_dt(), dt_cfl);
}

double FluidSolver::stable_dt_at(double courant, double superficial_speed, double void_fraction,
                                 double margin) const
{
  const double h_min = std::min({grid.h[0], grid.h[1], grid.h[2]});
  const double dt_cfl = courant * h_min / (kCflAxes * margin * superficial_speed / void_fraction);
  return std::min(viscous_dt(), dt_cfl);
}

}  // namespace cakeflow
