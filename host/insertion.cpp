// host/insertion.cpp -- random sequential insertion with a hash grid for the overlap test.
#include "insertion.hpp"

#include "clump_properties.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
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

namespace {

// Whether sphere e (x, y, z, r) overlaps a particle of p in the 27 hash cells around it.
template <class CellOf>
bool overlaps_any(const std::array<double, 4>& e, const ParticleSoA& p, const Box& box,
                  const std::vector<std::vector<Index>>& cells, const int* n, CellOf cell_of)
{
  const int ci[3] = {cell_of(e[0], 0), cell_of(e[1], 1), cell_of(e[2], 2)};
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int q[3] = {ci[0] + dx, ci[1] + dy, ci[2] + dz};
        bool skip = false;
        for (int d = 0; d < 3; ++d) {
          if (box.periodic[d]) q[d] = (q[d] + n[d]) % n[d];
          else if (q[d] < 0 || q[d] >= n[d]) skip = true;
        }
        if (skip) continue;
        for (Index j : cells[(static_cast<std::size_t>(q[2]) * n[1] + q[1]) * n[0] + q[0]]) {
          double dd[3] = {e[0] - p.x[j], e[1] - p.y[j], e[2] - p.z[j]};
          for (int d = 0; d < 3; ++d)
            if (box.periodic[d]) dd[d] -= box.len[d] * std::nearbyint(dd[d] / box.len[d]);
          const double rr = e[3] + p.radius[j];
          if (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2] < rr * rr) return true;
        }
      }
  return false;
}

// The sub-spheres of a clump at centre `pos` and orientation q (unit, body -> space): pos + R b,
// wrapped into the box along periodic axes.
std::vector<std::array<double, 4>> place_clump(const double pos[3], const double q[4],
                                               const std::vector<std::array<double, 4>>& offsets,
                                               const Box& box)
{
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  std::vector<std::array<double, 4>> out;
  for (const auto& o : offsets) {
    std::array<double, 4> e{};
    for (int a = 0; a < 3; ++a) {
      e[a] = pos[a] + m[a][0] * o[0] + m[a][1] * o[1] + m[a][2] * o[2];
      if (box.periodic[a]) e[a] -= box.len[a] * std::floor((e[a] - box.lo[a]) / box.len[a]);
    }
    e[3] = o[3];
    out.push_back(e);
  }
  return out;
}

}  // namespace

void insert_particles(const Case& c, const Box& box, ParticleSoA& p, BodySoA* bodies)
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
    // A clump: its properties once, its bounding radius for the region, its sub-spheres for the
    // overlap test (r is then the bounding radius).
    ClumpProperties cp;
    std::vector<std::array<double, 4>> offsets;
    if (sp.clump()) {
      if (!bodies) throw std::logic_error("insert_particles: a clump species needs a BodySoA");
      std::vector<SubSphere> sub;
      for (const auto& e : sp.spheres) sub.push_back({e[0], e[1], e[2], e[3]});
      cp = clump_properties(sub, sp.density);
      for (const auto& b : cp.body) offsets.push_back({b.x, b.y, b.z, b.r});
    }
    const double r = sp.clump() ? cp.bounding_radius : 0.5 * sp.diameter;
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      const double a = c.insertion.region_set ? c.insertion.min[d] + box.lo[d] : box.lo[d];
      const double b = c.insertion.region_set ? c.insertion.max[d] + box.lo[d] : box.hi[d];
      // A clump is not kept off a periodic face that the region spans: its sub-spheres wrap
      // across it (place_clump). Spheres keep the shrink, so that they are placed as before.
      const bool spans = box.periodic[d] && a <= box.lo[d] && b >= box.hi[d];
      const bool shrink = (c.insertion.region_set || !box.periodic[d]) && !(sp.clump() && spans);
      lo[d] = shrink ? a + r : a;
      hi[d] = shrink ? b - r : b;
      if (hi[d] <= lo[d])
        throw CaseError(c.file, "species." + sp.name + (sp.clump() ? ".shape" : ".diameter"),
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
        // The spheres to place: the sphere itself, or the clump's sub-spheres at a random
        // orientation.
        double q[4] = {1, 0, 0, 0};
        std::vector<std::array<double, 4>> spheres = {{pos[0], pos[1], pos[2], r}};
        if (sp.clump()) {
          const double u1 = uniform(), u2 = 2 * M_PI * uniform(), u3 = 2 * M_PI * uniform();
          q[0] = std::sqrt(1 - u1) * std::sin(u2), q[1] = std::sqrt(1 - u1) * std::cos(u2);
          q[2] = std::sqrt(u1) * std::sin(u3), q[3] = std::sqrt(u1) * std::cos(u3);
          spheres = place_clump(pos, q, offsets, box);
        }
        bool free = true;
        for (const auto& e : spheres) free = free && !overlaps_any(e, p, box, cells, n, cell_of);
        if (!free) continue;
        if (sp.clump()) {
          const Index first = p.size();
          bodies->add(p, next_id, s, pos, q, cp.mass, cp.moments.data(), offsets);
          for (std::size_t m = 0; m < spheres.size(); ++m) {
            const Index k = first + static_cast<Index>(m);
            p.x[k] = spheres[m][0], p.y[k] = spheres[m][1], p.z[k] = spheres[m][2];
          }
        } else {
          p.add(next_id++, s, pos[0], pos[1], pos[2], r, sp.density);
        }
        for (Index k = p.size() - static_cast<Index>(spheres.size()); k < p.size(); ++k)
          cells[(static_cast<std::size_t>(cell_of(p.z[k], 2)) * n[1] + cell_of(p.y[k], 1)) * n[0] +
                cell_of(p.x[k], 0)]
              .push_back(k);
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
