// tests/test_collision.cpp -- binary collisions (sec. 2.4.2.1, Eqs. 2.39-2.44, 2.70) through the
// collision experiment of cases/collision.toml: 250 um glass spheres, E = 1e8 Pa, nu = 0.3,
// rho = 2500 kg/m^3, head-on onto the bottom wall or onto a second identical sphere.
//
//  - the rebound velocity equals an independent RK4 integration of the same normal force law;
//  - the restitution does not depend on the impact velocity (the damping of Eq. 2.43 scales with
//    the Hertz stiffness, so the collision is self-similar in v);
//  - an elastic impact lasts the Hertz time 2.868 (m*^2 / (R* E*^2 v))^(1/5).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "run.hpp"
#include "test_support.hpp"

using namespace cakeflow;

namespace {

// Material of cases/collision.toml (the wall defaults to the particle's material).
constexpr double kRadius = 125e-6;
constexpr double kDensity = 2500.0;
constexpr double kYoungs = 1e8;
constexpr double kPoisson = 0.3;

struct Pair {
  double m_eff, r_eff, e_star;
};

// Effective properties for a sphere-wall (R* = R, m* = m) or a sphere-sphere impact of equal
// spheres (R* = R/2, m* = m/2), Eqs. 2.40, 2.41, 2.44.
Pair pair_of(const std::string& target)
{
  const double m = cftest::sphere_mass(kRadius, kDensity);
  const double es = cftest::e_star_same(kYoungs, kPoisson);
  if (target == "wall") return {m, kRadius, es};
  return {0.5 * m, 0.5 * kRadius, es};
}

ExperimentResult collide(const std::string& target, double e_n, double v, const std::string& dt,
                         const std::string& tag)
{
  char buf[64];
  std::vector<std::string> sets;
  std::snprintf(buf, sizeof buf, "interaction.restitution=%.17g", e_n);
  sets.push_back(buf);
  std::snprintf(buf, sizeof buf, "experiment.impact_velocity=%.17g", v);
  sets.push_back(buf);
  sets.push_back("experiment.target=" + target);
  if (!dt.empty()) sets.push_back("time.dt=" + dt);
  // Slow impacts need longer than the default 2e-4 s (the initial gap is 1 um).
  sets.push_back("time.end=1e-3");
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/collision.toml", sets);
  RunOptions o;
  o.out_dir = cftest::out_dir(tag);
  o.quiet = true;
  return run_collision(c, o);
}

using Collision = cftest::SingleThreadTest;

}  // namespace

// The reference integrator itself: an elastic impact conserves energy (rebound = v0) and lasts the
// Hertz time; a damped one matches the closed-form e(beta) of the Tsuji model only roughly, so
// only energy loss is asserted there.
TEST_F(Collision, ReferenceIntegratorReproducesHertzTheory)
{
  const Pair p = pair_of("wall");
  for (double v : {0.01, 0.1, 1.0}) {
    const cftest::ImpactSolution s = cftest::reference_impact(p.m_eff, p.r_eff, p.e_star, 1.0, v);
    // RK4 with t_c/1e5 steps: the truncation error is ~1e-9; 1e-6 leaves room for the kink of
    // d^(3/2) at d = 0.
    EXPECT_NEAR(s.rebound_velocity / v, 1.0, 1e-6);
    // 2.868 is the exact Hertz coefficient to 4 digits (2.9432 (15/16)^(2/5) = 2.8683): 1e-3.
    EXPECT_NEAR(s.duration / cftest::hertz_duration(p.m_eff, p.r_eff, p.e_star, v), 1.0, 1e-3);
  }
  for (double e : {0.1, 0.5, 0.9}) {
    const cftest::ImpactSolution s = cftest::reference_impact(p.m_eff, p.r_eff, p.e_star, e, 0.1);
    std::printf("reference ODE: e_n input %.2f -> restitution %.7f\n", e, s.rebound_velocity / 0.1);
    EXPECT_LT(s.rebound_velocity, 0.1);
    EXPECT_GT(s.rebound_velocity, 0.0);
    // Converged: halving the step changes the rebound by < 1e-6 relative (the d^(1/4) kink at
    // d = 0 limits RK4's order there; 1e-6 is still 5000 x below the 0.5 % the engine is held to).
    const cftest::ImpactSolution s2 =
        cftest::reference_impact(p.m_eff, p.r_eff, p.e_star, e, 0.1, 2e5);
    EXPECT_NEAR(s2.rebound_velocity / s.rebound_velocity, 1.0, 1e-6);
  }
}

// (a) The engine's rebound velocity at the dt of cases/collision.toml (2.5e-8 s, ~t_c/740) equals
// the reference ODE of the same force law.
TEST_F(Collision, ReboundVelocityMatchesReferenceOdeForWallAndSphere)
{
  const double v = 0.1;
  for (const std::string target : {"wall", "particle"}) {
    const Pair p = pair_of(target);
    for (double e : {0.1, 0.5, 0.9}) {
      const ExperimentResult r = collide(target, e, v, "", "rebound_" + target);
      const cftest::ImpactSolution ref = cftest::reference_impact(p.m_eff, p.r_eff, p.e_star, e, v);
      const double got = r.summary.number("rebound_velocity");
      const double rel = got / ref.rebound_velocity - 1.0;
      std::printf(
          "%-8s e_n %.1f: engine rebound %.6e m/s, ODE %.6e m/s, rel. diff %+.3e "
          "(engine e %.5f)\n",
          target.c_str(), e, got, ref.rebound_velocity, rel, r.summary.number("restitution"));
      char key[64];
      std::snprintf(key, sizeof key, "rebound_reldiff_%s_e%.1f", target.c_str(), e);
      ::testing::Test::RecordProperty(key, std::to_string(rel));
      // 0.5 % is the accuracy required of the engine at the case's own dt (t_c/740). Velocity
      // Verlet evaluates the dashpot with the half-step velocity, an O(dt) error that grows with
      // the damping (largest at e_n = 0.1).
      EXPECT_NEAR(rel, 0.0, 5e-3) << target << " e_n=" << e;
    }
  }
}

// (a) The restitution is the same for impacts from 0.01 to 1 m/s (self-similar law).
TEST_F(Collision, RestitutionIndependentOfImpactVelocity)
{
  const std::vector<double> speeds = {0.01, 0.03, 0.1, 0.3, 1.0};
  for (const std::string target : {"wall", "particle"}) {
    for (double e : {0.1, 0.5, 0.9}) {
      std::vector<double> rest;
      for (double v : speeds) {
        const ExperimentResult r = collide(target, e, v, "2e-8", "restitution_" + target);
        rest.push_back(r.summary.number("restitution"));
      }
      const double ref = rest[2];  // at 0.1 m/s
      std::printf("%-8s e_n %.1f: restitution", target.c_str(), e);
      for (std::size_t k = 0; k < speeds.size(); ++k) {
        std::printf("  %.5f @ %g m/s", rest[k], speeds[k]);
        char key[80];
        std::snprintf(key, sizeof key, "restitution_%s_e%.1f_v%g", target.c_str(), e, speeds[k]);
        ::testing::Test::RecordProperty(key, std::to_string(rest[k]));
      }
      std::printf("\n");
      for (std::size_t k = 0; k < speeds.size(); ++k)
        // dt = 2e-8 s is <= t_c/580 at every speed: the integration error is well below 1 %,
        // the bound the law promises for velocity independence.
        EXPECT_NEAR(rest[k] / ref, 1.0, 1e-2) << target << " e_n=" << e << " v=" << speeds[k];
    }
  }
}

// (b) An elastic (e_n = 1) impact lasts 2.868 (m*^2 / (R* E*^2 v))^(1/5) (Eq. 2.70).
TEST_F(Collision, ElasticContactDurationMatchesHertz)
{
  for (const std::string target : {"wall", "particle"}) {
    const Pair p = pair_of(target);
    for (double v : {0.01, 0.1, 1.0}) {
      const ExperimentResult r = collide(target, 1.0, v, "", "hertz_" + target);
      const double t_hertz = cftest::hertz_duration(p.m_eff, p.r_eff, p.e_star, v);
      const double ratio = r.summary.number("contact_duration") / t_hertz;
      std::printf("%-8s v %5.2f m/s: contact %.5e s, Hertz %.5e s, ratio %.5f, restitution %.6f\n",
                  target.c_str(), v, r.summary.number("contact_duration"), t_hertz, ratio,
                  r.summary.number("restitution"));
      char key[64];
      std::snprintf(key, sizeof key, "hertz_ratio_%s_v%g", target.c_str(), v);
      ::testing::Test::RecordProperty(key, std::to_string(ratio));
      // dt = 2.5e-8 s resolves t_c (>= 1e-5 s) with >= 400 steps and the crossings are interpolated;
      // 2 % is the required accuracy.
      EXPECT_NEAR(ratio, 1.0, 2e-2) << target << " v=" << v;
      // Elastic: no energy is lost, up to the O(dt^2) error of velocity Verlet.
      EXPECT_NEAR(r.summary.number("restitution"), 1.0, 1e-3) << target << " v=" << v;
    }
  }
}

// A sphere released from rest at a gap h above the wall: gravity sets the impact speed sqrt(2 g h),
// and the restitution is still the input e_n.
TEST_F(Collision, ReleaseFromRestHitsAtFreeFallSpeed)
{
  const double h = 2e-4;  // m: v = sqrt(2 g h) = 0.0626 m/s
  const Case c =
      load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/collision.toml",
                {"experiment.impact_velocity=0", "experiment.release_height=2e-4",
                 "domain.gravity=[0,0,-9.81]", "time.end=0.02", "interaction.restitution=0.5"});
  RunOptions o;
  o.out_dir = cftest::out_dir("release");
  o.quiet = true;
  const ExperimentResult r = run_collision(c, o);
  // Velocity Verlet integrates free fall exactly; the speed is sampled at the last step before
  // contact, g dt / v = 4e-6 short of the touch-down speed: 1e-4 relative.
  EXPECT_NEAR(r.summary.number("impact_velocity"), std::sqrt(2 * 9.81 * h),
              1e-4 * std::sqrt(2 * 9.81 * h));
  // Gravity acts during the ~20 us contact too (g t_c / v ~ 3e-3 of the rebound): within 1 %.
  EXPECT_NEAR(r.summary.number("restitution"), 0.5, 5e-3);
}
