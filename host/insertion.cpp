// host/insertion.cpp -- random sequential insertion with a hash grid for the overlap test.
#include "insertion.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace cakeflow {

long species_count(const Case& c, int s)
{
  const SpeciesSpec& sp = c.species[s];
  if (sp.count >= 0) return sp.count;
  const double m = sp.density * M_PI / 6.0 * sp.diameter * sp.diameter * sp.diameter;
  const double total = sp.mass > 0.0 ? sp.mass : sp.mass_fraction * c.particles.total_mass;
  return std::lround(total / m);
}

void insert_particles(const Case& c, const Box& box, ParticleSoA& p)
{
  const int ns = static_cast<int>(c.species.size());
  long total = 0;
  double dmax = 0.0;
  for (int s = 0; s < ns; ++s) {
    total += species_count(c, s);
    dmax = std::max(dmax, c.species[s].diameter);
  }
  p.reserve(p.size() + total);

  // Hash grid of cells at least d_max wide: a new sphere can only overlap spheres in the 27 cells
  // around it. Empty space must not cost memory (a 10 cm box of 250 um spheres would have 6.4e7
  // cells): the widest axis is halved until there are at most max(2^20, 8 n) cells. Wider cells
  // only add candidates to the exact overlap test, so the placements do not change.
  int n[3];
  for (int d = 0; d < 3; ++d)
    n[d] = static_cast<int>(std::clamp(std::floor(box.len[d] / dmax), 1.0, double(1 << 20)));
  const double max_cells = std::max(double(1 << 20), 8.0 * double(p.size() + total));
  while (double(n[0]) * n[1] * n[2] > max_cells) {
    int widest = 0;
    for (int d = 1; d < 3; ++d)
      if (n[d] > n[widest]) widest = d;
    n[widest] = std::max(1, n[widest] / 2);
  }
  std::vector<std::vector<Index>> cells(static_cast<std::size_t>(n[0]) * n[1] * n[2]);
  auto cell_of = [&](double x, int d) {
    return std::clamp(static_cast<int>((x - box.lo[d]) / box.len[d] * n[d]), 0, n[d] - 1);
  };
  for (Index i = 0; i < p.size(); ++i)
    cells[(cell_of(p.z[i], 2) * n[1] + cell_of(p.y[i], 1)) * n[0] + cell_of(p.x[i], 0)].push_back(
        i);

  // Park-Miller minimal standard generator, as in the reference (sec. 4.2.2).
  std::minstd_rand gen(static_cast<std::minstd_rand::result_type>(c.seed));
  auto uniform = [&gen]() {
    return static_cast<double>(gen() - std::minstd_rand::min()) /
           static_cast<double>(std::minstd_rand::max() - std::minstd_rand::min());
  };

  Id next_id = 0;
  for (Index i = 0; i < p.size(); ++i) next_id = std::max(next_id, p.id[i] + 1);

  for (int s = 0; s < ns; ++s) {
    const SpeciesSpec& sp = c.species[s];
    const double r = 0.5 * sp.diameter;
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      const double a = c.insertion.region_set ? c.insertion.min[d] + box.lo[d] : box.lo[d];
      const double b = c.insertion.region_set ? c.insertion.max[d] + box.lo[d] : box.hi[d];
      const bool shrink = c.insertion.region_set || !box.periodic[d];
      lo[d] = shrink ? a + r : a;
      hi[d] = shrink ? b - r : b;
      if (hi[d] <= lo[d])
        throw CaseError(c.file, "species." + sp.name + ".diameter",
                        "particles do not fit into the insertion region");
    }
    const long want = species_count(c, s);
    const long max_tries = 20000;
    for (long k = 0; k < want; ++k) {
      bool placed = false;
      for (long t = 0; t < max_tries && !placed; ++t) {
        const double pos[3] = {lo[0] + uniform() * (hi[0] - lo[0]),
                               lo[1] + uniform() * (hi[1] - lo[1]),
                               lo[2] + uniform() * (hi[2] - lo[2])};
        const int ci[3] = {cell_of(pos[0], 0), cell_of(pos[1], 1), cell_of(pos[2], 2)};
        bool free = true;
        for (int dz = -1; dz <= 1 && free; ++dz)
          for (int dy = -1; dy <= 1 && free; ++dy)
            for (int dx = -1; dx <= 1 && free; ++dx) {
              int q[3] = {ci[0] + dx, ci[1] + dy, ci[2] + dz};
              bool skip = false;
              for (int d = 0; d < 3; ++d) {
                if (box.periodic[d]) q[d] = (q[d] + n[d]) % n[d];
                else if (q[d] < 0 || q[d] >= n[d]) skip = true;
              }
              if (skip) continue;
              for (Index j : cells[(static_cast<std::size_t>(q[2]) * n[1] + q[1]) * n[0] + q[0]]) {
                double dd[3] = {pos[0] - p.x[j], pos[1] - p.y[j], pos[2] - p.z[j]};
                for (int d = 0; d < 3; ++d)
                  if (box.periodic[d]) dd[d] -= box.len[d] * std::nearbyint(dd[d] / box.len[d]);
                const double rr = r + p.radius[j];
                if (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2] < rr * rr) {
                  free = false;
                  break;
                }
              }
            }
        if (!free) continue;
        cells[(static_cast<std::size_t>(ci[2]) * n[1] + ci[1]) * n[0] + ci[0]].push_back(p.size());
        p.add(next_id++, s, pos[0], pos[1], pos[2], r, sp.density);
        placed = true;
      }
      if (!placed)
        throw CaseError(
            c.file, "species." + sp.name,
            "could place only " + std::to_string(k) + " of " + std::to_string(want) +
                " particles without overlap; enlarge domain.size or the insertion region");
    }
  }
}

}  // namespace cakeflow
