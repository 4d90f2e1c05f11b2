// Case loading: every key is checked; bad input names the file, the key and the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "case.hpp"
#include "materials.hpp"
#include "preflight.hpp"

using namespace cakeflow;

namespace {

std::string write_case(const std::string& name, const std::string& text)
{
  const std::string dir = std::string(CAKEFLOW_TEST_OUT) + "/cases";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  // Written aside and renamed: ctest runs these tests in parallel processes that write the same
  // file, and a reader must never see it half-written.
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  std::ofstream(tmp) << text;
  std::filesystem::rename(tmp, path);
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
  const Case c =
      load_case(p, {"interaction.sliding_friction=0.3", "species.particle.count=20",
                    "domain.size=[1e-3,1e-3,2e-3]", "fluid.enabled=true", "drag.model=di_felice"});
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

// drag.polydisperse: Beetstra's Model A factor (the erratum's reading) by default, the seed's Eq.
// 2.11 on request; refused with another drag law and for an unknown form (naming file and key).
TEST(Case, BeetstraPolydisperseFactorIsParsed)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  EXPECT_EQ(load_case(p, {"fluid.enabled=true"}).drag.polydisperse, PolyFactor::ModelA);
  EXPECT_EQ(load_case(p, {"fluid.enabled=true", "drag.polydisperse=seed"}).drag.polydisperse,
            PolyFactor::Seed);
  expect_error(p, {"fluid.enabled=true", "drag.polydisperse=seed", "drag.model=gidaspow"},
               {p, "drag.polydisperse", "only used by drag.model = \"beetstra\""});
  expect_error(p, {"fluid.enabled=true", "drag.polydisperse=erratum"},
               {p, "drag.polydisperse", "'erratum' is not one of: model_a, seed"});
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

// Issue 24.2: TOML's nan and inf never pass, in a scalar or in any component of a vector key.
TEST(Case, NonFiniteNumbersAreRefused)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  expect_error(p, {"domain.gravity=[0,0,nan]"}, {"--set domain.gravity", "component 2", "nan"});
  expect_error(p, {"domain.size=[inf,3e-3,6e-3]"}, {"--set domain.size", "component 0", "inf"});
  expect_error(p, {"domain.size=[3e-3,-inf,6e-3]"}, {"domain.size", "component 1"});
  expect_error(p, {"insertion.region_min=[0,nan,0]"}, {"insertion.region_min", "component 1"});
  expect_error(p, {"insertion.region_max=[1e-3,1e-3,inf]"},
               {"insertion.region_max", "component 2"});
  expect_error(p, {"experiment.min_time=nan"}, {"experiment.min_time", "must be a finite number"});
  expect_error(p, {"particles.total_mass=inf"}, {"particles.total_mass", "finite"});
  expect_error(p, {"species.particle.count=inf"},
               {"species.particle.count", "finite whole number"});
  EXPECT_NO_THROW(load_case(p, {"domain.gravity=[0,0,-1e3]"}));
}

// Issue 24.3: a periodic extent below 2 (d_max + skin) is refused with the minimum. 250 um spheres,
// skin 0.25 d: 625 um; with lubrication the skin grows by half the range (0.5 d): 875 um -> 1.0 mm.
TEST(Case, PeriodicExtentBelowTwoInteractionRangesIsRefused)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  expect_error(
      p, {"domain.size=[2e-4,1.5e-3,6e-3]"},
      {"--set domain.size", "periodic x extent 0.0002 m", "2 (d_max + skin) = 0.000625 m"});
  expect_error(p, {"domain.size=[1.5e-3,6.2e-4,6e-3]"}, {"periodic y extent", "0.000625 m"});
  EXPECT_NO_THROW(load_case(p, {"domain.size=[6.25e-4,6.25e-4,6e-3]"}));  // exactly the minimum
  // Not periodic: side walls, no images (count 1 so that it fits).
  EXPECT_NO_THROW(
      load_case(p, {"domain.size=[3e-4,3e-4,6e-3]", "domain.periodic=[false,false,false]",
                    "species.particle.count=1"}));
  expect_error(p, {"particles.skin=2", "domain.size=[1e-3,1e-3,6e-3]"},
               {"periodic x extent", "0.0015 m", "skin = 0.0005 m"});
  expect_error(p,
               {"fluid.enabled=true", "lubrication.enabled=true", "domain.size=[8e-4,1.5e-3,6e-3]",
                "domain.cell_size=1e-4"},
               {"periodic x extent", "0.000875 m"});
}

// Issue 24.5: a key of another experiment kind, or of a liquid in a dry run, is refused with the
// kinds that use it; never ignored, never "unknown".
TEST(Case, KeysOfAnotherKindAreRefusedWithTheKindsThatUseThem)
{
  const std::string p = write_case("minimal.toml", kMinimal);
  expect_error(p, {"bed.void_fraction=0.4"},
               {"--set bed.void_fraction", "used by experiment kind fixed_bed, not by packing"});
  expect_error(p, {"experiment.min_flow_time=0.1"},
               {"experiment.min_flow_time", "kind consolidation, not by packing"});
  expect_error(p, {"experiment.target=wall"},
               {"experiment.target", "kind collision, not by packing"});
  expect_error(p, {"experiment.steady_tolerance=1e-3"},
               {"experiment.steady_tolerance", "kinds fixed_bed, consolidation, not by packing"});
  for (const char* key : {"fluid.viscosity=2e-3", "drag.model=ergun", "time.fluid_dt=1e-4",
                          "lubrication.cutoff=0.01", "domain.cell_size=7.5e-4"})
    expect_error(p, {key}, {"used only in a liquid", "not by a dry packing"});
  // In a liquid the same keys are used.
  EXPECT_NO_THROW(load_case(p, {"fluid.enabled=true", "fluid.viscosity=2e-3", "drag.model=ergun",
                                "lubrication.cutoff=0.01", "domain.cell_size=5e-4"}));
  EXPECT_NO_THROW(load_case(p, {"lubrication.enabled=false"}));  // saying "off" is harmless
  // The fixed_bed and settling cases refuse the packing's insertion region and the consolidation key.
  const std::string fb = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/fixed_bed.toml";
  expect_error(fb, {"experiment.min_flow_time=0.1"}, {"kind consolidation, not by fixed_bed"});
  const std::string st = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/settling.toml";
  expect_error(st, {"insertion.region_min=[0,0,0]"},
               {"kinds packing, fixed_bed, consolidation, suspension, not by settling"});
  expect_error(st, {"experiment.settle_velocity=1e-3"}, {"not by settling"});
  // A key written in the file (not --set) is named without --set.
  const std::string f =
      write_case("packing_with_bed.toml", std::string(kMinimal) + "[bed]\nheight = 1e-3\n");
  expect_error(f, {}, {"packing_with_bed.toml: bed.height: is used by experiment kind fixed_bed"});
}

// Issue 24.5: every key that docs/cases.md documents is known to the parser: set in each shipped
// case kind, it is read, or refused for that kind, but never an "unknown key".
TEST(Case, EveryDocumentedKeyIsKnown)
{
  std::ifstream in(std::string(CAKEFLOW_SOURCE_DIR) + "/docs/cases.md");
  ASSERT_TRUE(in.good());
  std::vector<std::string> keys;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("## Outputs", 0) == 0) break;  // the key tables come before the outputs
    if (line.rfind("| `", 0) != 0) continue;
    const std::string first = line.substr(2, line.find(" |", 2) - 2);  // the key column
    std::string block;
    for (std::size_t a = first.find('`'); a != std::string::npos; a = first.find('`', a + 1)) {
      const std::size_t b = first.find('`', a + 1);
      std::string k = first.substr(a + 1, b - a - 1);
      a = b;
      if (k[0] == '.') k = block + k;  // `lubrication.enabled`, `.cutoff`: the same block
      block = k.substr(0, k.rfind('.'));
      if (k.find('*') != std::string::npos) continue;  // interaction.A-B.*: checked elsewhere
      const auto name = k.find(".NAME.");
      if (name != std::string::npos) k.replace(name, 6, ".particle.");
      keys.push_back(k);
    }
  }
  ASSERT_GT(keys.size(), 60u);  // the table has about 70 keys
  const char* shipped[] = {"collision",      "collision_liquid", "packing",
                           "packing_liquid", "settling",         "fixed_bed",
                           "fixed_bed_dem",  "consolidation",    "suspension"};
  for (const auto& k : keys) {
    int read = 0;
    for (const char* name : shipped) {
      const std::string file = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/" + name + ".toml";
      try {
        // A value of the wrong type for most keys: a type or range error also proves the key read.
        load_case(file, {k + "=1"});
        ++read;
      } catch (const CaseError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.find("unknown key"), std::string::npos) << k << " in " << name << ": " << msg;
        if (msg.find("is used by experiment kind") == std::string::npos &&
            msg.find("used only in a liquid") == std::string::npos)
          ++read;
      }
    }
    EXPECT_GT(read, 0) << k << " is used by no shipped case kind";
  }
}

// Issue 24.10: the memory estimate names the key that drives it; against a fixed 1 GB here, so the
// test does not depend on the machine. fixed_bed.toml (3 x 3 x 12 mm, no particles): h = 50 um
// gives 60 x 60 x 240 cells, 0.55 GB at 640 B a cell; h = 25 um 6.9e6 cells, 4.4 GB.
TEST(Case, MemoryEstimateRefusesNamingTheKey)
{
  const std::string fb = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/fixed_bed.toml";
  const Case fine = load_case(fb, {"domain.cell_size=5e-5"});
  EXPECT_NEAR(estimate_memory(fine).fluid_cells, 864000.0, 0.5);
  EXPECT_NO_THROW(check_memory(fine, 1e9));
  try {
    check_memory(load_case(fb, {"domain.cell_size=2.5e-5"}), 1e9);
    FAIL() << "no error";
  } catch (const CaseError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("--set domain.cell_size: the run needs about 4.42 GB"), std::string::npos)
        << msg;
    EXPECT_NE(msg.find("fluid grid 120 x 120 x 480 cells"), std::string::npos) << msg;
  }
  // Particles: 1e6 x (3072 + 16 x 32) B = 3.6 GB, named by the species' count (or its mass).
  const std::string p = write_case("minimal.toml", kMinimal);
  try {
    check_memory(load_case(p, {"species.particle.count=1000000"}), 1e9);
    FAIL() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(
        std::string(e.what()).find("--set species.particle.count: the run needs about 3.58 GB"),
        std::string::npos)
        << e.what();
  }
  const std::string by_mass =
      write_case("by_mass.toml",
                 "[experiment]\nkind = \"packing\"\n[species.particle]\ndiameter = 250e-6\n"
                 "mass = 1e-3\n");
  EXPECT_EQ(estimate_memory(load_case(by_mass)).key, "species.particle.mass");
}

TEST(Case, MultisphereShapes)
{
  // The seed's short form: two equal sub-spheres; the species' diameter becomes the
  // volume-equivalent one, from the closed form (two spheres of 250 um, 150 um apart).
  const std::string p = write_case("clump.toml", R"(
[experiment]
kind = "packing"
[species.grain]
count = 10
shape = { sub_diameter = 250e-6, center_distance = 150e-6 }
[species.rod]
count = 5
shape = { spheres = [[0, 0, 0, 100e-6], [150e-6, 0, 0, 100e-6], [300e-6, 0, 0, 80e-6]] }
)");
  const Case c = load_case(p);
  ASSERT_EQ(c.species.size(), 2u);
  const int g = species_index(c, "grain");
  ASSERT_GE(g, 0);
  ASSERT_EQ(c.species[g].spheres.size(), 2u);
  const double r = 125e-6, h = 75e-6;  // cap height r - l/2 of each half of the lens
  const double lens = 2.0 * M_PI * (r - h) * (r - h) * (2 * r + h) / 3.0;
  const double v = 2.0 * 4.0 / 3.0 * M_PI * r * r * r - lens;
  // 1e-12 relative: both sides are closed forms.
  EXPECT_NEAR(c.species[g].diameter, std::cbrt(6.0 * v / M_PI), 1e-12 * 250e-6);
  EXPECT_EQ(c.species[species_index(c, "rod")].spheres.size(), 3u);

  // Bad shapes exit 2 naming the key.
  expect_error(p, {"species.grain.shape={spheres=[[0,0,0,1e-4],[1e-4,0,0,0]]}"},
               {"species.grain.shape.spheres", "sub-sphere 2", "radius must be positive"});
  expect_error(p, {"species.grain.shape={spheres=[[0,0,0,1e-4],[1e-4,0,0,-1e-5]]}"},
               {"species.grain.shape.spheres", "radius must be positive"});
  expect_error(p,
               {"species.grain.shape={spheres=[[0,0,0,1e-4],[1.5e-4,0,0,1e-4],[9e-4,0,0,1e-4]]}"},
               {"species.grain.shape.spheres", "sub-sphere 3", "disconnected"});
  expect_error(p, {"species.grain.shape={sub_diameter=250e-6,center_distance=300e-6}"},
               {"species.grain.shape.center_distance", "would not touch"});
  expect_error(p, {"species.grain.shape={sub_diameter=0,center_distance=1e-4}"},
               {"species.grain.shape.sub_diameter", "positive"});
  expect_error(p, {"species.grain.diameter=250e-6"}, {"species.grain.diameter", "computed"});
  expect_error(p, {"species.grain.shape={spheres=[[0,0,0]]}"},
               {"species.grain.shape.spheres", "[x, y, z, r]"});
  expect_error(p, {"species.grain.shape={sub_diameter=250e-6,center_distance=1e-4,spin=1}"},
               {"species.grain.shape.spin", "unknown key"});
  // In a liquid: a sphere drag law or a sphere drag option is named; lu_wei_wei loads, except in
  // a fixed bed (its cells take the sphere laws).
  const std::string q = write_case("clump_liquid.toml", R"(
[experiment]
kind = "settling"
[fluid]
enabled = true
[species.grain]
count = 1
shape = { sub_diameter = 250e-6, center_distance = 150e-6 }
)");
  expect_error(q, {"drag.model=\"beetstra\""}, {"drag.model", "sphere drag", "Lu-Wei-Wei"});
  expect_error(q, {}, {"drag.model", "beetstra", "lu_wei_wei"});  // the default is Beetstra
  const std::string lww = "drag.model=\"lu_wei_wei\"";
  expect_error(q, {lww, "drag.column_diameter=0.01"}, {"drag.column_diameter", "Lu-Wei-Wei"});
  expect_error(q, {lww, "drag.self_induced=true"}, {"drag.self_induced", "Lu-Wei-Wei"});
  const Case ok = load_case(q, {lww});
  EXPECT_EQ(ok.drag.model, DragLaw::LuWeiWei);
  EXPECT_EQ(ok.experiment.tilt, 45.0);
  EXPECT_EQ(load_case(q, {lww, "experiment.tilt=10"}).experiment.tilt, 10.0);
  expect_error(q, {lww, "experiment.tilt=91"}, {"experiment.tilt"});
}
