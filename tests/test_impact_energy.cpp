// The energy of one impact in liquid without lubrication (issue 21 point 1; sec. 4.3.2, Eq. 4.2):
// a sphere launched at the wall, or two spheres launched at each other, through the two-way coupled
// liquid of cases/collision_liquid.toml (ZrO2, dry e_n 0.846, ethanol or water, h = 3 d), from
// St 1.5 to 2000.
//
// Checked for each impact:
//  - the effective restitution (host/impact.hpp: separation speed when the surfaces part over the
//    largest approach speed inside the region gap < R) is at most the dry restitution the engine
//    gives at the same impact speed and time step (the same case with the fluid off and no
//    gravity): a liquid without lubrication can only take energy from a collision. No slack: the
//    dry run carries the same integration error.
//  - the energy budget over the collision, from entering the region gap < R to leaving it again
//    (or the top of the rebound, or a tenth of the rebound speed lost):
//      E = sum 1/2 m v^2 + U_el(delta) - sum (m - rho_f V_p) g . x
//      dE = W_drag - D_contact
//    with U_el = 2/5 k_n sqrt(R*) delta^(5/2) (the potential of Eq. 2.39), the contact dissipation
//    D = int gamma_n(delta) v_n^2 dt (Eq. 2.43) and the drag work W = int beta (u - v) . v dt
//    (Eqs. 2.10-2.16 with the frozen fluid of the step), all written out here from the state of
//    each DEM step (midpoint rule). Buoyancy enters as the exact rho_f V_p g, not as the sampled
//    pressure force: the work of any dynamic pressure force (the frozen grad p lagging the
//    contact, the suspected source of energy in the explicit coupling) shows up as imbalance. The
//    budget must close to 1 % of the impact energy (the bound; the midpoint rule over the
//    >= 150 steps of a contact is good to about 1e-4 of it).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "coupling.hpp"
#include "impact.hpp"
#include "run.hpp"
#include "simulation.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

struct Impact {
  const char* name;
  bool wall;
  double d, v;  // diameter [m], launch speed (pair: relative) [m/s]
  bool water, gravity;
};

// Named in test listings (ctest shows the parameter) by its name.
void PrintTo(const Impact& k, std::ostream* os) { *os << k.name; }

std::vector<std::string> impact_sets(const Impact& k)
{
  char b[96];
  std::vector<std::string> s = {"lubrication.enabled=false", "experiment.release_height=0"};
  std::snprintf(b, sizeof b, "species.particle.diameter=%.9g", k.d);
  s.push_back(b);
  const double h = 3.0 * k.d;  // h = 3 d, a 4 x 4 x 14 column
  std::snprintf(b, sizeof b, "domain.cell_size=%.9g", h);
  s.push_back(b);
  std::snprintf(b, sizeof b, "domain.size=[%.9g,%.9g,%.9g]", 4 * h, 4 * h, 14 * h);
  s.push_back(b);
  std::snprintf(b, sizeof b, "experiment.impact_velocity=%.9g", k.v);
  s.push_back(b);
  s.push_back(k.wall ? "experiment.target=wall" : "experiment.target=particle");
  if (k.water) {
    s.push_back("fluid.density=1000");
    s.push_back("fluid.viscosity=1e-3");
  }
  if (!k.gravity) s.push_back("domain.gravity=[0,0,0]");
  return s;
}

Case impact_case(const std::vector<std::string>& sets)
{
  return load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/collision_liquid.toml", sets);
}

RunOptions quiet_options(const std::string& name)
{
  RunOptions o;
  o.quiet = true;
  o.threads = 1;
  o.out_dir = std::string(CAKEFLOW_TEST_OUT) + "/impact_energy/" + name;
  return o;
}

// The engine's dry restitution at impact speed v: the same contact with the fluid off, no gravity.
double dry_restitution(const Impact& k, double v)
{
  std::vector<std::string> sets = impact_sets(k);
  char b[64];
  std::snprintf(b, sizeof b, "experiment.impact_velocity=%.9g", v);
  sets.push_back(b);
  sets.push_back("domain.gravity=[0,0,0]");
  // The liquid case with its fluid switched off (a case file may not set fluid keys in a dry run).
  Case c = impact_case(sets);
  c.fluid.enabled = false;
  return cftest::summary_number(run_case(c, quiet_options(std::string(k.name) + "_dry")),
                                "restitution");
}

struct Budget {
  double u_in = 0.0, e = 0.0, st = 0.0, impact_energy = 0.0, imbalance = 0.0, drag_work = 0.0,
         dissipation = 0.0;
};

struct Kinematics {
  std::vector<double> x[3], v[3];  // by id
};

Kinematics kinematics(const ParticleSoA& p)
{
  Kinematics k;
  for (int a = 0; a < 3; ++a) {
    k.x[a].resize(p.size());
    k.v[a].resize(p.size());
  }
  for (Index i = 0; i < p.size(); ++i) {
    const Id id = p.id[i];
    k.x[0][id] = p.x[i], k.x[1][id] = p.y[i], k.x[2][id] = p.z[i];
    k.v[0][id] = p.vx[i], k.v[1][id] = p.vy[i], k.v[2][id] = p.vz[i];
  }
  return k;
}

Budget run_budget(const Impact& k)
{
  const Case c = impact_case(impact_sets(k));
  const RunOptions o = quiet_options(k.name);
  Simulation sim(c, o);
  DemSystem& dem = sim.dem;
  const double range = 0.5 * k.d;  // no lubrication: the region of Eq. 4.2 is gap < R
  place_impact(c, k.wall, 1.05 * range, dem.particles);
  dem.finalize();
  const FluidProps& pr = sim.add_fluid(ZBoundary::Wall, ZBoundary::Outlet, true).props;
  const Coupling& cp = *sim.coupling;
  const ParticleSoA& p = dem.particles;
  const Index n = p.size();
  // The pair's law (particle-particle, or the particle against the bottom wall's material).
  int mat = 0;
  for (int w = 0; w < dem.walls.n; ++w)
    if (k.wall && dem.walls.nz[w] > 0.5) mat = dem.walls.material[w];
  const PairLaw& law = dem.table.at(0, mat);
  const double m_eff = k.wall ? p.mass[0] : 0.5 * p.mass[0];
  const double r_eff = k.wall ? 0.5 * k.d : 0.25 * k.d;
  const double v_p = M_PI / 6.0 * k.d * k.d * k.d, dt = dem.dt;
  const double g[3] = {c.domain.gravity[0], c.domain.gravity[1], c.domain.gravity[2]};

  auto energy = [&](const Kinematics& q, double gap) {
    double e = 0.0;
    for (Index id = 0; id < n; ++id)
      for (int a = 0; a < 3; ++a)
        e += 0.5 * p.mass[0] * q.v[a][id] * q.v[a][id] -
             (p.mass[0] - pr.rho * v_p) * g[a] * q.x[a][id];
    const double delta = gap < 0.0 ? -gap : 0.0;
    return e + 0.4 * law.k_n * std::sqrt(r_eff) * std::pow(delta, 2.5);  // Eq. 2.39's potential
  };
  ImpactTrack track{range};
  Kinematics prev = kinematics(p);
  Approach a_prev = approach_of(p, k.wall);
  Budget b;
  double e_start = 0.0;
  bool in_window = false, done = false;
  Observer obs;
  obs.steps_to_next = [](long) { return 1L; };
  obs.after_batch = [&] {
    const Kinematics now = kinematics(p);
    const Approach a = approach_of(p, k.wall);
    const int phase_before = track.phase;
    const bool finished = track.see(a);
    if (phase_before == 0 && track.phase >= 1) {  // the window opens on entering the region
      in_window = true;
      e_start = energy(now, a.gap);
    } else if (in_window) {
      cp.sync_host();  // the samples below (device path)
      // Drag work, Eqs. 2.10-2.16 with the step's frozen beta and u, at the mid-step velocity.
      for (Index id = 0; id < n; ++id)
        for (int ax = 0; ax < 3; ++ax) {
          const double vm = 0.5 * (prev.v[ax][id] + now.v[ax][id]);
          const double u = ax == 0 ? cp.ux[id] : (ax == 1 ? cp.uy[id] : cp.uz[id]);
          b.drag_work += cp.beta[id] * (u - vm) * vm * dt;
        }
      // Contact dissipation, Eq. 2.43: gamma_n = c_n sqrt(m* sqrt(R* delta)).
      const double delta = -0.5 * (a.gap + a_prev.gap), vn = 0.5 * (a.vn + a_prev.vn);
      if (delta > 0.0)
        b.dissipation += law.c_n * std::sqrt(m_eff * std::sqrt(r_eff * delta)) * vn * vn * dt;
    }
    prev = now;
    a_prev = a;
    // Out of the region, at the top of the rebound, or (no gravity: drag alone never reverses the
    // sphere) once it has lost a tenth of its rebound speed.
    const bool out =
        track.phase == 3 && (a.gap >= range || a.vn <= 0.0 || a.vn < 0.9 * track.u_out);
    if (in_window && (out || finished)) {
      b.imbalance = energy(now, a.gap) - e_start - (b.drag_work - b.dissipation);
      done = true;
    }
    return done;
  };
  sim.run(0.0, c.time.end, obs);
  EXPECT_TRUE(done) << k.name << ": the collision did not end within time.end";
  b.u_in = track.u_in;
  b.e = track.u_in > 0.0 ? track.u_out / track.u_in : 0.0;
  b.st = m_eff * track.u_in / (6.0 * M_PI * pr.mu * r_eff * r_eff);  // Eq. 3.1, reduced pair
  b.impact_energy = 0.5 * m_eff * track.u_in * track.u_in;
  return b;
}

}  // namespace

class ImpactEnergy : public ::testing::TestWithParam<Impact> {};

TEST_P(ImpactEnergy, LiquidWithoutLubricationTakesEnergyAndTheBudgetCloses)
{
  const Impact& k = GetParam();
  const Budget b = run_budget(k);
  ASSERT_GT(b.e, 0.0) << k.name << ": no rebound";
  const double e_dry = dry_restitution(k, b.u_in);
  std::printf(
      "%-16s St %8.2f  e %.5f  e_dry %.5f  drag work %+.3e  contact %.3e  "
      "imbalance %+.2e of %.3e J (%.4f %%)\n",
      k.name, b.st, b.e, e_dry, b.drag_work, b.dissipation, b.imbalance, b.impact_energy,
      100.0 * b.imbalance / b.impact_energy);
  EXPECT_LE(b.e, e_dry) << k.name;
  EXPECT_LT(std::fabs(b.imbalance), 0.01 * b.impact_energy) << k.name;
}

// Sphere-wall from St 1.5 (no gravity: drag slows the sphere over the gap; a slower or smaller
// sphere stops short of the wall) to 1000, and
// sphere-sphere (zero total momentum, St of the reduced pair) from 2 to 2000.
INSTANTIATE_TEST_SUITE_P(
    StOneToThousand, ImpactEnergy,
    ::testing::Values(Impact{"wall_100um_st1", true, 100e-6, 0.025, false, false},
                      Impact{"wall_500um_st16", true, 500e-6, 0.05, false, true},
                      Impact{"wall_300um_water", true, 300e-6, 0.3, true, true},
                      Impact{"wall_800um_st1000", true, 800e-6, 2.0, false, true},
                      Impact{"pair_100um_st2", false, 100e-6, 0.02, false, false},
                      Impact{"pair_500um_st120", false, 500e-6, 0.2, false, true},
                      Impact{"pair_800um_st2000", false, 800e-6, 2.0, false, true}),
    [](const ::testing::TestParamInfo<Impact>& i) { return std::string(i.param.name); });
