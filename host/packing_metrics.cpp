// host/packing_metrics.cpp -- void fractions, coordination and overlap of a bed; its void fraction
// profiles, permeability and specific resistance.
#include "packing_metrics.hpp"

#include <algorithm>
#include <cmath>

#include "clump_properties.hpp"

namespace cakeflow {

double sphere_slab_volume(double z, double r, double a, double b)
{
  // Integral of the circle area pi (r^2 - u^2) over u = z' - z in [a - z, b - z] clipped to [-r, r].
  const double lo = std::max(a - z, -r), hi = std::min(b - z, r);
  if (hi <= lo) return 0.0;
  auto F = [r](double u) { return M_PI * (r * r * u - u * u * u / 3.0); };
  return F(hi) - F(lo);
}

namespace {

// Area of the intersection of two discs of radii r1, r2 whose centres are h apart.
double disc_intersection(double r1, double r2, double h)
{
  if (!(r1 > 0.0) || !(r2 > 0.0) || h >= r1 + r2) return 0.0;
  if (h <= std::abs(r1 - r2)) {
    const double r = std::min(r1, r2);
    return M_PI * r * r;
  }
  const double a1 = std::acos(std::clamp((h * h + r1 * r1 - r2 * r2) / (2 * h * r1), -1.0, 1.0));
  const double a2 = std::acos(std::clamp((h * h + r2 * r2 - r1 * r1) / (2 * h * r2), -1.0, 1.0));
  const double k = (-h + r1 + r2) * (h + r1 - r2) * (h - r1 + r2) * (h + r1 + r2);
  return r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * std::sqrt(std::max(k, 0.0));
}

// Separation along axis d, the minimum image across a periodic face.
double min_image(double dx, const Box& box, int d)
{
  if (box.periodic[d] && box.len[d] > 0) dx -= box.len[d] * std::nearbyint(dx / box.len[d]);
  return dx;
}

}  // namespace

double lens_volume(double r1, double r2, double d)
{
  if (d >= r1 + r2) return 0.0;
  if (d <= std::abs(r1 - r2)) {
    const double r = std::min(r1, r2);
    return 4.0 / 3.0 * M_PI * r * r * r;
  }
  const double t = r1 + r2 - d;
  return M_PI * t * t *
         (d * d + 2 * d * r2 - 3 * r2 * r2 + 2 * d * r1 + 6 * r1 * r2 - 3 * r1 * r1) / (12 * d);
}

double lens_slab_volume(double z1, double r1, double dx, double dy, double dz, double r2, double a,
                        double b)
{
  const double z2 = z1 + dz;
  const double lo = std::max(z1 - r1, z2 - r2), hi = std::min(z1 + r1, z2 + r2);
  if (hi <= lo || b <= lo || a >= hi || b <= a) return 0.0;
  if (a <= lo && b >= hi) return lens_volume(r1, r2, std::sqrt(dx * dx + dy * dy + dz * dz));
  const double h = std::sqrt(dx * dx + dy * dy);
  const double u0 = std::max(a, lo), u1 = std::min(b, hi);
  // 4-point Gauss-Legendre on each of 64 panels.
  static const double xg[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                               0.8611363115940526};
  static const double wg[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                               0.3478548451374538};
  const int panels = 64;
  const double w = (u1 - u0) / panels;
  double sum = 0.0;
  for (int k = 0; k < panels; ++k) {
    const double c = u0 + (k + 0.5) * w;
    for (int q = 0; q < 4; ++q) {
      const double z = c + 0.5 * w * xg[q];
      const double s1 = r1 * r1 - (z - z1) * (z - z1), s2 = r2 * r2 - (z - z2) * (z - z2);
      if (s1 > 0 && s2 > 0) sum += wg[q] * disc_intersection(std::sqrt(s1), std::sqrt(s2), h);
    }
  }
  return 0.5 * w * sum;
}

BodyOverlaps body_overlaps(const ParticleSoA& p, const BodySoA& bodies)
{
  BodyOverlaps o;
  if (bodies.size() == 0) return o;
  std::vector<double> union_volume;  // by species, for the bodies with a triple overlap
  for (Index b = 0; b < bodies.size(); ++b) {
    const Index m0 = bodies.member_offset[b], m1 = bodies.member_offset[b + 1];
    auto touch = [&](Index u, Index v) {
      const double dx = bodies.bx[v] - bodies.bx[u], dy = bodies.by[v] - bodies.by[u],
                   dz = bodies.bz[v] - bodies.bz[u];
      const double rr = p.radius[bodies.member[u]] + p.radius[bodies.member[v]];
      return dx * dx + dy * dy + dz * dz < rr * rr;
    };
    bool triple = false;
    for (Index u = m0; u < m1 && !triple; ++u)
      for (Index v = u + 1; v < m1 && !triple; ++v)
        for (Index w = v + 1; w < m1 && !triple; ++w)
          triple = touch(u, v) && touch(v, w) && touch(u, w);
    if (!triple) {
      for (Index u = m0; u < m1; ++u)
        for (Index v = u + 1; v < m1; ++v)
          if (touch(u, v)) o.lenses.push_back({bodies.member[u], bodies.member[v]});
      continue;
    }
    const int sp = bodies.species[b];
    if (static_cast<int>(union_volume.size()) <= sp) union_volume.resize(sp + 1, 0.0);
    double vs = 0.0;
    std::vector<SubSphere> sub;
    for (Index u = m0; u < m1; ++u) {
      const double r = p.radius[bodies.member[u]];
      vs += 4.0 / 3.0 * M_PI * r * r * r;
      sub.push_back({bodies.bx[u], bodies.by[u], bodies.bz[u], r});
    }
    if (union_volume[sp] == 0.0) union_volume[sp] = clump_properties(sub, 1.0).volume;
    if (o.weight.empty()) o.weight.assign(static_cast<std::size_t>(p.size()), 1.0);
    for (Index u = m0; u < m1; ++u) o.weight[bodies.member[u]] = union_volume[sp] / vs;
  }
  return o;
}

namespace {

// Of the lens of pair k of o: sphere 1's height and radius, the other's relative centre, radius.
struct Lens {
  double z1, r1, dx, dy, dz, r2;
};
Lens lens_of(const ParticleSoA& p, const Box& box, const std::array<Index, 2>& pr)
{
  const Index i = pr[0], j = pr[1];
  return {p.z[i],
          p.radius[i],
          min_image(p.x[j] - p.x[i], box, 0),
          min_image(p.y[j] - p.y[i], box, 1),
          min_image(p.z[j] - p.z[i], box, 2),
          p.radius[j]};
}

double weight_of(const BodyOverlaps* o, Index i)
{
  return (o && !o->weight.empty()) ? o->weight[static_cast<std::size_t>(i)] : 1.0;
}

// The solid between z = a and z = b: the spheres' slab volumes (weighted) less the lenses'.
double solid_slab_volume(const ParticleSoA& p, const Box& box, const BodyOverlaps* o, double a,
                         double b)
{
  double v = 0.0;
  for (Index i = 0; i < p.size(); ++i)
    v += weight_of(o, i) * sphere_slab_volume(p.z[i], p.radius[i], a, b);
  if (o)
    for (const auto& pr : o->lenses) {
      const Lens l = lens_of(p, box, pr);
      v -= lens_slab_volume(l.z1, l.r1, l.dx, l.dy, l.dz, l.r2, a, b);
    }
  return v;
}

}  // namespace

BedMetrics bed_metrics(const ParticleSoA& p, const Box& box, const std::vector<int>& coordination,
                       const std::vector<double>& overlap_ratio, double margin,
                       const BodyOverlaps* overlaps)
{
  BedMetrics m;
  const Index n = p.size();
  const double area = box.len[0] * box.len[1];
  double vol = 0.0;
  for (Index i = 0; i < n; ++i) {
    m.bed_height = std::max(m.bed_height, p.z[i] - box.lo[2]);
    vol += weight_of(overlaps, i) * 4.0 / 3.0 * M_PI * p.radius[i] * p.radius[i] * p.radius[i];
  }
  if (overlaps)
    for (const auto& pr : overlaps->lenses) {
      const Lens l = lens_of(p, box, pr);
      vol -= lens_volume(l.r1, l.r2, std::sqrt(l.dx * l.dx + l.dy * l.dy + l.dz * l.dz));
    }
  m.void_fraction_top = m.bed_height > 0 ? 1.0 - vol / (area * m.bed_height) : 1.0;

  m.slab_lo = box.lo[2] + margin;
  m.slab_hi = box.lo[2] + m.bed_height - margin;
  if (m.slab_hi > m.slab_lo) {
    const double vs = solid_slab_volume(p, box, overlaps, m.slab_lo, m.slab_hi);
    double cb = 0.0;
    long nb = 0;
    for (Index i = 0; i < n; ++i) {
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

VoidProfile particle_void_profile(const ParticleSoA& p, const Box& box, double bin, int nbins,
                                  const BodyOverlaps* overlaps)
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
    const double w = weight_of(overlaps, i);
    for (int k = k0; k <= k1; ++k)
      vs[k] += w * sphere_slab_volume(p.z[i], r, pr.z_lo + k * bin, pr.z_lo + (k + 1) * bin);
  }
  if (overlaps)
    for (const auto& lp : overlaps->lenses) {
      const Lens l = lens_of(p, box, lp);
      const double lo = std::max(l.z1 - l.r1, l.z1 + l.dz - l.r2);
      const double hi = std::min(l.z1 + l.r1, l.z1 + l.dz + l.r2);
      const int k0 = std::max(0, static_cast<int>(std::floor((lo - pr.z_lo) / bin)));
      const int k1 = std::min(nbins - 1, static_cast<int>(std::floor((hi - pr.z_lo) / bin)));
      for (int k = k0; k <= k1; ++k)
        vs[k] -= lens_slab_volume(l.z1, l.r1, l.dx, l.dy, l.dz, l.r2, pr.z_lo + k * bin,
                                  pr.z_lo + (k + 1) * bin);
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
                   double dry_layer, const BodyOverlaps* overlaps)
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
  v.particles = particle_void_profile(p, box, bin, nbins, overlaps);
  v.cells_from_fluid = fs != nullptr;
  if (fs) {
    v.cells = cell_void_profile(*fs);
  } else {
    const int nl = std::max(1, static_cast<int>(std::lround(box.len[2] / dry_layer)));
    v.cells = particle_void_profile(p, box, box.len[2] / nl, nl, overlaps);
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
