// tests/test_adhesion.cpp -- the JKR pull-off force of Eqs. 2.53-2.54: F_JKR = 3/2 pi R* W_a,
// acting while the surfaces overlap; and the adhesive load of the Coulomb limit and the rolling
// torque (Eqs. 2.45, 2.56; interaction.adhesive_load): the seed's net |f_el - F_JKR| or
// Thornton-Yin's f_el + F_JKR.
//
// A sphere hangs from a ceiling (the top wall, inward normal -z) with gravity pulling it away.
// It stays attached when m g < F_JKR and falls freely when m g > F_JKR.
//
// Material: E = 1e6 Pa (a soft, cohesive powder grain), nu = 0.3, R = 125 um, rho = 2500.
// Why E = 1e6: W_a is fixed by the load ratio (F_JKR = 1.2 or 0.8 m g, i.e. W_a ~ 4e-4 J/m^2), so
// the elastic force scale has to be small against it for the set-up to mean something. At the
// start overlap 1e-4 R the Hertz force is then 4/3 E* sqrt(R) d^(3/2) = 0.057 m g, well below
// F_JKR, and the adhesive equilibrium overlap (F_el = F_JKR - m g) is 2.3e-4 R > 1e-4 R: the
// sphere is pulled in from the start instead of being pushed off by a stiff spring. With glass
// stiffness (1e8 Pa) the same start overlap would store a force of 5.7 m g and the test would
// measure the rebound, not the adhesion.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cakeflow/laws/contact.hpp"
#include "test_support.hpp"

using namespace cakeflow;

namespace {

constexpr double kRadius = 125e-6;
constexpr double kDensity = 2500.0;
constexpr double kYoungs = 1e6;
constexpr double kPoisson = 0.3;
constexpr double kG = 9.81;
constexpr double kDt = 1e-6;  // contact period at equilibrium ~6e-4 s: ~600 steps per period
constexpr double kH = 10e-3;  // domain height; the ceiling is the top wall at z = kH
constexpr double kTEnd = 20e-3;

double mass() { return cftest::sphere_mass(kRadius, kDensity); }

// W_a such that 3/2 pi R* W_a = ratio * m g for a sphere-wall contact (R* = R).
double work_of_adhesion_for(double ratio)
{
  return ratio * mass() * kG / (1.5 * cftest::kPi * kRadius);
}

using Adhesion = cftest::SingleThreadTest;

struct Hanging {
  double gap;  // surface gap to the ceiling (< 0: in contact)
  double vz;
  double max_gap;  // largest gap over the run
  std::vector<double> t, gaps, vzs;
};

Hanging hang_from_ceiling(double w_adh)
{
  DemSystem dem;
  cftest::set_box(dem, 2e-3, 2e-3, kH, 1, 1, 0);
  cftest::add_wall(dem, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1);  // floor, far below
  cftest::add_wall(dem, 0.0, 0.0, kH, 0.0, 0.0, -1.0, 1);  // ceiling
  cftest::single_material_table(dem, kYoungs, kPoisson,
                                cftest::interaction(0.5, 0.3, 0.002, w_adh));
  dem.dt = kDt;
  dem.gravity[0] = dem.gravity[1] = 0.0;
  dem.gravity[2] = -kG;
  const double d0 = 1e-4 * kRadius;
  dem.particles.add(0, 0, 1e-3, 1e-3, kH - kRadius + d0, kRadius, kDensity);
  dem.finalize();
  Hanging h{};
  h.max_gap = -1.0;
  const long n = static_cast<long>(std::lround(kTEnd / kDt));
  for (long k = 0; k < n; ++k) {
    dem.step();
    dem.sync_host();  // the host copies (an offload run keeps the state on the device)
    const double gap = kH - dem.particles.z[0] - kRadius;
    h.max_gap = std::max(h.max_gap, gap);
    h.t.push_back(dem.time());
    h.gaps.push_back(gap);
    h.vzs.push_back(dem.particles.vz[0]);
  }
  h.gap = h.gaps.back();
  h.vz = h.vzs.back();
  return h;
}

}  // namespace

// (e) F_JKR = 1.2 m g: the sphere stays on the ceiling, at rest, at the overlap where
// F_el = F_JKR - m g.
TEST_F(Adhesion, SphereStaysOnCeilingWhenPullOffExceedsWeight)
{
  const double w_adh = work_of_adhesion_for(1.2);
  const Hanging h = hang_from_ceiling(w_adh);
  const double es = cftest::e_star_same(kYoungs, kPoisson);
  const double d_eq =
      std::pow(0.2 * mass() * kG / (4.0 / 3.0 * es * std::sqrt(kRadius)), 2.0 / 3.0);
  std::printf(
      "W_a = %.4e J/m^2 (F_JKR = 1.2 m g): after %.0f ms gap %.4e m (equilibrium %.4e m), "
      "v_z %.3e m/s, largest gap %.3e m\n",
      w_adh, kTEnd * 1e3, h.gap, -d_eq, h.vz, h.max_gap);
  RecordProperty("attached_overlap_over_equilibrium", std::to_string(-h.gap / d_eq));
  // Still in contact, and it never left the ceiling.
  EXPECT_LE(h.gap, 0.0);
  EXPECT_LE(h.max_gap, 0.0);
  // At rest: the contact oscillation (period ~6e-4 s, e_n = 0.5) has decayed over 33 periods by
  // many orders of magnitude; 1e-6 m/s is 5e-6 of the free-fall speed g t it would otherwise have.
  EXPECT_LT(std::fabs(h.vz), 1e-6);
  // Sitting at the adhesive equilibrium (Hertz static overlap, fully damped): 1e-3 relative.
  EXPECT_NEAR(-h.gap / d_eq, 1.0, 1e-3);
}

// (e) F_JKR = 0.8 m g: it detaches and falls freely, v_z = -g t.
TEST_F(Adhesion, SphereFallsFromCeilingWhenWeightExceedsPullOff)
{
  const double w_adh = work_of_adhesion_for(0.8);
  const Hanging h = hang_from_ceiling(w_adh);
  // Time of detachment and the gap's growth afterwards.
  double t_detach = -1.0;
  for (std::size_t k = 0; k < h.t.size(); ++k)
    if (h.gaps[k] > 0.0) {
      t_detach = h.t[k];
      break;
    }
  std::printf(
      "W_a = %.4e J/m^2 (F_JKR = 0.8 m g): detached at %.3e s; after %.0f ms gap %.4e m, "
      "v_z %.5e m/s (-g t = %.5e)\n",
      w_adh, t_detach, kTEnd * 1e3, h.gap, h.vz, -kG * kTEnd);
  RecordProperty("fall_velocity_over_gt", std::to_string(h.vz / (-kG * kTEnd)));
  ASSERT_GT(t_detach, 0.0) << "the sphere never left the ceiling";
  // It leaves at once: the net force is >= 0.2 m g away from the wall from the first step.
  EXPECT_LT(t_detach, 1e-3);
  EXPECT_GT(h.gap, 0.0);
  // The gap keeps growing once detached.
  for (std::size_t k = 1; k < h.t.size(); ++k) {
    if (h.t[k] > t_detach + 1e-4) {
      ASSERT_GT(h.gaps[k], h.gaps[k - 1]) << "at t = " << h.t[k];
    }
  }
  // Once detached, only gravity acts: the fitted dv_z/dt is -g (velocity Verlet is exact for a
  // constant force; 1e-9 relative leaves room for the round-off of the fit).
  std::vector<double> ts, vs;
  for (std::size_t k = 0; k < h.t.size(); ++k)
    if (h.t[k] > t_detach + 1e-4) {
      ts.push_back(h.t[k]);
      vs.push_back(h.vzs[k]);
    }
  const cftest::LineFit f = cftest::fit_line(ts, vs);
  std::printf("free fall after detachment: dv_z/dt = %.9f m/s^2 (-g = %.9f)\n", f.slope, -kG);
  EXPECT_NEAR(f.slope / -kG, 1.0, 1e-9);
  // v_z = -g t up to what the contact took during its t_detach: while attached the net force
  // still points away from the ceiling (>= 0.2 m g), so the deficit is below g t_detach (0.5 %).
  EXPECT_NEAR(h.vz, -kG * kTEnd, kG * t_detach);
  EXPECT_NEAR(h.gap, 0.5 * kG * kTEnd * kTEnd, kG * t_detach * kTEnd);
}

// (e) Two adhesive spheres touching at rest without gravity stay together, at the overlap where
// F_el = F_JKR; without adhesion the same start pushes them apart (control).
TEST_F(Adhesion, AdhesivePairAtRestStaysTogether)
{
  const double w_adh = work_of_adhesion_for(1.2);
  const double r_eff = 0.5 * kRadius;  // Eq. 2.41
  const double es = cftest::e_star_same(kYoungs, kPoisson);
  const double f_jkr = 1.5 * cftest::kPi * r_eff * w_adh;
  const double d_eq = std::pow(f_jkr / (4.0 / 3.0 * es * std::sqrt(r_eff)), 2.0 / 3.0);
  for (const double w : {w_adh, 0.0}) {
    DemSystem dem;
    cftest::set_box(dem, 2e-3, 2e-3, 2e-3, 1, 1, 1);
    cftest::single_material_table(dem, kYoungs, kPoisson, cftest::interaction(0.5, 0.3, 0.002, w));
    dem.dt = kDt;
    dem.gravity[0] = dem.gravity[1] = dem.gravity[2] = 0.0;
    const double d0 = 1e-4 * r_eff;
    const double half = 0.5 * (2.0 * kRadius - d0);
    dem.particles.add(0, 0, 1e-3 - half, 1e-3, 1e-3, kRadius, kDensity);
    dem.particles.add(1, 0, 1e-3 + half, 1e-3, 1e-3, kRadius, kDensity);
    dem.finalize();
    double max_gap = -1.0, gap = 0.0, vrel = 0.0;
    for (long k = 0; k < static_cast<long>(std::lround(kTEnd / kDt)); ++k) {
      dem.step();
      dem.sync_host();  // the host copies (an offload run keeps the state on the device)
      const ParticleSoA& p = dem.particles;
      const Index a = cftest::find_id(p, 0), b = cftest::find_id(p, 1);
      const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], dz = p.z[b] - p.z[a];
      gap = std::sqrt(dx * dx + dy * dy + dz * dz) - 2.0 * kRadius;
      vrel = std::sqrt(std::pow(p.vx[b] - p.vx[a], 2) + std::pow(p.vy[b] - p.vy[a], 2) +
                       std::pow(p.vz[b] - p.vz[a], 2));
      max_gap = std::max(max_gap, gap);
    }
    std::printf(
        "pair W_a = %.4e J/m^2: after %.0f ms gap %.4e m (adhesive equilibrium %.4e m), "
        "|v_rel| %.3e m/s, largest gap %.3e m\n",
        w, kTEnd * 1e3, gap, -d_eq, vrel, max_gap);
    if (w > 0.0) {
      RecordProperty("pair_overlap_over_equilibrium", std::to_string(-gap / d_eq));
      // Together throughout, at rest (same decay argument as on the ceiling: 1e-6 m/s).
      EXPECT_LE(max_gap, 0.0);
      EXPECT_LT(vrel, 1e-6);
      // At the overlap where the Hertz force balances F_JKR: 1e-3 relative.
      EXPECT_NEAR(-gap / d_eq, 1.0, 1e-3);
    } else {
      // Control: without adhesion the start overlap's elastic force separates them.
      EXPECT_GT(gap, 0.0);
    }
  }
}

// ---- the adhesive load (Eqs. 2.45, 2.53-2.56) ------------------------------------------------

namespace {

InteractionSpec adhesive(double mu_s, double mu_r, double w_adh, AdhesiveLoad form)
{
  InteractionSpec s = cftest::interaction(0.5, mu_s, mu_r, w_adh);
  s.adhesive_load = form;
  return s;
}

struct LoadProbe {
  double ft;  // |f_t| on the Coulomb limit
  double mr;  // |M_r|, the rolling torque on a
};

// One evaluation of the point law for a sphere pair (R* = R/2) at overlap `delta`, sliding (a
// tangential displacement far beyond the Coulomb limit) and rolling (w_r along y, normal along z),
// with normal relative velocity vn (the dashpot, which the load leaves out).
LoadProbe probe(const PairLaw& law, double delta, double vn)
{
  double sx = kRadius, sy = 0.0, sz = 0.0;  // a displacement of R: the spring is far past the limit
  const double r_eff = 0.5 * kRadius;
  const double m_eff = 0.5 * mass();
  const PairForce f = hertz_mindlin(law, 0.0, 0.0, 1.0, delta, r_eff, m_eff, kRadius, kRadius, 0.0,
                                    0.0, vn, 0.0, 10.0, 0.0, kDt, sx, sy, sz);
  // a's torque about y less its tangential part -R n x f_t = (0, -R f_x, 0): the rolling torque.
  return {std::sqrt(f.fx * f.fx + f.fy * f.fy), std::fabs(f.tay + kRadius * f.fx)};
}

}  // namespace

// The point law itself: on the Coulomb limit |f_t| = mu_s |f_el -/+ F_JKR| and the rolling torque
// |M_r| = mu_r R* |f_el -/+ F_JKR| (net / Thornton-Yin), for a compressive (f_el = 3 F_JKR) and a
// tensile (f_el = F_JKR / 2: the net force pulls, the seed's modulus of Eqs. 2.45, 2.56 makes it a
// load) contact, with and without a normal dashpot velocity. Analytic reference; 1e-12 relative
// is the round-off of the few products and the square root between them.
TEST_F(Adhesion, LoadIsNetOrThorntonYinOnCoulombLimitAndRollingTorque)
{
  const double w_adh = 0.01, mu_s = 0.3, mu_r = 0.05;
  const double r_eff = 0.5 * kRadius;
  const double es = cftest::e_star_same(kYoungs, kPoisson);
  const double f_jkr = 1.5 * cftest::kPi * r_eff * w_adh;  // Eq. 2.54
  for (const AdhesiveLoad form : {AdhesiveLoad::Net, AdhesiveLoad::ThorntonYin}) {
    const PairLaw law =
        mix_pair(kYoungs, kPoisson, kYoungs, kPoisson, adhesive(mu_s, mu_r, w_adh, form));
    for (const double ratio : {3.0, 0.5}) {
      const double f_el = ratio * f_jkr;
      const double delta = std::pow(f_el / (4.0 / 3.0 * es * std::sqrt(r_eff)), 2.0 / 3.0);  // 2.39
      const double load =
          form == AdhesiveLoad::Net ? std::fabs(f_el - f_jkr) : f_el + f_jkr;  // 2.45, 2.53
      for (const double vn : {0.0, -0.01}) {
        const LoadProbe p = probe(law, delta, vn);
        std::printf(
            "%s f_el/F_JKR %.1f v_n %.2f: |f_t| / (mu_s load) = %.15f, |M_r| / "
            "(mu_r R* load) = %.15f\n",
            name_of(form), ratio, vn, p.ft / (mu_s * load), p.mr / (mu_r * r_eff * load));
        EXPECT_NEAR(p.ft / (mu_s * load), 1.0, 1e-12) << name_of(form) << " " << ratio;
        EXPECT_NEAR(p.mr / (mu_r * r_eff * load), 1.0, 1e-12) << name_of(form) << " " << ratio;
      }
    }
  }
  // Without adhesion both forms are the dry law of Eq. 2.45 (load f_el), bit for bit.
  const PairLaw net =
      mix_pair(kYoungs, kPoisson, kYoungs, kPoisson, adhesive(mu_s, mu_r, 0.0, AdhesiveLoad::Net));
  const PairLaw ty = mix_pair(kYoungs, kPoisson, kYoungs, kPoisson,
                              adhesive(mu_s, mu_r, 0.0, AdhesiveLoad::ThorntonYin));
  const LoadProbe a = probe(net, 1e-4 * kRadius, -0.01), b = probe(ty, 1e-4 * kRadius, -0.01);
  EXPECT_EQ(a.ft, b.ft);
  EXPECT_EQ(a.mr, b.mr);
}

namespace {

// A sphere (R = 125 um, glass stiffness E = 1e8 Pa) on the bottom wall with gravity tilted by th,
// F_JKR = 1/2 m g, started at its adhesive static overlap f_el = m g cos th + F_JKR (Eqs. 2.39,
// 2.54); returns the least-squares dv_x/dt over [t0, t_end].
double incline_acceleration(double th, double mu_s, double mu_r, AdhesiveLoad form, double vx0,
                            double t0, double t_end, double* slip_max = nullptr)
{
  const double youngs = 1e8, dt = 5e-7;  // dt ~ 1/100 of the tangential contact period
  const double m = mass();
  const double w_adh = work_of_adhesion_for(0.5);
  DemSystem dem;
  cftest::set_box(dem, 2e-3, 2e-3, 2e-3, 1, 1, 0);
  cftest::add_wall(dem, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1);
  // e_n = 0.1: the normal oscillation of the start decays within a few contact periods.
  InteractionSpec spec = adhesive(mu_s, mu_r, w_adh, form);
  spec.restitution = 0.1;
  cftest::single_material_table(dem, youngs, kPoisson, spec);
  dem.dt = dt;
  dem.gravity[0] = kG * std::sin(th);
  dem.gravity[1] = 0.0;
  dem.gravity[2] = -kG * std::cos(th);
  const double es = cftest::e_star_same(youngs, kPoisson);
  const double f_el = m * kG * std::cos(th) + 0.5 * m * kG;
  const double d0 = std::pow(f_el / (4.0 / 3.0 * es * std::sqrt(kRadius)), 2.0 / 3.0);
  dem.particles.add(0, 0, 1e-3, 1e-3, kRadius - d0, kRadius, kDensity);
  dem.particles.vx[0] = vx0;
  dem.particles.wy[0] = vx0 / kRadius;
  dem.finalize();
  std::vector<double> ts, vs;
  double smax = 0.0;
  const long n = static_cast<long>(std::lround(t_end / dt));
  for (long k = 0; k < n; ++k) {
    dem.step();
    dem.sync_host();  // the host copies (an offload run keeps the state on the device)
    const ParticleSoA& p = dem.particles;
    if (dem.time() < t0) continue;
    ts.push_back(dem.time());
    vs.push_back(p.vx[0]);
    smax = std::max(smax, std::fabs(p.vx[0] - kRadius * p.wy[0]) / std::fabs(p.vx[0]));
  }
  if (slip_max) *slip_max = smax;
  return cftest::fit_line(ts, vs).slope;
}

}  // namespace

// Sliding down an incline (tan th = 1, mu_s = 0.1, F_JKR = m g / 2): the sphere slips (the limit
// is below 2/7 m g sin th for both forms), a = g sin th - mu_s load / m with the static normal
// balance f_el = m g cos th + F_JKR, i.e. load = m g cos th for "net" (adhesion leaves the sliding
// limit of the dry sphere) and m g cos th + 2 F_JKR for "thornton_yin". Analytic reference (the
// Coulomb limit is met exactly in sliding and the start sits at the normal equilibrium, so only the
// decaying normal oscillation and the fit's round-off are left; 1e-6 measured): 1e-4 relative; the
// two forms differ by 16 %.
TEST_F(Adhesion, SlidingDownInclineFollowsTheAdhesiveLoad)
{
  const double th = std::atan(1.0), mu_s = 0.1;
  for (const AdhesiveLoad form : {AdhesiveLoad::Net, AdhesiveLoad::ThorntonYin}) {
    const double load_over_m =
        kG * std::cos(th) + (form == AdhesiveLoad::Net ? 0.0 : 2.0 * 0.5 * kG);
    const double a_pred = kG * std::sin(th) - mu_s * load_over_m;
    const double a = incline_acceleration(th, mu_s, 0.0, form, 0.0, 2e-3, 10e-3);
    std::printf("%s: sliding a = %.6f m/s^2, predicted %.6f, ratio %.8f\n", name_of(form), a,
                a_pred, a / a_pred);
    RecordProperty(std::string("sliding_ratio_") + name_of(form), std::to_string(a / a_pred));
    EXPECT_NEAR(a / a_pred, 1.0, 1e-4) << name_of(form);
  }
}

// Rolling on a horizontal wall (v = 0.05 m/s, w = v / R, mu_r = 0.05, F_JKR = m g / 2): the
// constant rolling torque mu_r R load (Eq. 2.56, R* = R) decelerates it at a = -5/7 mu_r load / m,
// load = m g ("net") or m g + 2 F_JKR = 2 m g ("thornton_yin"). Analytic reference; 1e-3 (1e-6
// measured; the dry sphere of tests/test_incline.cpp, started off its Mindlin equilibrium, is held
// to 1 %): the forms differ by a factor 2.
TEST_F(Adhesion, RollingResistanceFollowsTheAdhesiveLoad)
{
  const double mu_r = 0.05, v0 = 0.05;
  for (const AdhesiveLoad form : {AdhesiveLoad::Net, AdhesiveLoad::ThorntonYin}) {
    const double load_over_m = form == AdhesiveLoad::Net ? kG : 2.0 * kG;
    const double a_pred = -5.0 / 7.0 * mu_r * load_over_m;  // stops after v0/|a| >= 0.07 s
    double slip = 0.0;
    const double a = incline_acceleration(0.0, 0.3, mu_r, form, v0, 2e-3, 50e-3, &slip);
    std::printf("%s: rolling a = %.6f m/s^2, predicted %.6f, ratio %.8f; max |v - R w|/v %.2e\n",
                name_of(form), a, a_pred, a / a_pred, slip);
    RecordProperty(std::string("rolling_ratio_") + name_of(form), std::to_string(a / a_pred));
    EXPECT_NEAR(a / a_pred, 1.0, 1e-3) << name_of(form);
    EXPECT_LT(slip, 1e-3) << name_of(form);  // it rolls, as the dry sphere does
  }
}
