// host/coupling.cpp -- the coupling schedule of host/coupling.hpp.
#include "coupling.hpp"

#include <cmath>
#include <stdexcept>

namespace cakeflow {

Coupling::Coupling(DemSystem& dem, FluidSolver& fluid, const DragParams& d)
    : drag(d), dem_(dem), fluid_(fluid)
{
  const Index n = dem.particles.size();
  Id max_id = -1;
  for (Id id : dem.particles.id) max_id = std::max(max_id, id);
  const std::size_t nid = static_cast<std::size_t>(max_id + 1);
  for (auto* a : {&ux, &uy, &uz, &fx, &fy, &fz, &beta}) a->assign(nid, 0.0);
  eps.assign(nid, 1.0);
  dmean.assign(nid, 0.0);
  for (auto& a : self_u) a.assign(nid, 0.0);
  self_eps.assign(nid, 0.0);
  const Index nc = fluid.grid.ncell();
  for (auto* a : {&solid, &mass, &mass_over_d, &cell_dmean, &beta_sum, &beta_v[0], &beta_v[1],
                  &beta_v[2], &cux_, &cuy_, &cuz_, &gpx_, &gpy_, &gpz_})
    a->assign(nc, 0.0);
  cell_of_.assign(n, 0);
  cell_start_.assign(nc + 1, 0);
  order_.assign(n, 0);
  // The 29 points must stay within the neighbouring cells: R < h on every axis.
  double rmax = 0.0;
  for (double r : dem.particles.radius) rmax = std::max(rmax, r);
  for (int a = 0; a < 3; ++a)
    if (rmax >= fluid.grid.h[a])
      throw std::runtime_error("fluid cell size " + std::to_string(fluid.grid.h[a]) +
                               " m is not larger than the largest particle radius");
  // The deposition, sampling and fluid kernels run on the host (under HostScope); with the DEM on
  // an offload device (CAKEFLOW_DEVICE=gpu) the per-particle samples that its end-of-step pass
  // reads are resident there, sized once here, and copied up after every change (to_device).
  for (auto* a : {&ux, &uy, &uz, &eps, &dmean, &fx, &fy, &fz, &beta})
    device::enter(a->data(), static_cast<Index>(a->size()));
  dem.fluid_forces = particle_view();  // device addresses where the DEM runs on a device
  fluid.use_device();  // the fluid step on the device too; u, v, w, p come down in sample()
}

Coupling::~Coupling()
{
  dem_.fluid_forces = ParticleFluidView{};
  for (auto* a : {&ux, &uy, &uz, &eps, &dmean, &fx, &fy, &fz, &beta})
    device::exit(a->data(), static_cast<Index>(a->size()));
}

void Coupling::to_device()
{
  for (auto* a : {&ux, &uy, &uz, &eps, &dmean, &fx, &fy, &fz, &beta})
    device::to_device(a->data(), static_cast<Index>(a->size()));
}

ParticleFluidView Coupling::particle_view()
{
  using device::device_ptr;
  ParticleFluidView v;
  v.ux = device_ptr(ux.data());
  v.uy = device_ptr(uy.data());
  v.uz = device_ptr(uz.data());
  v.eps = device_ptr(eps.data());
  v.dmean = device_ptr(dmean.data());
  v.fx = device_ptr(fx.data());
  v.fy = device_ptr(fy.data());
  v.fz = device_ptr(fz.data());
  v.beta = device_ptr(beta.data());
  if (bodies) v.volume = bodies->id_volume.data();  // host only: bodies run on the host
  return v;
}

void Coupling::sort_by_cell()
{
  const ParticleSoA& p = dem_.particles;
  const FluidGrid& g = fluid_.grid;
  const Index n = p.size();
  for (Index i = 0; i < n; ++i) {
    int ci = static_cast<int>(std::floor((p.x[i] - g.lo[0]) / g.h[0]));
    int cj = static_cast<int>(std::floor((p.y[i] - g.lo[1]) / g.h[1]));
    int ck = static_cast<int>(std::floor((p.z[i] - g.lo[2]) / g.h[2]));
    ci = std::clamp(ci, 0, g.nx - 1);
    cj = std::clamp(cj, 0, g.ny - 1);
    ck = std::clamp(ck, 0, g.nz - 1);
    cell_of_[i] = static_cast<int>(g.cell(ci, cj, ck));
  }
  kernels::counting_sort(cell_of_.data(), n, g.ncell(), cell_start_.data(), order_.data());
}

void Coupling::deposit()
{
  device::HostScope host;
  dem_.sync_host();
  fluid_.sync_host(FluidSync::Coupling);  // cell_fields reads u, v, w, p (current after sample)
  const FluidGrid& g = fluid_.grid;
  const Index nc = g.ncell();
  sort_by_cell();
  const CellParticles cp{cell_start_.data(), order_.data()};
  ParticleView pv = dem_.particles.view();
  // Eqs. 2.71-2.73 and 2.15: void fraction and <d> per cell.
  kernels::deposit_volume(pv, g, cp, linear_weights, solid.data(), mass.data(), mass_over_d.data(),
                          bodies ? bodies->id_volume.data() : nullptr,
                          bodies ? bodies->id_mass.data() : nullptr);
  const double vcell = g.volume();
  fluid_.eps_old = fluid_.eps;
  for (Index c = 0; c < nc; ++c) {
    fluid_.eps[c] = std::max(1.0 - solid[c] / vcell, drag.eps_min);
    cell_dmean[c] = mass_over_d[c] > 0.0 ? mass[c] / mass_over_d[c] : 0.0;
  }
  if (first_) {
    fluid_.eps_old = fluid_.eps;
    first_ = false;
  }
  // Drag coefficients at the fluid as it is now, then Eq. 2.75's cell coefficient and <V>.
  kernels::cell_fields(fluid_.view(), fluid_.props, cux_.data(), cuy_.data(), cuz_.data(),
                       gpx_.data(), gpy_.data(), gpz_.data());
  kernels::sample_fluid(pv, g, linear_weights, cux_.data(), cuy_.data(), cuz_.data(),
                        fluid_.eps.data(), cell_dmean.data(), gpx_.data(), gpy_.data(), gpz_.data(),
                        particle_view());
  correct_self_induced();
  drag_coefficients();
  kernels::deposit_drag(pv, particle_view(), g, cp, linear_weights, beta_sum.data(),
                        beta_v[0].data(), beta_v[1].data(), beta_v[2].data(), self_u[0].data(),
                        self_u[1].data(), self_u[2].data());
  for (Index c = 0; c < nc; ++c) {
    const double b = beta_sum[c];
    fluid_.beta[c] = b / vcell;
    fluid_.upx[c] = b > 0.0 ? beta_v[0][c] / b : 0.0;
    fluid_.upy[c] = b > 0.0 ? beta_v[1][c] / b : 0.0;
    fluid_.upz[c] = b > 0.0 ? beta_v[2][c] / b : 0.0;
  }
  to_device();
}

void Coupling::sample()
{
  device::HostScope host;
  fluid_.sync_host(FluidSync::Coupling);  // the device path's new u, v, w, p for the sampling
  kernels::cell_fields(fluid_.view(), fluid_.props, cux_.data(), cuy_.data(), cuz_.data(),
                       gpx_.data(), gpy_.data(), gpz_.data());
  kernels::sample_fluid(dem_.particles.view(), fluid_.grid, linear_weights, cux_.data(),
                        cuy_.data(), cuz_.data(), fluid_.eps.data(), cell_dmean.data(), gpx_.data(),
                        gpy_.data(), gpz_.data(), particle_view());
  correct_self_induced();
  // The coefficient the next N_c DEM steps use, at the new fluid velocity.
  drag_coefficients();
  to_device();
}

void Coupling::correct_self_induced()
{
  // pf.beta still holds the coefficient of the last interval: the drag the particle exerts
  if (drag.self_induced)
    kernels::correct_self_induced(dem_.particles.view(), fluid_.grid, linear_weights, drag,
                                  particle_view(), self_u[0].data(), self_u[1].data(),
                                  self_u[2].data(), self_eps.data());
}

void Coupling::drag_coefficients()
{
  if (bodies) bodies->coefficients(dem_.particles, dem_.bodies, particle_view(), drag);
  else kernels::drag_coefficients(dem_.particles.view(), particle_view(), drag);
}

void Coupling::fluid_step(double dt_f)
{
  deposit();
  fluid_.step(dt_f);
  sample();
}

void Coupling::total_fluid_force(double out[3])
{
  out[0] = out[1] = out[2] = 0.0;
  const ParticleSoA& p = dem_.particles;
  for (Index i = 0; i < p.size(); ++i) {
    const Id id = p.id[i];
    const double b = beta[id];
    out[0] += b * (ux[id] - p.vx[i]) + fx[id];
    out[1] += b * (uy[id] - p.vy[i]) + fy[id];
    out[2] += b * (uz[id] - p.vz[i]) + fz[id];
  }
}

}  // namespace cakeflow
