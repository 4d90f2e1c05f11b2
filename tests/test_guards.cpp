// tests/test_guards.cpp -- the run-time guards (host/guards.hpp): a blown-up, escaped or
// over-compressed state stops the run with exit code 3 and a message naming the particle (or
// fluid cell), the step and the time, and no output holds a non-finite number; an overlap beyond
// the Hertz range is warned once and recorded. Unit tests on hand-made states, then the real
// binary on the cases of issue 24 (shrunk so that each takes seconds).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "cli_support.hpp"
#include "fluid.hpp"
#include "guards.hpp"
#include "json.hpp"
#include "particles.hpp"

using namespace cakeflow;

namespace {

constexpr double kR = 1e-4;  // m, the spheres' radius

// A 1 x 1 x 2 mm box, periodic in x and y, with the bottom wall only (open top).
struct Scene {
  Box box;
  WallSet walls;
  ParticleSoA p{4};
  Scene()
  {
    for (int d = 0; d < 3; ++d) {
      box.hi[d] = box.len[d] = d < 2 ? 1e-3 : 2e-3;
      box.periodic[d] = d < 2;
    }
    walls.n = 1;
    walls.ox[0] = walls.oy[0] = walls.oz[0] = 0.0;
    walls.nx[0] = walls.ny[0] = 0.0;
    walls.nz[0] = 1.0;
    walls.material[0] = 1;
    p.add(10, 0, 5e-4, 5e-4, kR, kR, 2500.0);      // on the wall
    p.add(11, 0, 5e-4, 5e-4, 3 * kR, kR, 2500.0);  // on top of 10
    p.add(12, 0, 1e-4, 9e-4, 1.5e-3, kR, 2500.0);  // free
  }
  // What check_particles says ("" if nothing).
  std::string problem() const
  {
    try {
      check_particles(p, box, walls, 7, 0.25);
    } catch (const NumericalError& e) {
      return e.what();
    }
    return "";
  }
};

bool has(const std::string& s, const std::string& part)
{
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(Guards, NonFiniteParticleIsNamedWithStepAndTime)
{
  Scene s;
  EXPECT_EQ(s.problem(), "");
  using Field = std::vector<double> ParticleSoA::*;
  for (Field f :
       {&ParticleSoA::vz, &ParticleSoA::x, &ParticleSoA::wy, &ParticleSoA::fx, &ParticleSoA::tz}) {
    Scene t;
    (t.p.*f)[1] = f == &ParticleSoA::x ? std::numeric_limits<double>::infinity()
                                       : std::numeric_limits<double>::quiet_NaN();
    const std::string m = t.problem();
    EXPECT_TRUE(has(m, "run stopped at step 7, t = 0.25 s: particle 11 has a non-finite")) << m;
  }
}

TEST(Guards, ParticleOutsideTheBoxIsCaughtButAWallContactIsNot)
{
  {
    Scene s;  // pressed 0.9 r into the wall: an overlap, not an escape
    s.p.z[0] = 0.1 * kR;
    EXPECT_EQ(s.problem(), "");
  }
  {
    Scene s;  // the centre beyond the wall by more than its radius: through it
    s.p.z[0] = -1.01 * kR;
    EXPECT_TRUE(has(s.problem(),
                    "particle 10 at (0.0005, 0.0005, -0.000101) m has passed through "
                    "wall 0"))
        << s.problem();
  }
  {
    Scene s;  // above the open top: left the box
    s.p.z[2] = 2e-3 + 1e-9;
    EXPECT_TRUE(has(s.problem(), "particle 12 at") && has(s.problem(), "open upper z face"))
        << s.problem();
  }
  {
    Scene s;  // periodic x and y have no bound (positions wrap at the next rebuild)
    s.p.x[2] = -3e-4;
    s.p.y[2] = 1.2e-3;
    EXPECT_EQ(s.problem(), "");
  }
}

TEST(Guards, LargestOverlapOverPairsAndWalls)
{
  Scene s;
  // 10 and 11 overlap by 3 % of d; 10 sits 1 % of d into the wall.
  s.p.z[1] = s.p.z[0] + 2 * kR - 0.03 * 2 * kR;
  s.p.z[0] = kR - 0.01 * 2 * kR;
  s.p.z[1] -= 0.01 * 2 * kR;
  const Index offset[4] = {0, 1, 1, 1};  // the half list: 10 -> 11
  const Index j[1] = {1};
  const NeighborView nb{3, offset, j};
  Overlap o = largest_overlap(s.p, nb, s.box, s.walls);
  // Tolerance: the round-off of the positions' sums (1e-10 of d).
  EXPECT_NEAR(o.ratio, 0.03, 1e-10);
  EXPECT_EQ(o.a, 10);
  EXPECT_EQ(o.b, 11);
  // Without the pair the wall contact is the largest, its partner the wall's id.
  const Index none[4] = {0, 0, 0, 0};
  o = largest_overlap(s.p, NeighborView{3, none, j}, s.box, s.walls);
  EXPECT_NEAR(o.ratio, 0.01, 1e-10);
  EXPECT_EQ(o.b, wall_partner_id(0));
}

TEST(Guards, OverlapBeyondHertzWarnsOnceAndAWholeDiameterStops)
{
  GuardRecord rec;
  testing::internal::CaptureStderr();
  check_overlap({0.01, 1, 2}, rec, 1, 0.1);  // within the Hertz range: silent
  check_overlap({0.05, 1, 2}, rec, 2, 0.2);
  check_overlap({0.08, 3, wall_partner_id(0)}, rec, 3, 0.3);
  check_overlap({0.04, 1, 2}, rec, 4, 0.4);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_TRUE(rec.overlap_warning);
  EXPECT_EQ(rec.peak_overlap_ratio, 0.08);
  EXPECT_EQ(rec.peak_overlap_time, 0.3);
  EXPECT_TRUE(has(err, "warning: at step 2, t = 0.2 s: particle 1 and particle 2 overlap by 5 %"))
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "warned once:\n" << err;
  try {
    check_overlap({1.2, 5, 6}, rec, 9, 0.9);
    ADD_FAILURE() << "no stop at an overlap of 1.2 d";
  } catch (const NumericalError& e) {
    EXPECT_TRUE(has(e.what(), "step 9, t = 0.9 s: particle 5 and particle 6 overlap by 120 %"))
        << e.what();
  }
}

// The spin-damping limit (rate x time.dt < 2, the explicit step's stability for the decay that
// kernels::spin_damping_rate gives): the peak is recorded with its time and particle; from 2 on the
// run stops naming the particle, its rate and the stable time.dt; --force only records.
TEST(Guards, SpinDampingAtTheExplicitLimitStopsNamingTheParticle)
{
  Scene s;
  GuardRecord rec;
  const double dt = 5e-7;
  check_spin_damping({1.0e6, 2.2e6, 0.0}, s.p, dt, rec, false, 3, 0.03);  // 0.5 and 1.1: silent
  EXPECT_DOUBLE_EQ(rec.peak_spin_damping_dt, 2.2e6 * dt);
  EXPECT_EQ(rec.peak_spin_damping_time, 0.03);
  EXPECT_EQ(rec.peak_spin_damping_id, 11);
  check_spin_damping({1.0e6, 1.0e6, 0.0}, s.p, dt, rec, false, 4, 0.04);  // lower: peak kept
  EXPECT_EQ(rec.peak_spin_damping_time, 0.03);
  check_spin_damping({0.0, 0.0, 4.1e6}, s.p, dt, rec, true, 5, 0.05);  // forced: recorded only
  EXPECT_DOUBLE_EQ(rec.peak_spin_damping_dt, 4.1e6 * dt);
  EXPECT_EQ(rec.peak_spin_damping_id, 12);
  try {
    check_spin_damping({0.0, 4.2e6, 0.0}, s.p, dt, rec, false, 9, 0.09);  // 2.1: stops
    ADD_FAILURE() << "no stop at rate x dt = 2.1";
  } catch (const NumericalError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(has(m, "step 9, t = 0.09 s: particle 11: its contacts' tangential dashpots")) << m;
    EXPECT_TRUE(has(m, "4.2e+06 1/s, above the explicit limit 2 / time.dt = 4e+06 1/s")) << m;
    EXPECT_TRUE(has(m, "Reduce time.dt below 4.76e-07 s (or pass --force)")) << m;
  }
}

TEST(Guards, FluidCellWithANonFiniteOrRunawayValueIsNamed)
{
  FluidGrid g;
  g.nx = 3;
  g.ny = 2;
  g.nz = 2;
  for (double& h : g.h) h = 1e-3;
  auto problem = [&](auto edit) {
    FluidSolver f(g, FluidProps{}, CgOptions{});
    edit(f);
    try {
      check_fluid(f, 1e-3, 40, 0.5);
    } catch (const NumericalError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(problem([&](FluidSolver& f) { f.w[g.cell(1, 1, 1)] = 0.9; }), "");  // 0.9 cells/step
  const std::string p = problem([&](FluidSolver& f) { f.p[g.cell(2, 1, 0)] = NAN; });
  EXPECT_TRUE(has(p, "step 40, t = 0.5 s: fluid pressure at cell (i, j, k) = (2, 1, 0) is nan"))
      << p;
  const std::string w = problem([&](FluidSolver& f) { f.w[g.cell(1, 0, 2)] = -1.5; });
  EXPECT_TRUE(has(w,
                  "fluid velocity w (its lower z face) at cell (i, j, k) = (1, 0, 2) is -1.5 m/s: "
                  "it crosses 1.5 cells"))
      << w;
}

TEST(Guards, SummaryKeyThatIsNotFiniteIsFound)
{
  JsonObject in;
  in.set("a", 1.0).set("v", std::vector<double>{1.0, 2.0});
  JsonObject o;
  o.set("n", 3L).set("inner", in).set("s", "x");
  EXPECT_EQ(o.non_finite_key(), "");
  in.set("v", std::vector<double>{1.0, NAN});
  o.set("inner", in);
  EXPECT_EQ(o.non_finite_key(), "inner.v[1]");
  o.set("ke", INFINITY);
  EXPECT_EQ(o.non_finite_key(), "inner.v[1]");  // the first in order
}

// ---- the real binary ---------------------------------------------------------------------------

namespace {

std::string src(const std::string& rel) { return std::string(CAKEFLOW_SOURCE_DIR) + "/" + rel; }
std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }

std::string read(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The number of non-finite values in every float dataset of the HDF5 files in `dir` (result.h5,
// result.h5.part, checkpoint.h5, fluid.h5, ...), counted by h5py; -1 if the script failed.
int non_finite_in_h5(const std::string& dir, int& files)
{
  const std::string script = out("count_non_finite.py"), report = dir + ".nonfinite.txt";
  std::ofstream(script) << "import sys, glob, h5py, numpy as np\n"
                           "bad = 0; files = 0\n"
                           "for f in sorted(glob.glob(sys.argv[1] + '/*.h5*')):\n"
                           "    files += 1\n"
                           "    def visit(name, obj):\n"
                           "        global bad\n"
                           "        if isinstance(obj, h5py.Dataset) and obj.dtype.kind == 'f':\n"
                           "            bad += int(np.count_nonzero(~np.isfinite(obj[()])))\n"
                           "    with h5py.File(f, 'r') as h: h.visititems(visit)\n"
                           "print(bad, files)\n";
  if (std::system(("/usr/bin/python3 " + script + " " + dir + " > " + report).c_str()) != 0)
    return -1;
  int bad = -1;
  std::istringstream(read(report)) >> bad >> files;
  return bad;
}

}  // namespace

// Issue 24.1: the quick start at 3.6x its stable step (dt 5e-6 s > 0.4 t_Rayleigh = 1.37e-6 s)
// with --force goes non-finite at t = 0.01 s. The run stops with exit code 3, naming the particle,
// the step and the time; the folder keeps the earlier run's summary.json and result.h5 untouched,
// and no HDF5 file in it (the checkpoints written before the blow-up, the stopped run's partial
// result.h5.part) holds a non-finite number.
TEST(GuardsCli, BlownUpRunExitsThreeAndWritesNoNonFiniteNumber)
{
  const std::string dir = out("guards_blowup");
  std::filesystem::remove_all(dir);
  ASSERT_EQ(cftest::run_cli("run " + src("cases/collision.toml") + " --quiet --out " + dir,
                            "guards_blowup_before.txt")
                .code,
            0);
  const std::string summary_before = read(dir + "/summary.json"),
                    result_before = read(dir + "/result.h5");
  ASSERT_FALSE(summary_before.empty());
  const cftest::CliResult r =
      cftest::run_cli("run " + src("cases/quickstart.toml") +
                          " --quiet --force --set time.dt=5e-6 --set time.end=0.05 "
                          "--set output.checkpoint_interval=0.0025 --out " +
                          dir,
                      "guards_blowup.txt");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(has(r.err, "warning: --force")) << r.err;
  EXPECT_TRUE(has(r.err, "error: run stopped at step ")) << r.err;
  EXPECT_TRUE(has(r.err, ", t = ")) << r.err;
  EXPECT_TRUE(has(r.err, " s: particle ")) << r.err;
  EXPECT_TRUE(has(r.err, "reduce time.dt")) << r.err;
  EXPECT_EQ(read(dir + "/summary.json"), summary_before);
  EXPECT_EQ(read(dir + "/result.h5"), result_before);
  // Checkpoints were due at 2.5, 5 and 7.5 ms, before the blow-up at 10 ms: whatever checkpoint
  // file they left (checkpoint.h5, or a temporary one) is among the files counted.
  int files = 0;
  EXPECT_EQ(non_finite_in_h5(dir, files), 0);
  EXPECT_GE(files, 2) << "at least the earlier result.h5 and the stopped run's partial file";
}

// Issue 24.4: no top wall and gravity upwards: the spheres fall out through the open top. Before
// the guards the run ended with exit code 0 and a bed height of 55 mm in a 6 mm box.
TEST(GuardsCli, ParticleLeavingTheBoxExitsThree)
{
  const cftest::CliResult r = cftest::run_cli(
      "run " + src("cases/quickstart.toml") +
          " --quiet --set domain.top_wall=false --set domain.gravity=[0.0,0.0,9.81] "
          "--set species.particle.count=200 --set time.end=0.05 --out " +
          out("guards_escape"),
      "guards_escape.txt");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(has(r.err, "has left the box through its open upper z face (z = 0.006 m")) << r.err;
  EXPECT_TRUE(has(r.err, "run stopped at step ") && has(r.err, " s: particle ")) << r.err;
}

// Issue 24.1, the fluid: the sedimentation case (cases/packing_liquid.toml) with a fluid step of
// 0.1 s (500x its own, above the Eq. 2.66 limit) and --force; 300 spheres keep it short. Before,
// it ended with exit code 0 at fluid speeds of metres per second.
// The spin-damping limit in an experiment other than consolidation (issue 22): a dry pour of 200
// spheres under 100 g at time.dt 1e-6 s (which the Rayleigh check allows) loads its contacts until
// a sphere's spin damping reaches 2.09e6 1/s at t = 2.4 ms; the run stops with exit code 3 naming
// the particle, the time and the stable step. At 5e-7 s the same pour runs, its peak recorded.
TEST(GuardsCli, DryPourBeyondTheSpinDampingLimitExitsThree)
{
  const std::string sets =
      " --quiet --set species.particle.count=200 --set domain.gravity=[0.0,0.0,-1000.0] "
      "--set time.end=0.005 --set output.snapshot_interval=0.001 --out ";
  const std::string pour = src("cases/studies/packing_dry/packing_dry_small.toml");
  const cftest::CliResult r = cftest::run_cli(
      "run " + pour + sets + out("guards_spin") + " --set time.dt=1e-6", "guards_spin.txt");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(has(r.err, "run stopped at step ") && has(r.err, " s: particle ")) << r.err;
  EXPECT_TRUE(has(r.err, "tangential dashpots (Eq. 2.49) damp its spin at ")) << r.err;
  EXPECT_TRUE(has(r.err, "above the explicit limit 2 / time.dt = 2e+06 1/s")) << r.err;
  const cftest::CliResult ok = cftest::run_cli(
      "run " + pour + sets + out("guards_spin_ok") + " --set time.dt=5e-7", "guards_spin_ok.txt");
  ASSERT_EQ(ok.code, 0) << ok.err;
  const std::string summary = read(out("guards_spin_ok/summary.json"));
  const auto at = summary.find("\"peak_spin_damping_dt\": ");
  ASSERT_NE(at, std::string::npos) << summary;
  const double peak = std::strtod(summary.c_str() + at + 24, nullptr);
  // Half the step, half the rate x dt of the stopped run (>= 1.05), and below the limit.
  EXPECT_GT(peak, 0.5);
  EXPECT_LT(peak, 2.0);
}

TEST(GuardsCli, RunawayFluidStepExitsThree)
{
  const cftest::CliResult r = cftest::run_cli(
      "run " + src("cases/packing_liquid.toml") +
          " --quiet --force --set time.fluid_dt=0.1 --set species.particle.count=300 "
          "--set time.end=0.5 --out " +
          out("guards_fluid"),
      "guards_fluid.txt");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(has(r.err, "run stopped at step ") && has(r.err, " s: fluid velocity")) << r.err;
  EXPECT_TRUE(has(r.err, "at cell (i, j, k) = (")) << r.err;
}

// Issue 24.6: a wall impact at 10 m/s (100x the case's speed, --force for its step) presses the
// sphere 5.8 % of its diameter in, beyond the 2 % of the Hertz range: one warning on stderr and
// summary.json says so; the peak the guards saw is the collision's own maximum (both at every
// step; 1e-9 relative: the two differ only in the order of one subtraction). The shipped case
// (0.1 m/s, 0.3 %) is silent. Both record whether --force was given.
TEST(GuardsCli, HardCollisionWarnsOfTheOverlap)
{
  const std::string dir = out("guards_overlap");
  const cftest::CliResult r =
      cftest::run_cli("run " + src("cases/collision.toml") +
                          " --quiet --force --set experiment.impact_velocity=10 --out " + dir,
                      "guards_overlap.txt");
  ASSERT_EQ(r.code, 0) << r.err;
  // Warned where it first passes 2 % (at 2.03 %, step 26), and only there.
  EXPECT_TRUE(has(r.err, "warning: at step ") &&
              has(r.err, "particle 0 and wall 0 overlap by 2.0") &&
              has(r.err, "% of the smaller diameter, beyond the 2 % within which the Hertz law"))
      << r.err;
  EXPECT_EQ(r.err.find("overlap by"), r.err.rfind("overlap by")) << r.err;
  const Json j = Json::parse(read(dir + "/summary.json"));
  EXPECT_EQ(j.at("overlap_warning"), true);
  EXPECT_EQ(j.at("forced"), true);
  const double peak = j.at("peak_overlap_ratio").get<double>(),
               max = j.at("max_overlap_ratio").get<double>();
  EXPECT_NEAR(peak, max, 1e-9 * max);
  EXPECT_GT(peak, 0.05);

  const std::string dir0 = out("guards_overlap_shipped");
  const cftest::CliResult r0 =
      cftest::run_cli("run " + src("cases/collision.toml") + " --quiet --out " + dir0,
                      "guards_overlap_shipped.txt");
  ASSERT_EQ(r0.code, 0) << r0.err;
  EXPECT_FALSE(has(r0.err, "warning")) << r0.err;
  const Json j0 = Json::parse(read(dir0 + "/summary.json"));
  EXPECT_EQ(j0.at("overlap_warning"), false);
  EXPECT_EQ(j0.at("forced"), false);
  EXPECT_GT(j0.at("peak_overlap_ratio").get<double>(), 0.0);
}
