// Insertion (sec. 4.2.2): seeded, reproducible, non-overlapping, big particles first, counts from
// mass fractions.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "insertion.hpp"
#include "run.hpp"
#include "simulation.hpp"

using namespace cakeflow;

namespace {

Case bidisperse(long seed, const std::string& extra = "")
{
  const std::string dir = std::string(CAKEFLOW_TEST_OUT) + "/cases";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/bidisperse.toml";
  std::ofstream(path) << R"(
[experiment]
kind = "packing"
[domain]
size = [2e-3, 2e-3, 6e-3]
[particles]
total_mass = 1.0e-5
[species.small]
diameter = 100e-6
mass_fraction = 0.25
[species.big]
diameter = 400e-6
mass_fraction = 0.75
)";
  std::vector<std::string> sets = {"random.seed=" + std::to_string(seed)};
  if (!extra.empty()) sets.push_back(extra);
  return load_case(path, sets);
}

}  // namespace

TEST(Insertion, MassFractionsGiveCountsAndBigSpeciesComeFirst)
{
  const Case c = bidisperse(3);
  ASSERT_EQ(c.species[0].name, "big");  // sorted by diameter, largest first
  const double m_big = 2500.0 * M_PI / 6.0 * std::pow(400e-6, 3);
  const double m_small = 2500.0 * M_PI / 6.0 * std::pow(100e-6, 3);
  EXPECT_EQ(species_count(c, 0), std::lround(0.75e-5 / m_big));
  EXPECT_EQ(species_count(c, 1), std::lround(0.25e-5 / m_small));
  DemSystem dem;
  setup_dem(c, dem);
  insert_particles(c, dem.box, dem.particles);
  const ParticleSoA& p = dem.particles;
  ASSERT_EQ(p.size(), species_count(c, 0) + species_count(c, 1));
  // Insertion order: all big ones (species 0) before the small ones.
  for (Index i = 1; i < p.size(); ++i) EXPECT_LE(p.species[i - 1], p.species[i]);
}

TEST(Insertion, NoOverlapsIncludingPeriodicImagesAndInsideWalls)
{
  const Case c = bidisperse(5);
  DemSystem dem;
  setup_dem(c, dem);
  insert_particles(c, dem.box, dem.particles);
  const ParticleSoA& p = dem.particles;
  auto img = [&](double d, int a) {
    return d - c.domain.size[a] * std::nearbyint(d / c.domain.size[a]);
  };
  long pairs = 0;
  for (Index i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.z[i] - p.radius[i], 0.0);  // inside the bottom and top walls
    EXPECT_LE(p.z[i] + p.radius[i], c.domain.size[2]);
    for (Index j = i + 1; j < p.size(); ++j) {
      const double dx = img(p.x[i] - p.x[j], 0), dy = img(p.y[i] - p.y[j], 1), dz = p.z[i] - p.z[j];
      const double rs = p.radius[i] + p.radius[j];
      EXPECT_GE(dx * dx + dy * dy + dz * dz, rs * rs) << i << " overlaps " << j;
      ++pairs;
    }
    EXPECT_EQ(p.vx[i], 0.0);  // at rest
    EXPECT_EQ(p.wz[i], 0.0);
  }
  EXPECT_GT(pairs, 1000);
}

TEST(Insertion, SameSeedSamePositionsOtherSeedOthers)
{
  DemSystem a, b, d;
  for (auto* s : {&a, &b, &d}) setup_dem(bidisperse(1), *s);
  insert_particles(bidisperse(11), a.box, a.particles);
  insert_particles(bidisperse(11), b.box, b.particles);
  insert_particles(bidisperse(12), d.box, d.particles);
  ASSERT_EQ(a.particles.size(), b.particles.size());
  EXPECT_EQ(a.particles.x, b.particles.x);  // bitwise: the Park-Miller sequence is fixed
  EXPECT_EQ(a.particles.z, b.particles.z);
  EXPECT_NE(a.particles.x, d.particles.x);
}

TEST(Insertion, TooManyParticlesIsAClearError)
{
  const Case c = bidisperse(1, "particles.total_mass=1e-3");  // ~9000 big spheres in 24 mm^3
  DemSystem dem;
  setup_dem(c, dem);
  try {
    insert_particles(c, dem.box, dem.particles);
    FAIL() << "they cannot fit";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("without overlap"), std::string::npos) << e.what();
  }
}
