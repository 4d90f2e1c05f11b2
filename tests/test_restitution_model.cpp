// interaction.restitution_model = "stokes" (issue 4 item 4; reference sec. 4.3.3.3): instead of the
// lubrication force, a constant equivalent restitution from Eq. 3.7, e = e_dry exp(-34.8 / St), with
// St of Eq. 3.1 at the impact speed (interaction.stokes_impact_velocity, else the Turton-Clark
// terminal velocity, Eq. 3.4). Checked here: the contact table carries Eq. 3.7 (written out in this
// file, not taken from the kernel), a sphere launched at the wall through the coupled liquid with
// lubrication off rebounds with that restitution, and the bad-input combinations exit with code 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "cakeflow/laws/settling.hpp"
#include "cli_support.hpp"
#include "materials.hpp"
#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

std::string case_file(const std::string& name)
{
  return std::string(CAKEFLOW_SOURCE_DIR) + "/cases/" + name + ".toml";
}

// 800 um ZrO2 (rho 6060, dry e_n 0.846 against the wall) in ethanol (rho 789, mu 1.1e-3), sec. 4.3.2,
// on a 4 x 4 x 14 column of h = 3 d cells, lubrication off, restitution_model = "stokes".
std::vector<std::string> stokes_sets()
{
  return {"lubrication.enabled=false", "interaction.restitution_model=stokes",
          "species.particle.diameter=800e-6", "domain.cell_size=2.4e-3",
          "domain.size=[9.6e-3,9.6e-3,33.6e-3]"};
}

constexpr double kRho = 6060.0, kD = 800e-6, kMu = 1.1e-3, kRhoF = 789.0, kEdry = 0.846;

// Eq. 3.1 written out: St = m V / (6 pi mu R^2) = rho_p d V / (9 mu).
double stokes_number(double v) { return kRho * kD * v / (9.0 * kMu); }
// Eq. 3.7 written out with the case's dry restitution.
double eq37(double st) { return kEdry * std::exp(-34.8 / st); }

std::string run(const std::vector<std::string>& sets, const std::string& name)
{
  const Case c = load_case(case_file("collision_liquid"), sets);
  RunOptions o;
  o.quiet = true;
  o.threads = 1;
  o.out_dir = std::string(CAKEFLOW_TEST_OUT) + "/" + name;
  return run_case(c, o);
}

double key(const std::string& json, const std::string& k)
{
  const double x = cftest::summary_number(json, k);
  EXPECT_FALSE(std::isnan(x)) << k << " missing";
  return x;
}

cftest::CliResult cli(const std::string& args)
{
  return cftest::run_cli(args, "restitution_model_stderr.txt");
}

}  // namespace

// The contact table: the pair with restitution_model = "stokes" gets Eq. 2.43's damping factor at
// the Eq. 3.7 restitution, the others keep e_dry. Exact up to round-off (1e-12): the same formula.
TEST(StokesRestitution, ContactTableCarriesEquation37ForThatPairOnly)
{
  std::vector<std::string> sets = {
      "lubrication.enabled=false", "interaction.particle-wall.restitution_model=stokes",
      "interaction.particle-wall.stokes_impact_velocity=0.3", "species.particle.diameter=800e-6"};
  const Case c = load_case(case_file("collision_liquid"), sets);
  const ContactTable t = build_contact_table(c);
  const double e_wall = eq37(stokes_number(0.3));  // St 146.9, e 0.6676
  auto beta = [](double e) {
    return std::log(e) / std::sqrt(std::log(e) * std::log(e) + M_PI * M_PI);
  };
  EXPECT_NEAR(t.at(0, 1).beta, beta(e_wall), 1e-12);
  EXPECT_NEAR(t.at(1, 0).beta, beta(e_wall), 1e-12);
  EXPECT_NEAR(t.at(0, 0).beta, beta(kEdry), 1e-12);  // particle-particle: constant e_dry
  const StokesRestitution s = stokes_equivalent(c, 0, 1);
  EXPECT_NEAR(s.stokes_number / stokes_number(0.3), 1.0, 1e-12);
  EXPECT_NEAR(s.restitution / e_wall, 1.0, 1e-12);
}

// Without stokes_impact_velocity the impact speed is the terminal velocity (Turton-Clark, Eq. 3.4);
// at St << 34.8 (250 um glass in the glycerin-water of sec. 4.3.3.4, St 3.0) Eq. 3.7 underflows
// towards 0 and the table stays finite (e held at DBL_MIN: beta -> -1, critical damping).
TEST(StokesRestitution, DefaultImpactSpeedIsTheTerminalVelocity)
{
  {
    const Case c = load_case(case_file("collision_liquid"), stokes_sets());
    const double vt = turton_clark_velocity(kD, kRho, kRhoF, kMu, 9.81);
    const StokesRestitution s = stokes_equivalent(c, 0, 1);
    EXPECT_NEAR(s.impact_velocity / vt, 1.0, 1e-12);
    EXPECT_NEAR(s.restitution / eq37(stokes_number(vt)), 1.0, 1e-12);
  }
  {
    const Case c = load_case(case_file("packing_liquid"),
                             {"interaction.restitution_model=stokes",
                              "species.particle.diameter=40e-6", "interaction.restitution=0.9"});
    const StokesRestitution s = stokes_equivalent(c, 0, 0);
    EXPECT_LT(s.stokes_number, 0.1);
    const ContactTable t = build_contact_table(c);
    EXPECT_TRUE(std::isfinite(t.at(0, 0).beta));
    EXPECT_NEAR(t.at(0, 0).beta, -1.0, 0.01);
  }
}

// The sphere launched at the wall at its terminal velocity, lubrication off, the coupled liquid on:
// the measured restitution (Eq. 4.2 as host/impact.hpp takes it: the speed on parting over the
// largest approach speed inside the gap-R region) equals the Eq. 3.7 value the contact used (0.663
// at St 142.6, V_t = 0.291 m/s). Tolerance 0.03: at the terminal velocity gravity, buoyancy and
// drag balance on the way in, and on the way out the drag of the liquid acts only over the contact
// (measured: -0.010, -0.012 at 0.3 m/s); 0.03 is the change gravity alone could make over the gap
// R at that speed, g' R / V^2 = 4 % of e. The dry value 0.846 lies 0.18 away, so a contact that
// ignored the model fails. The same at an explicit stokes_impact_velocity of 0.3 m/s (St 146.9,
// e 0.668).
TEST(StokesRestitution, CollisionInLiquidReboundsWithEquation37)
{
  const double vt = turton_clark_velocity(kD, kRho, kRhoF, kMu, 9.81);
  char b[96];
  std::snprintf(b, sizeof b, "experiment.impact_velocity=%.12g", vt);
  std::vector<std::string> sets = stokes_sets();
  sets.push_back(b);
  sets.push_back("experiment.release_height=0");
  const std::string s = run(sets, "stokes_restitution_terminal");
  const double e_used = key(s, "equivalent_restitution_wall");
  EXPECT_NEAR(e_used, eq37(stokes_number(vt)), 1e-12);
  EXPECT_NEAR(key(s, "restitution"), e_used, 0.03) << s;
  EXPECT_TRUE(s.find("\"touched_wall\": true") != std::string::npos);
  EXPECT_TRUE(s.find("\"lubrication\": false") != std::string::npos);

  sets = stokes_sets();
  for (const char* x : {"experiment.impact_velocity=0.3", "experiment.release_height=0",
                        "interaction.stokes_impact_velocity=0.3"})
    sets.push_back(x);
  const std::string s2 = run(sets, "stokes_restitution_explicit");
  EXPECT_NEAR(key(s2, "equivalent_stokes_number_wall"), stokes_number(0.3), 1e-9);
  EXPECT_NEAR(key(s2, "restitution"), eq37(stokes_number(0.3)), 0.03) << s2;
}

// Bad input: exit code 2 and one line naming the file, the key and the problem.
TEST(StokesRestitution, BadInputExitsWithTwo)
{
  const std::string liquid = case_file("collision_liquid"), dry = case_file("packing");
  const struct {
    std::string file, sets, fragment;
  } bad[] = {
      // a dry run: no liquid to define St in
      {dry, "--set interaction.restitution_model=stokes",
       "interaction.restitution_model: 'stokes' (Eq. 3.7) is the restitution of an impact in a liquid: it needs fluid.enabled = true"},
      // the two alternatives of sec. 4.3.3.3 together (collision_liquid.toml has lubrication on)
      {liquid, "--set interaction.restitution_model=stokes",
       "interaction.restitution_model: 'stokes' (Eq. 3.7) and lubrication.enabled = true are alternatives"},
      {liquid, "--set interaction.particle-wall.restitution_model=stokes",
       "interaction.particle-wall.restitution_model: 'stokes' (Eq. 3.7) and lubrication.enabled = true"},
      // the liquid case with its fluid off: its liquid keys are refused first (issue 24.5)
      {liquid,
       "--set lubrication.enabled=false --set interaction.restitution_model=stokes --set fluid.enabled=false",
       "domain.cell_size: is used only in a liquid"},
      {liquid, "--set interaction.stokes_impact_velocity=0.3",
       "interaction.stokes_impact_velocity: only used by restitution_model = \"stokes\""},
      {liquid,
       "--set lubrication.enabled=false --set interaction.restitution_model=stokes --set interaction.stokes_impact_velocity=-1",
       "interaction.stokes_impact_velocity: must be >= 0"},
      {liquid,
       "--set lubrication.enabled=false --set interaction.restitution_model=stokes --set species.particle.density=700",
       "interaction.stokes_impact_velocity: not given, and species 'particle' does not settle in the liquid"},
      {liquid, "--set lubrication.enabled=false --set interaction.restitution_model=lubricated",
       "interaction.restitution_model: 'lubricated' is not one of: constant, stokes"},
  };
  for (const auto& x : bad) {
    const auto r = cli("run " + x.file + " --quiet --out " + std::string(CAKEFLOW_TEST_OUT) +
                       "/stokes_bad " + x.sets);
    EXPECT_EQ(r.code, 2) << x.sets << ": " << r.err;
    EXPECT_NE(r.err.find(x.fragment), std::string::npos) << x.sets << ": " << r.err;
    EXPECT_NE(r.err.find(std::filesystem::path(x.file).filename().string()), std::string::npos)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}
