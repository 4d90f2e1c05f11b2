// `cakeflow calibrate`: its statistics against known values, and the data contract (bad data exits
// with code 2 and one message naming file, key and problem, before anything is simulated).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/wait.h>

#include "calibrate.hpp"
#include "calibrate_stats.hpp"
#include "case.hpp"

using namespace cakeflow;
using namespace cakeflow::calib;

namespace {

std::string out(const std::string& rel)
{
  return std::string(CAKEFLOW_TEST_OUT) + "/calibrate_data/" + rel;
}

void write(const std::string& path, const std::string& text)
{
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

const std::string kCase = std::string(CAKEFLOW_SOURCE_DIR) +
                          "/cases/calibrate/restitution/collision_without_lubrication.toml";

std::string meta(const std::string& extra_dataset = "",
                 const std::string& columns = "v = \"experiment.impact_velocity\"\n")
{
  return "[dataset]\nname = \"t\"\nexperiment = \"collision\"\ncase = \"" + kCase +
         "\"\nobservable = \"restitution\"\nobservable_column = \"e\"\n" + extra_dataset +
         "[columns]\n" + columns;
}

// The CaseError message of load_dataset on (csv, meta) texts; "" when it loads.
std::string load_error(const std::string& name, const std::string& csv,
                       const std::string& meta_text)
{
  write(out(name + ".csv"), csv);
  write(out(name + ".meta.toml"), meta_text);
  try {
    load_dataset(out(name + ".csv"), "");
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// Chi-square survival function against tabulated values (to 1e-6: the series/continued fraction
// converge to 1e-15; the table has 4-6 digits).
TEST(CalibrateStats, ChiSquareSurvivalMatchesTables)
{
  EXPECT_NEAR(chi2_sf(3.841459, 1), 0.05, 1e-6);
  EXPECT_NEAR(chi2_sf(18.307038, 10), 0.05, 1e-6);
  EXPECT_NEAR(chi2_sf(2.0, 2), std::exp(-1.0), 1e-12);  // dof 2: exp(-x/2) exactly
  EXPECT_NEAR(chi2_sf(124.342, 100), 0.05, 1e-4);
  EXPECT_NEAR(normal_two_sided(1.959964), 0.05, 1e-6);
}

// Spearman of a monotone relation is exactly 1 (-1), ties get average ranks.
TEST(CalibrateStats, SpearmanAndRanks)
{
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {1, 8, 27, 64}), 1.0);
  EXPECT_DOUBLE_EQ(spearman({1, 2, 3, 4}, {5, 3, 2, 1}), -1.0);
  const auto r = ranks({10, 20, 20, 30});
  EXPECT_DOUBLE_EQ(r[1], 2.5);
  EXPECT_DOUBLE_EQ(r[2], 2.5);
}

// The monotone interpolant reproduces its nodes and a straight line exactly (round-off), and does
// not overshoot monotone data.
TEST(CalibrateStats, PchipIsExactOnLinesAndMonotone)
{
  const std::vector<double> x = {0, 1, 2, 4}, y = {1, 3, 5, 9};
  EXPECT_NEAR(pchip(x, y, 3.0), 7.0, 1e-12);
  EXPECT_NEAR(pchip(x, y, 1.0), 3.0, 1e-12);
  const std::vector<double> ys = {0, 0, 1, 1};
  for (double t = 0; t <= 4; t += 0.05) {
    const double v = pchip(x, ys, t);
    EXPECT_GE(v, -1e-12);
    EXPECT_LE(v, 1.0 + 1e-12);
  }
}

// A quadratic trend of 5 sigma is found (p < 0.01), pure noise is not (p > 0.05): fixed seeds, so
// these are deterministic; the thresholds are the loop's own significance level and 5x stricter.
TEST(CalibrateStats, StructureTestSeparatesTrendFromNoise)
{
  std::mt19937 gen(7);
  std::normal_distribution<double> n01(0, 1);
  std::vector<double> x, trend, noise, w(20, 1.0);
  for (int i = 0; i < 20; ++i) {
    x.push_back(1.0 + i);
    noise.push_back(n01(gen));
    trend.push_back(0.05 * (i - 10) * (i - 10) + 0.3 * n01(gen));
  }
  const Structure t = structure_test("x", x, trend, w, 2000, 11);
  EXPECT_LT(t.p_value, 0.01);
  EXPECT_GT(t.explained_fraction, 0.8);
  const Structure u = structure_test("x", x, noise, w, 2000, 11);
  EXPECT_GT(u.p_value, 0.05);
}

// The von Neumann estimate recovers the noise of a smooth trend + noise within 25 % (n = 200: its
// relative standard error is about 1/sqrt(n) ~ 7 %).
TEST(CalibrateStats, SuccessiveDifferencesEstimateTheNoise)
{
  std::mt19937 gen(3);
  std::normal_distribution<double> n01(0, 0.1);
  std::vector<double> x, r;
  for (int i = 0; i < 200; ++i) {
    x.push_back(i);
    r.push_back(std::sin(0.02 * i) + n01(gen));
  }
  EXPECT_NEAR(successive_difference_sigma(r, x), 0.1, 0.025);
}

TEST(CalibrateData, GoodDatasetLoadsWithExtraVariables)
{
  EXPECT_EQ(load_error("good", "v,e,T\n0.3,0.6,20\n0.5,0.7,25\n", meta()), "");
  const Dataset d = load_dataset(out("good.csv"), "");
  ASSERT_EQ(d.extra.size(), 1u);
  EXPECT_EQ(d.extra[0], "T");
  EXPECT_EQ(d.rows(), 2u);
}

TEST(CalibrateData, MissingColumnIsNamed)
{
  const std::string e = load_error("missing", "speed,e\n0.3,0.6\n", meta());
  EXPECT_NE(e.find("columns.v"), std::string::npos) << e;
  EXPECT_NE(e.find("no column 'v'"), std::string::npos) << e;
}

TEST(CalibrateData, NonNumericCellIsNamed)
{
  const std::string e = load_error("nonnum", "v,e\n0.3,0.6\n0.5,abc\n", meta());
  EXPECT_NE(e.find("line 3, column 'e'"), std::string::npos) << e;
  EXPECT_NE(e.find("not a number"), std::string::npos) << e;
}

TEST(CalibrateData, UnitsOffByOrdersOfMagnitudeAreRefused)
{
  // Diameters in micrometres instead of metres.
  const std::string e = load_error(
      "units", "d,v,e\n500,0.3,0.6\n",
      meta("", "d = \"species.particle.diameter\"\nv = \"experiment.impact_velocity\"\n"));
  EXPECT_NE(e.find("species.particle.diameter"), std::string::npos) << e;
  EXPECT_NE(e.find("SI units"), std::string::npos) << e;
  // A restitution in percent.
  const std::string e2 = load_error("units2", "v,e\n0.3,60\n", meta());
  EXPECT_NE(e2.find("physical range"), std::string::npos) << e2;
  // 1000x the template's impact velocity (mm/s for m/s).
  const std::string e3 = load_error("units3", "v,e\n300,0.6\n", meta());
  EXPECT_NE(e3.find("experiment.impact_velocity"), std::string::npos) << e3;
}

TEST(CalibrateData, MetaKeyThatNamesNoCaseKeyIsRefused)
{
  const std::string e =
      load_error("badkey", "v,e\n0.3,0.6\n", meta("", "v = \"experiment.impact_speed\"\n"));
  EXPECT_NE(e.find("columns.v"), std::string::npos) << e;
  EXPECT_NE(e.find("names no key of the case"), std::string::npos) << e;
}

TEST(CalibrateData, ObservableMustBeASummaryKeyOfTheExperiment)
{
  const std::string m = "[dataset]\nexperiment = \"collision\"\ncase = \"" + kCase +
                        "\"\nobservable = \"terminal_velocity\"\nobservable_column = \"e\"\n";
  const std::string e = load_error("obs", "v,e\n0.3,0.6\n", m);
  EXPECT_NE(e.find("dataset.observable"), std::string::npos) << e;
}

TEST(CalibrateData, ExperimentMustMatchTheTemplate)
{
  const std::string m = "[dataset]\nexperiment = \"settling\"\ncase = \"" + kCase +
                        "\"\nobservable = \"terminal_velocity\"\nobservable_column = \"e\"\n";
  const std::string e = load_error("kind", "v,e\n0.3,0.06\n", m);
  EXPECT_NE(e.find("is of kind 'collision'"), std::string::npos) << e;
}

// Through the command line: exit code 2, one line, and nothing written to the output folder.
TEST(CalibrateData, CommandLineExitsWithTwo)
{
  write(out("cli.csv"), "v,e\n0.3,0.6\n0.5,x\n");
  write(out("cli.meta.toml"), meta());
  const std::string dir = out("cli_report");
  std::filesystem::remove_all(dir);
  const std::string log = out("cli_stderr.txt");
  const std::string cmd = std::string(CAKEFLOW_BINARY) + " calibrate --data " + out("cli.csv") +
                          " --out " + dir + " --quiet 2>" + log;
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("cli.csv: line 3, column 'e'"), std::string::npos) << ss.str();
  EXPECT_FALSE(std::filesystem::exists(dir + "/report.json"));
}

// A row that fails to simulate (a 2 um sphere for which the template's dt breaks the Rayleigh limit)
// is reported under failed_rows with the engine's message and left out; the other rows go on. Dry
// collisions: 0.02 s a run, no candidate effect applies, so the loop ends after the analysis.
TEST(Calibrate, RowsThatFailToSimulateAreReportedNotDropped)
{
  const std::string m =
      "[dataset]\nexperiment = \"collision\"\ncase = \"" + std::string(CAKEFLOW_SOURCE_DIR) +
      "/cases/collision.toml\"\nobservable = \"restitution\"\nobservable_column = \"e\"\n"
      "[columns]\nd = \"species.particle.diameter\"\nv = \"experiment.impact_velocity\"\n";
  write(out("fail.csv"), "d,v,e\n250e-6,0.1,0.1\n2e-6,0.1,0.1\n250e-6,0.2,0.1\n200e-6,0.1,0.1\n");
  write(out("fail.meta.toml"), m);
  CalibrateOptions opt;
  opt.data = out("fail.csv");
  opt.out_dir = out("fail_report");
  opt.exe = CAKEFLOW_BINARY;
  opt.quiet = true;
  opt.jobs = 2;
  CalibrationResult r;
  ASSERT_EQ(calibrate(opt, &r), 0);
  EXPECT_EQ(r.failed_rows, 1);
  std::ifstream in(out("fail_report/report.json"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string rep = ss.str();
  EXPECT_NE(rep.find("\"failed_rows\": [\n    {\"row\": 2"), std::string::npos) << rep;
  EXPECT_NE(rep.find("exceeds 0.4 x min(t_Rayleigh"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(out("fail_report/parity.png")));
  EXPECT_TRUE(std::filesystem::exists(out("fail_report/report.md")));
}
