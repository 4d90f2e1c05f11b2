// host/packing_metrics.cpp -- void fractions, coordination and overlap of a bed; its void fraction
// profiles, permeability and specific resistance.
#include "packing_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace cakeflow {

double sphere_slab_volume(double z, double r, double a, double b)
{
  // Integral of the circle area pi (r^2 - u^2) over u = z' - z in [a - z, b - z] clipped to [-r, r].
  const double lo = std::max(a - z, -r), hi = std::min(b - z, r);
  if (hi <= lo) return 0.0;
  auto F = [r](double u) { return M_PI * (r * r * u - u * u * u / 3.0); };
  return F(hi) - F(lo);
}

BedMetrics bed_metrics(const ParticleSoA& p, const Box& box, const std::vector<int>& coordination,
                       const std::vector<double>& overlap_ratio, double margin)
{
  BedMetrics m;
  const Index n = p.size();
  const double area = box.len[0] * box.len[1];
  double vol = 0.0;
  for (Index i = 0; i < n; ++i) {
    m.bed_height = std::max(m.bed_height, p.z[i] - box.lo[2]);
    vol += 4.0 / 3.0 * M_PI * p.radius[i] * p.radius[i] * p.radius[i];
  }
  m.void_fraction_top = m.bed_height > 0 ? 1.0 - vol / (area * m.bed_height) : 1.0;

  m.slab_lo = box.lo[2] + margin;
  m.slab_hi = box.lo[2] + m.bed_height - margin;
  if (m.slab_hi > m.slab_lo) {
    double vs = 0.0, cb = 0.0;
    long nb = 0;
    for (Index i = 0; i < n; ++i) {
      vs += sphere_slab_volume(p.z[i], p.radius[i], m.slab_lo, m.slab_hi);
      if (p.z[i] >= m.slab_lo && p.z[i] <= m.slab_hi) {
        cb += coordination[i];
        ++nb;
      }
    }
    m.void_fraction_bulk = 1.0 - vs / (area * (m.slab_hi - m.slab_lo));
    m.coordination_mean_bulk = nb ? cb / nb : 0.0;
  } else {
    m.void_fraction_bulk = m.void_fraction_top;  // bed thinner than two margins
  }
  int cmax = 0;
  double csum = 0.0;
  for (Index i = 0; i < n; ++i) {
    cmax = std::max(cmax, coordination[i]);
    csum += coordination[i];
    m.max_overlap_ratio = std::max(m.max_overlap_ratio, overlap_ratio[i]);
  }
  m.coordination_mean = n ? csum / n : 0.0;
  m.coordination_histogram.assign(cmax + 1, 0);
  for (Index i = 0; i < n; ++i) ++m.coordination_histogram[coordination[i]];
  return m;
}

double modified_pressure_at(const FluidSolver& fs, double z)
{
  fs.sync_host(FluidSync::Check);  // the device path's p (a no-op when current)
  const FluidGrid& g = fs.grid;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  auto layer = [&](int k) {
    double s = 0.0;
    for (Index a = 0; a < nl; ++a) s += fs.p[a + nl * k];
    return s / static_cast<double>(nl) - fs.props.rho * fs.props.g[2] * (k + 0.5) * g.h[2];
  };
  const double kz = z / g.h[2] - 0.5;
  if (kz <= 0.0) return layer(0) * z / (0.5 * g.h[2]);
  const int k0 = std::min(static_cast<int>(kz), g.nz - 2);
  const double w = kz - k0;
  return (1 - w) * layer(k0) + w * layer(k0 + 1);
}

// Inside the bed, away from the filter and the bed top: the least-squares slope of the layer-mean
// modified pressure over the fluid layers whose centres lie in [lo, hi], and the mean void fraction
// of those layers. Returns the number of layers (the slope needs 2).
int interior_gradient(const FluidSolver& fs, double lo, double hi, double& dpdz, double& eps_mean)
{
  fs.sync_host(FluidSync::Output);  // the device path's p and eps (a no-op when current)
  const FluidGrid& g = fs.grid;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  double sz = 0, sp = 0, szz = 0, szp = 0, se = 0;
  int n = 0;
  for (int k = 0; k < g.nz; ++k) {
    const double z = (k + 0.5) * g.h[2];
    if (z < lo || z > hi) continue;
    double pm = 0.0, e = 0.0;
    for (Index a = 0; a < nl; ++a) {
      pm += fs.p[a + nl * k];
      e += fs.eps[a + nl * k];
    }
    pm = pm / static_cast<double>(nl) - fs.props.rho * fs.props.g[2] * z;
    sz += z;
    sp += pm;
    szz += z * z;
    szp += z * pm;
    se += e / static_cast<double>(nl);
    ++n;
  }
  dpdz =
      n >= 2 ? (n * szp - sz * sp) / (n * szz - sz * sz) : 0.0;  // P rises upwards (inlet on top)
  eps_mean = n > 0 ? se / n : 0.0;
  return n;
}

VoidProfile particle_void_profile(const ParticleSoA& p, const Box& box, double bin, int nbins)
{
  VoidProfile pr;
  pr.z_lo = box.lo[2];
  pr.bin = bin;
  std::vector<double> vs(static_cast<std::size_t>(std::max(nbins, 0)), 0.0);
  for (Index i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    // Only the slabs the sphere reaches.
    const int k0 = std::max(0, static_cast<int>(std::floor((p.z[i] - r - pr.z_lo) / bin)));
    const int k1 = std::min(nbins - 1, static_cast<int>(std::floor((p.z[i] + r - pr.z_lo) / bin)));
    for (int k = k0; k <= k1; ++k)
      vs[k] += sphere_slab_volume(p.z[i], r, pr.z_lo + k * bin, pr.z_lo + (k + 1) * bin);
  }
  const double slab = box.len[0] * box.len[1] * bin;
  pr.eps.resize(vs.size());
  for (std::size_t k = 0; k < vs.size(); ++k) pr.eps[k] = 1.0 - vs[k] / slab;
  return pr;
}

VoidProfile cell_void_profile(const FluidSolver& fs)
{
  fs.sync_host(FluidSync::Output);  // the device path's eps (a no-op when current)
  const FluidGrid& g = fs.grid;
  const Index nl = static_cast<Index>(g.nx) * g.ny;
  VoidProfile pr;
  pr.z_lo = g.lo[2];
  pr.bin = g.h[2];
  pr.eps.assign(static_cast<std::size_t>(g.nz), 0.0);
  for (int k = 0; k < g.nz; ++k) {
    double s = 0.0;
    for (Index a = 0; a < nl; ++a) s += fs.eps[a + nl * k];
    pr.eps[k] = s / static_cast<double>(nl);
  }
  return pr;
}

int cake_cell_void_fraction(const VoidProfile& layers, double height, double& eps_mean)
{
  double s = 0.0;
  int n = 0;
  // A layer is inside when its top face is at or below the cake top (round-off allowed for).
  for (std::size_t k = 0; k < layers.eps.size(); ++k)
    if ((static_cast<double>(k) + 1.0) * layers.bin <= height * (1.0 + 1e-12)) {
      s += layers.eps[k];
      ++n;
    }
  eps_mean = n > 0 ? s / n : 0.0;
  return n;
}

double darcy_permeability(double mu, double u, double dpdz) { return mu * u / dpdz; }

double ruth_specific_resistance(double dpdz, double mu, double u, double rho_s, double eps)
{
  return dpdz / (mu * u * rho_s * (1.0 - eps));
}

double kozeny_carman_permeability(double eps, double d)
{
  return eps * eps * eps * d * d / (180.0 * (1.0 - eps) * (1.0 - eps));
}

double kozeny_carman_specific_resistance(double eps, double d, double rho_s)
{
  return 180.0 * (1.0 - eps) / (rho_s * d * d * eps * eps * eps);
}

double ergun_41_gradient(double eps, double d, double mu, double rho, double u)
{
  return 182.0 * mu * (1 - eps) * (1 - eps) * u / (eps * eps * eps * d * d) +
         1.92 * (1 - eps) * rho * u * u / (eps * eps * eps * d);
}

void cake_flow_keys(JsonObject& s, const CakeFlowInput& in)
{
  if (!(in.dpdz > 0.0) || !(in.eps > 0.0 && in.eps < 1.0) || !(in.u > 0.0) || !(in.d > 0.0) ||
      !(in.rho_s > 0.0))
    return;
  const double ergun = ergun_41_gradient(in.eps, in.d, in.mu, in.rho, in.u);
  s.set("permeability", darcy_permeability(in.mu, in.u, in.dpdz))
      .set("permeability_kozeny_carman", kozeny_carman_permeability(in.eps, in.d))
      .set("permeability_ergun", darcy_permeability(in.mu, in.u, ergun))
      .set("specific_resistance", ruth_specific_resistance(in.dpdz, in.mu, in.u, in.rho_s, in.eps))
      .set("specific_resistance_kozeny_carman",
           kozeny_carman_specific_resistance(in.eps, in.d, in.rho_s))
      .set("specific_resistance_ergun",
           ruth_specific_resistance(ergun, in.mu, in.u, in.rho_s, in.eps))
      .set("cake_flow_void_fraction", in.eps)
      .set("cake_flow_diameter", in.d)
      .set("solid_density", in.rho_s)
      .set("cake_mass_per_area", in.mass_per_area);
  if (in.mass_per_area > 0.0 && in.pressure_drop > 0.0)
    s.set("specific_resistance_whole_cake",
          in.pressure_drop / (in.mu * in.u * in.mass_per_area));  // Ruth, dP / (mu U w)
}

CakeVoid cake_void(const ParticleSoA& p, const Box& box, double dmax, const FluidSolver* fs,
                   double dry_layer)
{
  CakeVoid v;
  double rmax = 0.0;
  for (Index i = 0; i < p.size(); ++i) {
    v.bed_height = std::max(v.bed_height, p.z[i] - box.lo[2]);
    rmax = std::max(rmax, p.radius[i]);
  }
  const double bin = 0.25 * dmax;
  // Up to the top of the highest sphere, and one empty bin above it.
  const int nbins = bin > 0 ? static_cast<int>(std::ceil((v.bed_height + rmax) / bin)) + 1 : 0;
  v.particles = particle_void_profile(p, box, bin, nbins);
  v.cells_from_fluid = fs != nullptr;
  if (fs) {
    v.cells = cell_void_profile(*fs);
  } else {
    const int nl = std::max(1, static_cast<int>(std::lround(box.len[2] / dry_layer)));
    v.cells = particle_void_profile(p, box, box.len[2] / nl, nl);
  }
  v.layers = cake_cell_void_fraction(v.cells, v.bed_height, v.eps_cells);
  return v;
}

void write_void_profiles(io::ResultWriter& out, const CakeVoid& v)
{
  out.profile("void_fraction_particles", v.particles.eps, v.particles.z_lo, v.particles.bin, "1",
              "void fraction of horizontal slabs, 1 - exact sphere-slab volumes / slab volume");
  out.profile(
      "void_fraction_cells", v.cells.eps, v.cells.z_lo, v.cells.bin, "1",
      v.cells_from_fluid
          ? "layer mean of the fluid cells' void fraction (29-point deposition)"
          : "exact void fraction of the layers of the fluid grid the case defines (dry run)");
}

void cake_void_keys(JsonObject& s, const CakeVoid& v)
{
  if (v.layers > 0)
    s.set("void_fraction_cake_cells", v.eps_cells).set("cake_cell_layers", v.layers);
  s.set("void_fraction_profile_bin", v.particles.bin).set("cell_layer_height", v.cells.bin);
}

}  // namespace cakeflow
