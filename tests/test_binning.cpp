// Binning and the half neighbour list against O(N^2) brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <vector>

#include "dem.hpp"
#include "test_support.hpp"

using namespace cakeflow;

namespace {

// A periodic x/y box with a bottom wall and `n` random spheres of two sizes (overlaps allowed:
// only the lists are under test).
DemSystem random_system(int n, unsigned seed)
{
  DemSystem dem;
  const double L[3] = {3e-3, 2.4e-3, 4e-3};
  for (int d = 0; d < 3; ++d) {
    dem.box.lo[d] = 0.0;
    dem.box.hi[d] = L[d];
    dem.box.len[d] = L[d];
    dem.box.periodic[d] = d < 2;
  }
  dem.table.n_mat = 3;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double r = i % 3 == 0 ? 150e-6 : 100e-6;
    dem.particles.add(i, i % 3 == 0 ? 0 : 1, u(gen) * L[0], u(gen) * L[1],
                      r + u(gen) * (L[2] - 2 * r), r, 2500.0);
  }
  dem.gravity[2] = 0.0;
  dem.finalize();
  return dem;
}

double min_image(double d, double len, bool periodic)
{
  if (periodic) d -= len * std::nearbyint(d / len);
  return d;
}

}  // namespace

TEST(Binning, CountingSortIsStableAndComplete)
{
  const int cells[] = {3, 1, 3, 0, 1, 2, 3, 0};
  Index start[5], order[8];
  kernels::counting_sort(cells, 8, 4, start, order);
  const Index want_start[] = {0, 2, 4, 5, 8};
  const Index want_order[] = {3, 7, 1, 4, 5, 0, 2, 6};  // stable inside each bin
  for (int c = 0; c < 5; ++c) EXPECT_EQ(start[c], want_start[c]);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(order[k], want_order[k]);
}

// The device-capable sort (kernels::sort_by_key) against the serial counting sort, on the device
// when one is in use (the arrays mapped there, as DemSystem keeps them), else on the host threads.
// Sizes across the sort's blocks (1024) and keys of one, two and three 8-bit digits, with many
// equal keys (stability). Tolerance: none (integer orders).
TEST(Binning, SortByKeyEqualsCountingSort)
{
  struct Size {
    Index n, nkey;
  };
  std::mt19937 gen(7);
  for (const Size sz : {Size{0, 5}, Size{1, 1}, Size{1000, 1}, Size{3000, 7}, Size{5000, 300},
                        Size{4097, 70000}, Size{20000, 1 << 20}}) {
    const Index n = sz.n, nkey = sz.nkey;
    std::vector<int> key(std::max<Index>(1, n));
    std::uniform_int_distribution<int> u(0, static_cast<int>(nkey - 1));
    for (Index i = 0; i < n; ++i) key[i] = u(gen);
    std::vector<Index> want_start(nkey + 1), want_order(std::max<Index>(1, n));
    kernels::counting_sort(key.data(), n, nkey, want_start.data(), want_order.data());
    std::vector<Index> start(nkey + 1, -7), order(want_order.size(), -7),
        scratch(kernels::sort_by_key_scratch(n), -7);
    device::enter(key.data(), static_cast<Index>(key.size()));
    for (auto* v : {&start, &order, &scratch})
      device::enter(v->data(), static_cast<Index>(v->size()));
    kernels::sort_by_key(device::device_ptr(key.data()), n, nkey, device::device_ptr(start.data()),
                         device::device_ptr(order.data()), device::device_ptr(scratch.data()));
    for (auto* v : {&start, &order}) device::to_host(v->data(), static_cast<Index>(v->size()));
    device::exit(key.data(), static_cast<Index>(key.size()));
    for (auto* v : {&start, &order, &scratch})
      device::exit(v->data(), static_cast<Index>(v->size()));
    EXPECT_EQ(start, want_start) << "n " << n << ", keys " << nkey;
    if (n > 0) EXPECT_EQ(order, want_order) << "n " << n << ", keys " << nkey;
  }
}

TEST(Binning, ExclusiveScanSumsInOrder)
{
  // Across several scan blocks (1024), in place and not. Tolerance: none (integers).
  for (const Index m : {Index(0), Index(1), Index(1024), Index(5000)}) {
    std::vector<Index> in(std::max<Index>(1, m)), want(m + 1, 0);
    for (Index i = 0; i < m; ++i) {
      in[i] = (i * 7919) % 13;
      want[i + 1] = want[i] + in[i];
    }
    std::vector<Index> out(m + 1, -1), inplace = in, scratch(kernels::exclusive_scan_scratch(m));
    inplace.resize(m + 1);
    for (auto* v : {&in, &out, &inplace, &scratch})
      device::enter(v->data(), static_cast<Index>(v->size()));
    kernels::exclusive_scan(device::device_ptr(in.data()), m, device::device_ptr(out.data()),
                            device::device_ptr(scratch.data()));
    kernels::exclusive_scan(device::device_ptr(inplace.data()), m,
                            device::device_ptr(inplace.data()), device::device_ptr(scratch.data()));
    for (auto* v : {&out, &inplace}) device::to_host(v->data(), static_cast<Index>(v->size()));
    for (auto* v : {&in, &out, &inplace, &scratch})
      device::exit(v->data(), static_cast<Index>(v->size()));
    EXPECT_EQ(out, want) << "m " << m;
    EXPECT_EQ(inplace, want) << "in place, m " << m;
  }
}

TEST(Binning, ParticlesAreSortedByBin)
{
  DemSystem dem = random_system(400, 1);
  dem.sync_host();
  const auto& g = dem.grid();
  const auto& start = dem.cell_start();
  for (Index c = 0; c < g.ncell(); ++c)
    for (Index i = start[c]; i < start[c + 1]; ++i) {
      const int a =
          std::clamp(static_cast<int>(std::floor(dem.particles.x[i] * g.inv_h[0])), 0, g.n[0] - 1);
      const int b =
          std::clamp(static_cast<int>(std::floor(dem.particles.y[i] * g.inv_h[1])), 0, g.n[1] - 1);
      const int k =
          std::clamp(static_cast<int>(std::floor(dem.particles.z[i] * g.inv_h[2])), 0, g.n[2] - 1);
      EXPECT_EQ(g.bin(a, b, k), c);
    }
}

TEST(Binning, PeriodicBinCountsAreMultiplesOfFour)
{
  // Along periodic axes the bin count is a multiple of 4 or at most 3 (host/dem.cpp): the rule
  // that fixes the bins, and with them the particle order.
  for (unsigned seed : {2u, 5u}) {
    DemSystem dem = random_system(400, seed);
    const auto& g = dem.grid();
    for (int d = 0; d < 2; ++d)
      if (g.n[d] >= 4) EXPECT_EQ(g.n[d] % 4, 0) << "periodic axis " << d;
  }
}

TEST(Binning, MortonRankIsAPermutation)
{
  DemSystem dem = random_system(50, 4);
  const auto& g = dem.grid();
  std::set<int> ranks;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) ranks.insert(g.bin(i, j, k));
  EXPECT_EQ(static_cast<Index>(ranks.size()), g.ncell());
  EXPECT_EQ(*ranks.begin(), 0);
  EXPECT_EQ(*ranks.rbegin(), g.ncell() - 1);
  EXPECT_EQ(g.bin(0, 0, 0), 0);
  EXPECT_EQ(g.bin(1, 1, 1), 7);  // the first 2 x 2 x 2 octant comes first
}

TEST(Binning, HalfNeighbourListMatchesBruteForce)
{
  DemSystem dem = random_system(300, 3);
  dem.sync_host();
  const ParticleSoA& p = dem.particles;
  const NeighborView nl = dem.neighbors();
  std::set<std::pair<Id, Id>> listed;
  for (Index i = 0; i < p.size(); ++i)
    for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const Index j = nl.j[k];
      EXPECT_LT(p.id[i], p.id[j]) << "the lower id owns the pair";
      EXPECT_TRUE(listed.insert({p.id[i], p.id[j]}).second) << "pair listed twice";
    }
  // Brute force: every pair within r_i + r_j + skin (exact comparison, same arithmetic order).
  std::set<std::pair<Id, Id>> want;
  for (Index i = 0; i < p.size(); ++i)
    for (Index j = 0; j < p.size(); ++j) {
      if (p.id[i] >= p.id[j]) continue;
      const double dx = min_image(p.x[i] - p.x[j], dem.box.len[0], true);
      const double dy = min_image(p.y[i] - p.y[j], dem.box.len[1], true);
      const double dz = p.z[i] - p.z[j];
      const double cut = p.radius[i] + p.radius[j] + dem.skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut) want.insert({p.id[i], p.id[j]});
    }
  EXPECT_GT(want.size(), 100u);
  EXPECT_EQ(listed, want);
}

namespace {

// Eight rows of eight spheres, each row a chain along x pressed between the walls x = 0 (wall 0)
// and x = L (wall 1), every sphere overlapping its neighbours and the end ones the walls, sliding
// and spinning without gravity: after 100 steps every contact carries tangential history.
void pressed_rows(DemSystem& dem)
{
  const double r = 100e-6;
  cftest::set_box(dem, 15.68 * r, 2e-3, 4e-3, 0, 1, 0);
  cftest::add_wall(dem, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1);
  cftest::add_wall(dem, 15.68 * r, 0.0, 0.0, -1.0, 0.0, 0.0, 1);
  cftest::single_material_table(dem, 1e8, 0.3, cftest::interaction(0.5, 0.5, 0.0));
  dem.dt = 2e-7;
  dem.gravity[2] = 0.0;
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 64; ++k) {
    dem.particles.add(k, 0, (0.98 + 1.96 * (k % 8)) * r, (1.0 + 2.5 * (k / 8)) * r, 5e-4, r,
                      2500.0);
    dem.particles.vy[k] = 0.05 * u(gen);
    dem.particles.vz[k] = 0.05 * u(gen);
    dem.particles.wx[k] = 500.0 * u(gen);
  }
  dem.finalize();
  dem.advance(100);
}

struct Slot {
  Id partner;
  double sx, sy, sz;
  bool operator==(const Slot& o) const
  {
    return partner == o.partner && sx == o.sx && sy == o.sy && sz == o.sz;
  }
};

// The history slots of every particle by id (after pack_history).
std::vector<std::vector<Slot>> slots_by_id(const ParticleSoA& p)
{
  std::vector<std::vector<Slot>> out(static_cast<std::size_t>(p.size()));
  const int c = p.hist_cur, cap = p.hist_cap();
  for (Index i = 0; i < p.size(); ++i)
    for (int s = 0; s < p.hist_n[c][i]; ++s) {
      const Index q = i * cap + s;
      out[static_cast<std::size_t>(p.id[i])].push_back(
          {p.hist_id[c][q], p.hist_sx[c][q], p.hist_sy[c][q], p.hist_sz[c][q]});
    }
  return out;
}

}  // namespace

TEST(Binning, SecondBatchAfterARebuildKeepsTheHistory)
{
  // A pour's next batch: spheres added on the host (after sync_host) once the list exists. The
  // rebuild that takes them up must carry the old list's history through the slots of the
  // particles that list knew (its own count and wall stride, not the new count). Against the same
  // layer stepped without the batch, far below it: the old spheres' history after one more step
  // is bit for bit the same (a pair's history update reads only the pair and the opening
  // half-kick, both unchanged), the contacts with wall 1 included (stored at w * n + i: the stride
  // must be the old n); the new spheres, far above the rows, have none.
  DemSystem ref, poured;
  pressed_rows(ref);
  pressed_rows(poured);
  poured.sync_host();
  for (int k = 0; k < 16; ++k)
    poured.particles.add(64 + k, 0, (1.0 + 4.0 * (k % 4)) * 100e-6, (1.0 + 4.0 * (k / 4)) * 100e-6,
                         3e-3, 100e-6, 2500.0);
  const long builds = poured.neighbor_builds();
  ref.step();
  poured.step();
  EXPECT_EQ(poured.neighbor_builds(), builds + 1) << "the batch is taken up by a rebuild";
  EXPECT_EQ(poured.neighbors().n, 80);
  ref.pack_history();
  poured.pack_history();
  const auto want = slots_by_id(ref.particles), got = slots_by_id(poured.particles);
  ASSERT_EQ(got.size(), 80u);
  long pairs = 0, far_wall = 0;
  for (std::size_t id = 0; id < 64; ++id) {
    EXPECT_TRUE(got[id] == want[id]) << "history of particle " << id;
    for (const Slot& s : want[id]) {
      pairs += s.partner >= 0;
      far_wall += s.partner == wall_partner_id(1);
    }
  }
  for (std::size_t id = 64; id < 80; ++id) EXPECT_TRUE(got[id].empty()) << "new particle " << id;
  EXPECT_EQ(pairs, 56) << "the test must carry the history of every pair in the rows";
  EXPECT_EQ(far_wall, 8) << "and of every row's contact with wall 1";
}
