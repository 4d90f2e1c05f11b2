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

}  // namespace cakeflow
