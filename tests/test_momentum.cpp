// tests/test_momentum.cpp -- conservation of linear momentum and thread-count independence in a
// fully periodic, wall-free granular gas with friction and rolling friction (DESIGN sec. 3).
//
// Every pair force is evaluated once and applied as +f / -f (cakeflow/laws/contact.hpp), so the pair terms
// cancel exactly; what is left is round-off from the order in which each particle's contributions
// are summed and from the velocity updates.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "test_support.hpp"

using namespace cakeflow;

namespace {

constexpr int kN = 1000;
constexpr long kSteps = 2000;
constexpr double kDt = 5e-7;  // 0.4 t_Rayleigh of the small grains is 7.6e-7 s (Eq. 2.68)

// Two species: 250 um glass (E 1e8) and 180 um, denser and stiffer grains (E 2e8); half each.
constexpr double kRad[2] = {125e-6, 90e-6};
constexpr double kRho[2] = {2500.0, 3000.0};
constexpr double kE[2] = {1e8, 2e8};
constexpr double kNu = 0.3;

double box_length()
{
  double vol = 0.0;
  for (int s = 0; s < 2; ++s) vol += 0.5 * kN * 4.0 / 3.0 * cftest::kPi * std::pow(kRad[s], 3);
  return std::cbrt(vol / 0.3);  // solid fraction 0.3
}

// Random sequential addition of the spheres (non-overlapping across the periodic faces), random
// velocities (normal, 0.1 m/s per component) and spins (normal, 0.1 m/s / R per component).
void build_gas(DemSystem& dem)
{
  const double L = box_length();
  cftest::set_box(dem, L, L, L, 1, 1, 1);  // no walls
  const InteractionSpec spec = cftest::interaction(0.5, 0.3, 0.01);
  dem.table = ContactTable{};
  dem.table.n_mat = 3;  // two species + the (unused) wall material
  const double e_mat[3] = {kE[0], kE[1], kE[0]};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) dem.table.at(a, b) = mix_pair(e_mat[a], kNu, e_mat[b], kNu, spec);
  dem.dt = kDt;
  dem.gravity[0] = dem.gravity[1] = dem.gravity[2] = 0.0;

  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> px, py, pz, pr;
  auto min_img = [L](double d) { return d - L * std::nearbyint(d / L); };
  for (int i = 0; i < kN; ++i) {
    const int s = i < kN / 2 ? 0 : 1;  // large ones first
    const double r = kRad[s];
    for (int tries = 0;; ++tries) {
      ASSERT_LT(tries, 100000) << "could not place particle " << i;
      const double x = L * u01(rng), y = L * u01(rng), z = L * u01(rng);
      bool ok = true;
      for (std::size_t k = 0; k < px.size() && ok; ++k) {
        const double dx = min_img(x - px[k]), dy = min_img(y - py[k]), dz = min_img(z - pz[k]);
        const double rs = r + pr[k];
        ok = dx * dx + dy * dy + dz * dz > rs * rs;
      }
      if (!ok) continue;
      px.push_back(x);
      py.push_back(y);
      pz.push_back(z);
      pr.push_back(r);
      dem.particles.add(i, s, x, y, z, r, kRho[s]);
      dem.particles.vx[i] = 0.1 * gauss(rng);
      dem.particles.vy[i] = 0.1 * gauss(rng);
      dem.particles.vz[i] = 0.1 * gauss(rng);
      dem.particles.wx[i] = 0.1 / r * gauss(rng);
      dem.particles.wy[i] = 0.1 / r * gauss(rng);
      dem.particles.wz[i] = 0.1 / r * gauss(rng);
      break;
    }
  }
  dem.finalize();
}

struct Momentum {
  long double p[3] = {0, 0, 0};
  long double scale = 0;  // sum_i m_i |v_i|
};

Momentum momentum(const ParticleSoA& p)
{
  Momentum m;
  for (Index i = 0; i < p.size(); ++i) {
    m.p[0] += static_cast<long double>(p.mass[i]) * p.vx[i];
    m.p[1] += static_cast<long double>(p.mass[i]) * p.vy[i];
    m.p[2] += static_cast<long double>(p.mass[i]) * p.vz[i];
    m.scale += p.mass[i] * std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  }
  return m;
}

// The touching particle-particle pairs (overlap > 0) of the half neighbour list, as (owner id,
// partner id); the list holds every pair within r_i + r_j + skin, so no contact is missed.
std::set<std::pair<Id, Id>> contact_pairs(DemSystem& dem)
{
  std::set<std::pair<Id, Id>> out;
  const ParticleSoA& p = dem.particles;
  const NeighborView nl = dem.neighbors();
  auto img = [&](double d, int a) {
    return d - dem.box.len[a] * std::nearbyint(d / dem.box.len[a]);
  };
  for (Index i = 0; i < p.size(); ++i)
    for (Index k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const Index j = nl.j[k];
      const double dx = img(p.x[i] - p.x[j], 0), dy = img(p.y[i] - p.y[j], 1),
                   dz = img(p.z[i] - p.z[j], 2);
      const double rs = p.radius[i] + p.radius[j];
      if (dx * dx + dy * dy + dz * dz < rs * rs) out.emplace(p.id[i], p.id[j]);
    }
  return out;
}

struct RunResult {
  Momentum start, end;
  double ke_start = 0.0, ke_end = 0.0;
  long collisions = 0;  // distinct particle-particle contacts that began during the run
  long max_active = 0;  // most particle-particle contacts at one time
  long builds = 0;
  double seconds = 0.0;
  bool overflow = false;
  std::vector<double> state;  // x y z vx vy vz wx wy wz per particle, ordered by id
};

// `block` and `margin` set DemSystem::contact_block and near_margin (0: the defaults); batch > 0
// runs the steps through DemSystem::advance in batches of that many (no per-step observation).
RunResult run_gas(int threads, Index block = 0, double margin = 0.0, long steps = kSteps,
                  long batch = 0, bool fluid = false)
{
  omp_set_num_threads(threads);
  DemSystem dem;
  dem.contact_block = block;
  dem.near_margin = margin;
  build_gas(dem);
  // fluid: a frozen fluid as a coupling leaves it between fluid steps (by particle id): a shear
  // flow, a drag coefficient per particle and a constant pressure-gradient force.
  std::vector<double> fl[7];
  if (fluid) {
    const std::size_t n = dem.particles.size();
    for (auto& a : fl) a.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto id = static_cast<std::size_t>(dem.particles.id[i]);
      const double m = dem.particles.mass[i];
      fl[0][id] = 0.05 * std::sin(1e3 * dem.particles.z[i]);  // u_x [m/s]
      fl[2][id] = -0.02;                                      // u_z
      fl[3][id] = 2e-7 * m / 3e-4;                            // f_x [N]
      fl[6][id] = m / 5e-3;                                   // beta: response time 5 ms [kg/s]
    }
    // Resident on an offload device, as the coupling's arrays are (host/coupling.cpp).
    for (auto& a : fl) device::enter(a.data(), static_cast<Index>(n));
    dem.fluid_forces.ux = device::device_ptr(fl[0].data());
    dem.fluid_forces.uy = device::device_ptr(fl[1].data());
    dem.fluid_forces.uz = device::device_ptr(fl[2].data());
    dem.fluid_forces.fx = device::device_ptr(fl[3].data());
    dem.fluid_forces.fy = device::device_ptr(fl[4].data());
    dem.fluid_forces.fz = device::device_ptr(fl[5].data());
    dem.fluid_forces.beta = device::device_ptr(fl[6].data());
  }
  RunResult r;
  r.start = momentum(dem.particles);
  StepStats e0 = dem.energies();
  r.ke_start = e0.ke_trans + e0.ke_rot;
  // A touching pair absent from the previous step's set is a new collision.
  const auto t0 = std::chrono::steady_clock::now();
  std::set<std::pair<Id, Id>> active = contact_pairs(dem), now;
  for (long k = 0; k < steps && batch > 0; k += batch) dem.advance(std::min(batch, steps - k));
  for (long k = 0; k < steps && batch <= 0; ++k) {
    dem.step();
    dem.sync_host();  // the host copies (an offload run keeps the state on the device)
    now = contact_pairs(dem);
    for (const auto& pr : now)
      if (!active.count(pr)) ++r.collisions;
    r.max_active = std::max(r.max_active, static_cast<long>(now.size()));
    active.swap(now);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  dem.sync_host();
  r.end = momentum(dem.particles);
  StepStats e1 = dem.energies();
  r.ke_end = e1.ke_trans + e1.ke_rot;
  r.builds = dem.neighbor_builds();
  r.overflow = dem.history_overflowed();
  const ParticleSoA& p = dem.particles;
  r.state.assign(static_cast<std::size_t>(9 * kN), 0.0);
  for (Index k = 0; k < p.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(p.id[k]);
    const double v[9] = {p.x[k],  p.y[k],  p.z[k],  p.vx[k], p.vy[k],
                         p.vz[k], p.wx[k], p.wy[k], p.wz[k]};
    for (int c = 0; c < 9; ++c) r.state[9 * i + c] = v[c];
  }
  for (auto& a : fl) device::exit(a.data(), static_cast<Index>(a.size()));
  return r;
}

}  // namespace

// (f) 2000 steps of a colliding frictional gas: P_end = P_start to round-off, and the run is
// bitwise identical with 1 and 2 OpenMP threads.
TEST(Momentum, LinearMomentumConservedAndThreadCountIndependent)
{
  const int saved = omp_get_max_threads();
  const RunResult r1 = run_gas(1);
  const RunResult r2 = run_gas(2);
  omp_set_num_threads(saved);

  for (const RunResult* r : {&r1, &r2}) {
    long double dp2 = 0;
    for (int c = 0; c < 3; ++c)
      dp2 += (r->end.p[c] - r->start.p[c]) * (r->end.p[c] - r->start.p[c]);
    const double dp = std::sqrt(static_cast<double>(dp2));
    const double scale = static_cast<double>(r->start.scale);
    const double drop = 1.0 - r->ke_end / r->ke_start;
    std::printf(
        "%s: |P_end - P_start| = %.3e kg m/s = %.3e x sum m|v| (%.3e kg m/s); |P_start| "
        "= %.3e; KE dropped by %.1f %%; %ld collisions (%.2f per particle), at most %ld "
        "at once; %ld neighbour builds; %.2f s\n",
        r == &r1 ? "1 thread " : "2 threads", dp, dp / scale, scale,
        static_cast<double>(std::sqrt(r->start.p[0] * r->start.p[0] +
                                      r->start.p[1] * r->start.p[1] +
                                      r->start.p[2] * r->start.p[2])),
        100.0 * drop, r->collisions, 2.0 * static_cast<double>(r->collisions) / kN, r->max_active,
        r->builds, r->seconds);
    RecordProperty(r == &r1 ? "momentum_error_rel_1thread" : "momentum_error_rel_2threads",
                   std::to_string(dp / scale));
    // Pair forces are exactly antisymmetric; only the summation order into each particle and the
    // velocity updates round (~1e-16 relative per operation over a few thousand steps): 1e-12.
    EXPECT_LE(dp, 1e-12 * scale);
    // The test must exercise collisions: e_n = 0.5, friction and rolling friction dissipate.
    EXPECT_GT(drop, 0.01);
    EXPECT_GT(r->collisions, kN);  // every particle collides about twice or more
    EXPECT_GT(r->builds, 1);       // and the neighbour list was rebuilt (particles moved)
    EXPECT_FALSE(r->overflow);
  }

  // Bitwise identical final states (the fixed-order owner/partner sums and fixed-block reductions are
  // independent of the thread count): no tolerance.
  ASSERT_EQ(r1.state.size(), r2.state.size());
  long differing = 0;
  for (std::size_t k = 0; k < r1.state.size(); ++k)
    if (std::memcmp(&r1.state[k], &r2.state[k], sizeof(double)) != 0) ++differing;
  EXPECT_EQ(differing, 0) << "of " << r1.state.size() << " state components";
}

namespace {

long differing_components(const RunResult& a, const RunResult& b)
{
  long d = 0;
  for (std::size_t k = 0; k < a.state.size(); ++k)
    if (std::memcmp(&a.state[k], &b.state[k], sizeof(double)) != 0) ++d;
  return d;
}

}  // namespace

// The contact pass works in fixed blocks of particles; pairs that cross a block boundary go
// through the halo records (kernels/contact_pass.cpp). With 64-particle blocks most pairs of the gas
// cross one: momentum is still conserved to round-off, 1 and 2 threads agree bitwise, and over
// the first 300 steps the run agrees with the one-block run to round-off (only the order of a
// particle's force sum can differ, where it has several contacts at once; the gas is chaotic, so
// much longer runs would amplify that).
TEST(Momentum, ConservedAndThreadIndependentAcrossContactBlocks)
{
  const int saved = omp_get_max_threads();
  const RunResult b1 = run_gas(1, 64);
  const RunResult b2 = run_gas(2, 64);
  const RunResult shortb = run_gas(1, 64, 0.0, 300);
  const RunResult shortw = run_gas(1, 4096, 0.0, 300);
  omp_set_num_threads(saved);
  long double dp2 = 0;
  for (int c = 0; c < 3; ++c) dp2 += (b1.end.p[c] - b1.start.p[c]) * (b1.end.p[c] - b1.start.p[c]);
  // As the one-block test above: pair forces cancel exactly, sums round: 1e-12 of sum m|v|.
  EXPECT_LE(std::sqrt(static_cast<double>(dp2)), 1e-12 * static_cast<double>(b1.start.scale));
  EXPECT_GT(b1.collisions, kN);
  EXPECT_EQ(differing_components(b1, b2), 0) << "64-particle blocks, 1 vs 2 threads";
  // A sum order changes the last bit of a force; over 300 steps (about 0.2 collisions per
  // particle) that grows by far less than 1e6: 1e-10 of each component's scale is round-off.
  double worst = 0.0;
  for (std::size_t k = 0; k < shortb.state.size(); ++k) {
    const double scale = k % 9 < 3 ? box_length() : (k % 9 < 6 ? 0.1 : 0.1 / kRad[1]);
    worst = std::max(worst, std::fabs(shortb.state[k] - shortw.state[k]) / scale);
  }
  std::printf("64- vs 4096-particle blocks after 300 steps: largest difference %.2e (scaled)\n",
              worst);
  EXPECT_LT(worst, 1e-10);
}

// The contact pass scans only the near list (pairs within a margin of touching), remade when
// particles may have moved half the margin. The margin can only change how often it is remade:
// a margin of 1 m (every pair near, made once) and one of 1 nm (remade every step) give the
// default run to the last bit.
TEST(Momentum, NearListMarginChangesNoResult)
{
  const int saved = omp_get_max_threads();
  const RunResult def = run_gas(2);
  const RunResult wide = run_gas(2, 0, 1.0);
  const RunResult tight = run_gas(2, 0, 1e-9);
  omp_set_num_threads(saved);
  EXPECT_GT(def.collisions, kN);
  EXPECT_EQ(differing_components(def, wide), 0) << "margin 1 m";
  EXPECT_EQ(differing_components(def, tight), 0) << "margin 1 nm";
}

// DemSystem::advance fuses the end of each step with the opening of the next and keeps the state
// in the hot records between them; it must be the same computation as step() after step(), to the
// last bit, through neighbour rebuilds inside a batch and for batches of any length. Tolerance:
// none.
TEST(Momentum, AdvanceInBatchesEqualsSingleSteps)
{
  const int saved = omp_get_max_threads();
  const RunResult single = run_gas(2);
  const RunResult odd = run_gas(2, 0, 0.0, kSteps, 173);
  const RunResult whole = run_gas(1, 0, 0.0, kSteps, kSteps);
  omp_set_num_threads(saved);
  EXPECT_GT(single.builds, 2) << "rebuilds must fall inside batches";
  EXPECT_EQ(odd.builds, single.builds);
  EXPECT_EQ(whole.builds, single.builds);
  EXPECT_EQ(differing_components(single, odd), 0) << "batches of 173 steps";
  EXPECT_EQ(differing_components(single, whole), 0) << "one batch of every step, 1 thread";
}

// The same with fluid forces (a coupled run between two fluid steps): the drag at the half-step
// velocity joins the contact force in the pass that ends each step, fused or not. Tolerance: none.
TEST(Momentum, AdvanceInBatchesEqualsSingleStepsWithFluidForces)
{
  const int saved = omp_get_max_threads();
  const RunResult dry = run_gas(2);
  const RunResult single = run_gas(2, 0, 0.0, kSteps, 0, true);
  const RunResult odd = run_gas(2, 0, 0.0, kSteps, 173, true);
  const RunResult whole = run_gas(1, 0, 0.0, kSteps, kSteps, true);
  omp_set_num_threads(saved);
  EXPECT_GT(differing_components(dry, single), 0) << "the fluid forces must act";
  EXPECT_GT(single.builds, 2) << "rebuilds must fall inside batches";
  EXPECT_EQ(differing_components(single, odd), 0) << "batches of 173 steps";
  EXPECT_EQ(differing_components(single, whole), 0) << "one batch of every step, 1 thread";
}
