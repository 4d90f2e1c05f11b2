// host/coupling.cpp -- the coupling schedule of host/coupling.hpp.
//
// Device path (on_device): every kernel of the schedule runs in target regions over arrays that
// stay resident from the constructor on (the coupling's own) or from the first step (the DEM's and
// the fluid's); the fluid's inputs are written there (FluidSolver::inputs_written_on_device) and
// the per-particle samples stay there for the DEM's fluid force. The host copies are brought down
// only when the host reads them (sync_host; output, checks, a particle source). Host path: the same
// kernels on the host copies (HostScope), with the copies of an offload run's device kept current.
#include "coupling.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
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
  sort_scratch_.assign(kernels::sort_by_key_scratch(n), 0);
  // The 29 points must stay within the neighbouring cells: R < h on every axis. The radii do not
  // change in a run (the host's copy is theirs).
  for (double r : dem.particles.radius) r_max_ = std::max(r_max_, r);
  for (int a = 0; a < 3; ++a)
    if (r_max_ >= fluid.grid.h[a])
      throw std::runtime_error("fluid cell size " + std::to_string(fluid.grid.h[a]) +
                               " m is not larger than the largest particle radius");
  map_arrays(true);  // resident for the coupling's life (a no-op without a device)
  dem.fluid_forces = particle_view();  // device addresses where the DEM runs on a device
  fluid.use_device();                  // the fluid step on the device too
}

Coupling::~Coupling()
{
  // CAKEFLOW_FLUID_SYNCS=1: the coupling's copies and the DEM's particle syncs on stderr
  // (tests/test_device.cpp), beside the fluid's (host/fluid.cpp).
  const char* e = std::getenv("CAKEFLOW_FLUID_SYNCS");
  if (device::present() && e && e[0] == '1')
    std::fprintf(stderr,
                 "cakeflow: coupling syncs: samples down %ld, samples up %ld, particles down %ld\n",
                 syncs_.samples_down, syncs_.samples_up, dem_.host_syncs());
  dem_.fluid_forces = ParticleFluidView{};
  map_arrays(false);
}

void Coupling::map_arrays(bool enter)
{
  auto op = [enter](auto& v) {
    if (enter) device::enter(v.data(), static_cast<Index>(v.size()));
    else device::exit(v.data(), static_cast<Index>(v.size()));
  };
  for (auto* a : {&ux,   &uy,          &uz,         &eps,       &dmean,     &fx,        &fy,
                  &fz,   &beta,        &self_u[0],  &self_u[1], &self_u[2], &self_eps,  &solid,
                  &mass, &mass_over_d, &cell_dmean, &beta_sum,  &beta_v[0], &beta_v[1], &beta_v[2],
                  &cux_, &cuy_,        &cuz_,       &gpx_,      &gpy_,      &gpz_})
    op(*a);
  op(cell_of_);
  op(cell_start_);
  op(order_);
  op(sort_scratch_);
}

bool Coupling::on_device() const { return device::active() && dem_.resident(); }

void Coupling::to_device()
{
  if (!device::present()) return;
  for (auto* a : {&ux, &uy, &uz, &eps, &dmean, &fx, &fy, &fz, &beta, &self_u[0], &self_u[1],
                  &self_u[2], &self_eps})
    device::to_device(a->data(), static_cast<Index>(a->size()));
  ++syncs_.samples_up;
  host_stale_ = false;
}

void Coupling::sync_host() const
{
  if (!host_stale_) return;
  for (const auto* a : {&ux, &uy, &uz, &eps, &dmean, &fx, &fy, &fz, &beta, &self_u[0], &self_u[1],
                        &self_u[2], &self_eps})
    device::to_host(const_cast<double*>(a->data()), static_cast<Index>(a->size()));
  ++syncs_.samples_down;
  host_stale_ = false;
}

ParticleFluidView Coupling::particle_view()
{
  ParticleFluidView v;
  v.ux = dev(ux);
  v.uy = dev(uy);
  v.uz = dev(uz);
  v.eps = dev(eps);
  v.dmean = dev(dmean);
  v.fx = dev(fx);
  v.fy = dev(fy);
  v.fz = dev(fz);
  v.beta = dev(beta);
  if (bodies) v.volume = bodies->id_volume.data();  // host only: bodies run on the host
  return v;
}

void Coupling::sort_by_cell()
{
  const Index n = dem_.particles.size();
  const FluidGrid& g = fluid_.grid;
  kernels::particle_cells(dem_.particles.view(), g, dev(cell_of_));
  // On the device the radix sort (kernels::sort_by_key, the same order as counting_sort); on the
  // host the serial counting sort.
  if (device::active())
    kernels::sort_by_key(dev(cell_of_), n, g.ncell(), dev(cell_start_), dev(order_),
                         dev(sort_scratch_));
  else kernels::counting_sort(cell_of_.data(), n, g.ncell(), cell_start_.data(), order_.data());
}

void Coupling::deposit()
{
  const bool on_dev = on_device();
  std::optional<device::HostScope> host;
  if (on_dev) {
    dem_.sync_device();      // the particle arrays current on the device (hot records unpacked)
    fluid_.make_resident();  // the fluid's arrays there from the first deposit on
  } else {
    host.emplace();
    dem_.sync_host();
    fluid_.sync_host(FluidSync::Coupling);  // cell_fields reads u, v, w, p
  }
  const FluidGrid& g = fluid_.grid;
  sort_by_cell();
  const CellParticles cp{dev(cell_start_), dev(order_), r_max_};
  const ParticleView pv = dem_.particles.view();
  const FluidView f = on_dev ? fluid_.device_view() : fluid_.view();
  // Eqs. 2.71-2.73 and 2.15: void fraction and <d> per cell.
  kernels::deposit_volume(pv, g, cp, linear_weights, dev(solid), dev(mass), dev(mass_over_d),
                          bodies ? bodies->id_volume.data() : nullptr,
                          bodies ? bodies->id_mass.data() : nullptr);  // bodies: host only
  kernels::void_fraction_cells(g, drag.eps_min, first_, dev(solid), dev(mass), dev(mass_over_d),
                               dev(fluid_.eps), dev(fluid_.eps_old), dev(cell_dmean));
  first_ = false;
  // Drag coefficients at the fluid as it is now, then Eq. 2.75's cell coefficient and <V>.
  sample_and_drag(f);
  kernels::deposit_drag(pv, particle_view(), g, cp, linear_weights, dev(beta_sum), dev(beta_v[0]),
                        dev(beta_v[1]), dev(beta_v[2]), dev(self_u[0]), dev(self_u[1]),
                        dev(self_u[2]));
  kernels::cell_drag_fields(g, dev(beta_sum), dev(beta_v[0]), dev(beta_v[1]), dev(beta_v[2]),
                            dev(fluid_.beta), dev(fluid_.upx), dev(fluid_.upy), dev(fluid_.upz));
  if (on_dev) {
    host_stale_ = true;
    fluid_.inputs_written_on_device();
  } else {
    to_device();
  }
}

void Coupling::sample()
{
  const bool on_dev = on_device();
  std::optional<device::HostScope> host;
  if (on_dev) {
    dem_.sync_device();
    fluid_.make_resident();
  } else {
    host.emplace();
    fluid_.sync_host(FluidSync::Coupling);  // the device path's new u, v, w, p for the sampling
  }
  sample_and_drag(on_dev ? fluid_.device_view() : fluid_.view());
  if (on_dev) host_stale_ = true;
  else to_device();
}

void Coupling::sample_and_drag(const FluidView& f)
{
  const ParticleView pv = dem_.particles.view();
  kernels::cell_fields(f, fluid_.props, dev(cux_), dev(cuy_), dev(cuz_), dev(gpx_), dev(gpy_),
                       dev(gpz_));
  kernels::sample_fluid(pv, fluid_.grid, linear_weights, dev(cux_), dev(cuy_), dev(cuz_), f.eps,
                        dev(cell_dmean), dev(gpx_), dev(gpy_), dev(gpz_), particle_view());
  correct_self_induced();
  // The coefficient the next N_c DEM steps use, at the new fluid velocity.
  drag_coefficients();
}

void Coupling::correct_self_induced()
{
  // pf.beta still holds the coefficient of the last interval: the drag the particle exerts
  if (drag.self_induced)
    kernels::correct_self_induced(dem_.particles.view(), fluid_.grid, linear_weights, drag,
                                  particle_view(), dev(self_u[0]), dev(self_u[1]), dev(self_u[2]),
                                  dev(self_eps));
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
  sync_host();
  dem_.sync_host();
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
