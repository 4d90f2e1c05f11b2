// host/packing_metrics.cpp -- void fractions, coordination and overlap of a bed.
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

}  // namespace cakeflow
