// Bed measurements: sphere-slab volumes and void fractions against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "packing_metrics.hpp"

using namespace cakeflow;

TEST(Metrics, SphereSlabVolumeMatchesCapFormulas)
{
  const double r = 2.0, v = 4.0 / 3.0 * M_PI * r * r * r;
  // Round-off only: closed-form polynomials.
  EXPECT_NEAR(sphere_slab_volume(0.0, r, -5, 5), v, 1e-12 * v);
  EXPECT_NEAR(sphere_slab_volume(0.0, r, 0, 5), 0.5 * v, 1e-12 * v);
  const double h = 0.5;  // cap of height h: pi h^2 (3 r - h) / 3
  EXPECT_NEAR(sphere_slab_volume(0.0, r, r - h, 10), M_PI * h * h * (3 * r - h) / 3, 1e-12 * v);
  EXPECT_EQ(sphere_slab_volume(0.0, r, 3, 4), 0.0);
}

TEST(Metrics, SimpleCubicLatticeHasAnalyticVoidFraction)
{
  // Touching spheres on a simple cubic lattice: solid fraction pi/6 in any slab whose bounds
  // lie on layer mid-planes; 1e-12: only round-off of the sums.
  const double d = 1e-3, r = 0.5 * d;
  const int nx = 4, nz = 20;
  ParticleSoA p;
  Id id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < nx; ++j)
      for (int i = 0; i < nx; ++i)
        p.add(id++, 0, (i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d, r, 1.0);
  Box box;
  for (int a = 0; a < 3; ++a) {
    box.len[a] = a < 2 ? nx * d : 1.0;
    box.hi[a] = box.len[a];
    box.periodic[a] = a < 2;
  }
  std::vector<int> coord(p.size(), 6);
  std::vector<double> ovl(p.size(), 0.0);
  const BedMetrics m = bed_metrics(p, box, coord, ovl, 3.0 * d);
  EXPECT_NEAR(m.bed_height, (nz - 0.5) * d, 1e-15);
  // Slab [3d, H - 3d] = [3d, 16.5 d]: from a layer boundary to a layer centre, exact volumes.
  double vs = 0.0;
  for (Index i = 0; i < p.size(); ++i) vs += sphere_slab_volume(p.z[i], r, 3 * d, 16.5 * d);
  EXPECT_NEAR(m.void_fraction_bulk, 1.0 - vs / (nx * nx * d * d * 13.5 * d), 1e-12);
  EXPECT_NEAR(m.void_fraction_bulk, 1.0 - M_PI / 6.0,
              1e-12);  // whole and half layers: exactly pi/6
  EXPECT_NEAR(m.void_fraction_top,
              1.0 - p.size() * M_PI / 6 * d * d * d / (nx * nx * d * d * m.bed_height), 1e-12);
  EXPECT_DOUBLE_EQ(m.coordination_mean, 6.0);
  ASSERT_EQ(m.coordination_histogram.size(), 7u);
  EXPECT_EQ(m.coordination_histogram[6], p.size());
}
