// Case loading: every key is checked; bad input names the file, the key and the problem.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "case.hpp"
#include "materials.hpp"

using namespace cakeflow;

namespace {

std::string write_case(const std::string& name, const std::string& text)
{
  const std::string dir = std::string(CAKEFLOW_TEST_OUT) + "/cases";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kMinimal = R"(
[experiment]
kind = "packing"
[species.particle]
diameter = 250e-6
count = 10
)";

// Loads and expects a CaseError whose message contains every fragment.
void expect_error(const std::string& path, const std::vector<std::string>& sets,
                  const std::vector<std::string>& fragments)
{
  try {
    load_case(path, sets);
    FAIL() << "no error for " << path;
  } catch (const CaseError& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments)
      EXPECT_NE(msg.find(f), std::string::npos) << msg << " lacks " << f;
  }
}

}  // namespace

TEST(Case, ShippedCasesLoad)
{
  for (const char* name : {"quickstart", "collision", "packing"}) {
    const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/" + name + ".toml");
    ASSERT_EQ(c.species.size(), 1u);
    EXPECT_EQ(c.species[0].name, "particle");
  }
}

TEST(Case, DefaultsAndOverridesApply)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  const Case c = load_case(p, {"interaction.sliding_friction=0.3", "species.particle.count=20",
                               "domain.size=[1e-3,1e-3,2e-3]", "drag.model=di_felice"});
  EXPECT_DOUBLE_EQ(c.interaction.sliding_friction, 0.3);
  EXPECT_EQ(c.species[0].count, 20);
  EXPECT_DOUBLE_EQ(c.domain.size[2], 2e-3);
  EXPECT_EQ(c.drag.model, DragLaw::DiFelice);  // a bare word is a string
  EXPECT_DOUBLE_EQ(c.interaction.restitution, 0.1);
}

// interaction.adhesive_load: the seed's net load by default, Thornton-Yin's on request, per pair
// too; carried into the law as the sign of the JKR term of the load (host/materials.cpp).
TEST(Case, AdhesiveLoadIsParsedIntoTheLaw)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  const Case net = load_case(p, {"interaction.work_of_adhesion=0.005"});
  EXPECT_EQ(net.interaction.adhesive_load, AdhesiveLoad::Net);
  const PairLaw ln = mix_pair(1e8, 0.3, 1e8, 0.3, net.interaction);
  EXPECT_EQ(ln.f_adh_load, -ln.f_adh);
  const Case ty = load_case(
      p, {"interaction.work_of_adhesion=0.005", "interaction.adhesive_load=thornton_yin"});
  EXPECT_EQ(ty.interaction.adhesive_load, AdhesiveLoad::ThorntonYin);
  const PairLaw lt = mix_pair(1e8, 0.3, 1e8, 0.3, ty.interaction);
  EXPECT_EQ(lt.f_adh_load, lt.f_adh);
  EXPECT_GT(lt.f_adh, 0.0);
  EXPECT_STREQ(name_of(AdhesiveLoad::ThorntonYin), "thornton_yin");
  const std::string q =
      write_case("adhesive_pair.toml", std::string(kMinimal) +
                                           "[interaction.particle-wall]\nadhesive_load = "
                                           "\"thornton_yin\"\n");
  const Case pc = load_case(q);
  EXPECT_EQ(pair_spec(pc, 0, 1).adhesive_load, AdhesiveLoad::ThorntonYin);
  EXPECT_EQ(pc.interaction.adhesive_load, AdhesiveLoad::Net);
  const std::string b = write_case("adhesive_bad.toml", std::string(kMinimal) +
                                                            "[interaction]\nadhesive_load = "
                                                            "\"thornton\"\n");
  expect_error(b, {},
               {b, "interaction.adhesive_load", "'thornton' is not one of: net, thornton_yin"});
}

TEST(Case, UnknownKeyIsAnErrorNamingFileAndKey)
{
  const std::string p =
      write_case("typo.toml", std::string(kMinimal) + "[interaction]\nsliding_fricton = 0.3\n");
  expect_error(p, {}, {p, "interaction.sliding_fricton", "unknown key"});
}

TEST(Case, UnknownOverrideIsAnError)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  expect_error(p, {"species.particle.cout=3"}, {"--set species.particle.cout", "unknown key"});
  expect_error(p, {"nonsense"}, {"--set nonsense", "key.path=value"});
}

TEST(Case, WrongTypeIsAnError)
{
  const std::string p = write_case("type.toml", std::string(kMinimal) + "[time]\ndt = \"small\"\n");
  expect_error(p, {}, {"time.dt", "expected a number, got a string"});
  expect_error(write_case("minimal.toml", kMinimal), {"domain.periodic=[1,1,0]"},
               {"domain.periodic", "true or false"});
}

TEST(Case, NonPositivePhysicalQuantitiesAreErrors)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  expect_error(p, {"species.particle.diameter=-1e-4"}, {"species.particle.diameter", "positive"});
  expect_error(p, {"species.particle.density=0"}, {"species.particle.density", "positive"});
  expect_error(p, {"time.dt=0"}, {"time.dt", "positive"});
  expect_error(p, {"interaction.restitution=0"}, {"interaction.restitution", "(0, 1]"});
  expect_error(p, {"interaction.sliding_friction=-0.1"}, {"interaction.sliding_friction", ">= 0"});
  expect_error(p, {"species.particle.poisson_ratio=0.5"}, {"species.particle.poisson_ratio"});
}

TEST(Case, MissingSpeciesIsAnError)
{
  const std::string p = write_case("nospecies.toml", "[experiment]\nkind = \"packing\"\n");
  expect_error(p, {}, {p, "species", "no species"});
  const std::string q = write_case(
      "nodiam.toml", "[experiment]\nkind = \"packing\"\n[species.particle]\ncount = 3\n");
  expect_error(q, {}, {"species.particle.diameter", "missing"});
  const std::string r = write_case(
      "pair.toml", std::string(kMinimal) + "[interaction.particle-sand]\nrestitution = 0.5\n");
  expect_error(r, {}, {"interaction.particle-sand", "unknown species"});
}

TEST(Case, UnreadableOrInvalidFileIsAnError)
{
  expect_error(std::string(CAKEFLOW_TEST_OUT) + "/does/not/exist.toml", {},
               {"exist.toml", "cannot read"});
  const std::string p = write_case("broken.toml", "[experiment\nkind = packing\n");
  expect_error(p, {}, {p, "not valid TOML"});
}

TEST(Case, TimeStepAboveStabilityLimitIsRefused)
{
  // Eq. 2.68: dt <= 0.4 min(t_Ray, t_Hertz); 250 um glass at E = 0.1 GPa: t_Ray = 3.4e-6 s.
  const std::string p = write_case("minimal.toml", kMinimal);
  const Case c = load_case(p, {"time.dt=1e-5"});
  const StepLimits s = step_limits(c, 0.5);
  EXPECT_NEAR(s.t_rayleigh, 3.4218e-6, 1e-3 * 3.4218e-6);  // Eq. 2.69 by hand, 4 digits
  EXPECT_GT(c.time.dt, s.allowed());
}
