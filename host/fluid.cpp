// host/fluid.cpp -- FluidSolver: one projection step of Model A on the MAC grid (sec. 2.3, 2.7).
//
// Host path: the fluid kernels run on the host threads (device::HostScope). Device path
// (use_device, host/fluid.hpp): the same kernels in target regions over resident arrays, the
// reductions by blocks whose partials come down to be summed in the host's order.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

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

FluidSolver::~FluidSolver()
{
  // CAKEFLOW_FLUID_SYNCS=1: the copies of the device path on stderr (tests/test_device.cpp).
  const char* e = std::getenv("CAKEFLOW_FLUID_SYNCS");
  if (use_device_ && e && e[0] == '1')
    std::fprintf(stderr,
                 "cakeflow: fluid syncs: map %ld, inputs up %ld, fields down coupling %ld output "
                 "%ld check %ld, reduction copies %ld\n",
                 syncs_.map, syncs_.inputs_up, syncs_.down[0], syncs_.down[1], syncs_.down[2],
                 syncs_.reductions + solver_.reduction_copies());
}

void FluidSolver::use_device()
{
  if (!device::present()) return;
  use_device_ = true;
  solver_.use_device();
}

double* FluidSolver::dev(std::vector<double>& a) const { return device::device_ptr(a.data()); }

FluidView FluidSolver::device_view()
{
  FluidView f;
  f.g = grid;
  f.u = dev(u);
  f.v = dev(v);
  f.w = dev(w);
  f.p = dev(p);
  f.eps = dev(eps);
  f.eps_old = dev(eps_old);
  f.beta = dev(beta);
  f.upx = dev(upx);
  f.upy = dev(upy);
  f.upz = dev(upz);
  f.fx = dev(fx);
  f.fy = dev(fy);
  f.fz = dev(fz);
  return f;
}

std::vector<std::vector<double>*> FluidSolver::fields() { return {&u, &v, &w, &p}; }

std::vector<std::vector<double>*> FluidSolver::inputs()
{
  return {&eps, &eps_old, &beta, &upx, &upy, &upz, &fx, &fy, &fz};
}

void FluidSolver::sync_host(FluidSync why) const
{
  if (!host_stale_ && !inputs_host_stale_) return;
  FluidSolver& self = const_cast<FluidSolver&>(*this);
  if (host_stale_)
    for (auto* a : self.fields()) device::to_host(a->data(), static_cast<Index>(a->size()));
  if (inputs_host_stale_)
    for (auto* a : self.inputs()) device::to_host(a->data(), static_cast<Index>(a->size()));
  ++syncs_.down[static_cast<int>(why)];
  host_stale_ = inputs_host_stale_ = false;
}

bool FluidSolver::make_resident()
{
  if (!use_device_) return false;
  if (mirror_.empty()) {  // everything resident, with its host values
    red_.assign(std::max<Index>(1, reduction_blocks(grid.nzface())), 0.0);
    for (auto* a : fields()) mirror_.add(*a);
    for (auto* a : inputs()) mirror_.add(*a);
    for (auto* a : {&us_, &vs_, &ws_, &kx_, &ky_, &kz_, &rhs_, &red_}) mirror_.add(*a);
    ++syncs_.map;
    return true;
  }
  if (device_fields_stale_) {  // a host step ran (HostScope): its u, v, w, p up
    for (auto* a : fields()) device::to_device(a->data(), static_cast<Index>(a->size()));
    ++syncs_.inputs_up;
    device_fields_stale_ = false;
  }
  return false;
}

void FluidSolver::inputs_written_on_device()
{
  inputs_on_device_ = true;
  inputs_host_stale_ = true;
}

void FluidSolver::inputs_written_on_host()
{
  inputs_on_device_ = false;
  inputs_host_stale_ = false;
}

// The step of step() on the device: the host-written inputs up (unless the coupling wrote them
// there), then every kernel in target regions; u, v, w, p stay there (host_stale_) until sync_host.
const CgStats& FluidSolver::step_device(double dt)
{
  if (!make_resident() && !inputs_on_device_) {
    for (auto* a : inputs()) device::to_device(a->data(), static_cast<Index>(a->size()));
    ++syncs_.inputs_up;
  }
  inputs_on_device_ = false;  // the next step's inputs: the host's unless written there again
  FluidView f = device_view();
  double *us = dev(us_), *vs = dev(vs_), *ws = dev(ws_), *kx = dev(kx_), *ky = dev(ky_),
         *kz = dev(kz_), *rhs = dev(rhs_);
  kernels::fluid_predict(f, props, dt, us, vs, ws);
  kernels::fluid_boundary_faces(f, props, dt, ws);
  kernels::poisson_face_coefficients(f, props, dt, kx, ky, kz);
  kernels::projection_rhs(f, us, vs, ws, dt, rhs);
  {  // a diagnostic (tests): by blocks here, a serial sum on the host (round-off apart)
    const Index nc = grid.ncell();
    kernels::dot_blocks(nc, rhs, rhs, dev(red_));
    device::to_host(red_.data(), reduction_blocks(nc));
    ++syncs_.reductions;
    double s = 0.0;
    for (Index b = 0; b < reduction_blocks(nc); ++b) s += red_[b];
    pre_div_ = std::sqrt(s);
  }
  solver_.set_operator(grid, kx, ky, kz, cg_opt_);
  host_stale_ = true;  // from here the device's p (and then u, v, w) are newer
  cg_stats_ = solver_.solve(rhs, f.p);
  kernels::projection_correct(f, kx, ky, kz, us, vs, ws);
  return cg_stats_;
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
  if (use_device_ && device::active()) return step_device(dt);
  // A host step of a device-path solver (inside a HostScope): on current host copies, and the
  // device's copies of u, v, w, p are refreshed at the next device step. No-ops on the host path.
  sync_host(FluidSync::Output);
  if (!mirror_.empty()) device_fields_stale_ = true;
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
  sync_host(FluidSync::Output);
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
  if (on_device())  // the same maximum from the device's block maxima
    return std::max({blocks_max(u, 1.0), blocks_max(v, 1.0), blocks_max(w, 1.0)});
  sync_host(FluidSync::Output);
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

// Device path: max over the entries of a resident array of |x| / h, from block maxima (a maximum
// does not depend on the order: the host loop's value).
double FluidSolver::blocks_max(const std::vector<double>& a, double h) const
{
  const Index n = static_cast<Index>(a.size());
  double* blk = device::device_ptr(red_.data());
  kernels::abs_max_blocks(n, device::device_ptr(const_cast<double*>(a.data())), h, blk);
  device::to_host(red_.data(), reduction_blocks(n));
  ++syncs_.reductions;
  double m = 0.0;
  for (Index b = 0; b < reduction_blocks(n); ++b) m = std::max(m, red_[b]);
  return m;
}

bool FluidSolver::fields_flagged(double dt_f, double limit) const
{
  const struct {
    const std::vector<double>* a;
    double h;
  } fields[] = {{&p, 0.0},       {&eps, 0.0},     {&beta, 0.0},
                {&u, grid.h[0]}, {&v, grid.h[1]}, {&w, grid.h[2]}};
  for (const auto& f : fields) {
    const Index n = static_cast<Index>(f.a->size());
    kernels::flag_blocks(n, device::device_ptr(const_cast<double*>(f.a->data())), dt_f, limit, f.h,
                         device::device_ptr(red_.data()));
    device::to_host(red_.data(), reduction_blocks(n));
    ++syncs_.reductions;
    for (Index b = 0; b < reduction_blocks(n); ++b)
      if (red_[b] != 0.0) return true;
  }
  return false;
}

double FluidSolver::stable_dt(double courant) const
{
  double cfl = 0.0;  // max over faces of |u| / h, per axis (Eq. 2.66)
  if (on_device()) {
    cfl = std::max({blocks_max(u, grid.h[0]), blocks_max(v, grid.h[1]), blocks_max(w, grid.h[2])});
  } else {
    sync_host(FluidSync::Check);
    for (double x : u) cfl = std::max(cfl, std::fabs(x) / grid.h[0]);
    for (double x : v) cfl = std::max(cfl, std::fabs(x) / grid.h[1]);
    for (double x : w) cfl = std::max(cfl, std::fabs(x) / grid.h[2]);
  }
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
