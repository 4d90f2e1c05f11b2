// `cakeflow calibrate`: its statistics against known values, and the data contract (bad data exits
// with code 2 and one message naming file, key and problem, before anything is simulated).
#include <gtest/gtest.h>

#include <algorithm>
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

// Kruskal-Wallis H against two worked examples, to 1e-6 (closed forms, no iteration):
// (1) Hollander & Wolfe (1973), p. 116, mucociliary clearance (the example of R's kruskal.test):
//     H = 0.77143 (= 27/35, no ties), 2 dof, p = 0.68 (= exp(-H/2) for 2 dof);
// (2) by hand, with ties: {1,2,2}, {2,3,4}, {4,5,6}: average ranks give rank sums 7, 14.5, 23.5,
//     H0 = 12/90 * 811.5/3 - 30 = 6.066667, tie correction 1 - (24 + 6)/720, H = 6.330435,
//     p = exp(-H/2) = 0.042205 (scipy.stats.kruskal agrees).
TEST(CalibrateStats, KruskalWallisMatchesWorkedExamples)
{
  const std::vector<std::string> g1 = {"n", "n", "n", "n", "n", "o", "o",
                                       "o", "o", "a", "a", "a", "a", "a"};
  const std::vector<double> x1 = {2.9, 3.0, 2.5, 2.6, 3.2, 3.8, 2.7,
                                  4.0, 2.4, 2.8, 3.4, 3.7, 2.2, 2.0};
  EXPECT_NEAR(kruskal_wallis_h(g1, x1), 27.0 / 35.0, 1e-12);
  EXPECT_NEAR(chi2_sf(kruskal_wallis_h(g1, x1), 2), 0.679965, 1e-6);
  const std::vector<std::string> g2 = {"A", "A", "A", "B", "B", "B", "C", "C", "C"};
  const std::vector<double> x2 = {1, 2, 2, 2, 3, 4, 4, 5, 6};
  EXPECT_NEAR(kruskal_wallis_h(g2, x2), 6.330435, 1e-6);
  EXPECT_NEAR(chi2_sf(kruskal_wallis_h(g2, x2), 2), 0.042205, 1e-6);
  EXPECT_EQ(kruskal_wallis_h(g2, std::vector<double>(9, 1.0)), 0.0);  // all tied: no evidence
}

// The rules of the text-variable test: groups of one row are left out, fewer than 2 groups of >= 2
// rows is "not tested" (p = 1); small groups take the permutation p, groups of >= 5 rows the
// chi-square p. A 5-sigma offset between two batches of 6 is found (p < 0.01), noise is not
// (p > 0.05): fixed seeds, so deterministic.
TEST(CalibrateStats, CategoryTestRules)
{
  const std::vector<double> w(12, 1.0);
  const Structure one = category_test("op", {"a", "a", "b", "c"}, {1, 2, 3, 4}, w, 200, 3);
  EXPECT_EQ(one.p_method, "not tested");
  EXPECT_EQ(one.p_value, 1.0);
  EXPECT_NE(one.note.find("3 groups, 1 of them with >= 2 rows"), std::string::npos) << one.note;
  std::mt19937 gen(5);
  std::normal_distribution<double> n01(0, 1);
  std::vector<std::string> g;
  std::vector<double> offset, noise;
  for (int i = 0; i < 12; ++i) {
    g.push_back(i < 6 ? "batch1" : "batch2");
    noise.push_back(n01(gen));
    offset.push_back((i < 6 ? 0.0 : 5.0) + n01(gen));
  }
  const Structure t = category_test("batch", g, offset, w, 2000, 7);
  EXPECT_EQ(t.p_method, "chi2");
  EXPECT_EQ(t.groups, 2);
  EXPECT_LT(t.p_value, 0.01);
  EXPECT_GT(t.explained_fraction, 0.8);
  EXPECT_GT(category_test("batch", g, noise, w, 2000, 7).p_value, 0.05);
  std::vector<std::string> g3(g.begin(), g.begin() + 6);
  g3.insert(g3.end(), {"x", "x", "x", "y", "y", "z"});  // groups of 3, 3 and a lone row
  const Structure s = category_test("batch", g3, offset, w, 2000, 7);
  EXPECT_EQ(s.p_method, "permutation");
  EXPECT_EQ(s.groups, 3);
  EXPECT_EQ(s.rows_tested, 11);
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

// Issue 24: a viscosity in mPa s against the template's 1.1e-3 Pa s is a factor of exactly 1000
// (log10(1.1 / 1.1e-3) evaluates to 3.0, which a "> 3" test let through); a whole column a factor
// of ~860 off (0.9-1.0 mPa s) is caught by the median rule (316 or more); the same values in Pa s
// load.
TEST(CalibrateData, SiPrefixFactorsOfTheTemplateAreRefused)
{
  const std::string mu = "mu = \"fluid.viscosity\"\nv = \"experiment.impact_velocity\"\n";
  const std::string e = load_error("mpas", "mu,v,e\n1.1,0.3,0.6\n", meta("", mu));
  EXPECT_NE(e.find("row 1, column 'mu' (fluid.viscosity)"), std::string::npos) << e;
  EXPECT_NE(e.find("factor of 1000 from the template case's 0.0011"), std::string::npos) << e;
  const std::string e2 = load_error("mpas2", "mu,v,e\n0.9,0.3,0.6\n1.0,0.4,0.6\n", meta("", mu));
  EXPECT_NE(e2.find("column 'mu' (fluid.viscosity): the median 0.95"), std::string::npos) << e2;
  EXPECT_NE(e2.find("SI units expected"), std::string::npos) << e2;
  // 1.1e-6 (a micro prefix the other way) and the honest SI values.
  const std::string e3 = load_error("upas", "mu,v,e\n1.1e-6,0.3,0.6\n", meta("", mu));
  EXPECT_NE(e3.find("factor of 0.001 from"), std::string::npos) << e3;
  EXPECT_EQ(load_error("pas", "mu,v,e\n0.9e-3,0.3,0.6\n1.0e-3,0.4,0.6\n", meta("", mu)), "");
}

// Excel's "CSV UTF-8" starts the file with a byte-order mark (EF BB BF); it was read into the first
// column's name ("no column 'v'"). Skipped in the CSV and in the meta file.
TEST(CalibrateData, Utf8ByteOrderMarkIsSkipped)
{
  const std::string bom = "\xEF\xBB\xBF";
  EXPECT_EQ(load_error("bom", bom + "v,e\n0.3,0.6\n0.5,0.7\n", bom + meta()), "");
  const Dataset d = load_dataset(out("bom.csv"), "");
  EXPECT_EQ(d.columns.front(), "v");
  EXPECT_EQ(d.column("v")[1], 0.5);
}

// The observable (or its uncertainty) mapped as an input let the model copy the answer (RMSE 3e-4
// in issue 24): refused, naming the column.
TEST(CalibrateData, ObservableColumnMappedAsInputIsRefused)
{
  const std::string e =
      load_error("obsin", "v,e\n0.3,0.6\n0.5,0.7\n",
                 meta("", "v = \"experiment.impact_velocity\"\ne = \"interaction.restitution\"\n"));
  EXPECT_NE(e.find("columns.e"), std::string::npos) << e;
  EXPECT_NE(e.find("'e' is the observable column"), std::string::npos) << e;
  const std::string e2 = load_error("errin", "v,e,s\n0.3,0.6,0.01\n",
                                    meta("uncertainty_column = \"s\"\n",
                                         "v = \"experiment.impact_velocity\"\n"
                                         "s = \"interaction.sliding_friction\"\n"));
  EXPECT_NE(e2.find("'s' is the uncertainty column"), std::string::npos) << e2;
}

// A text column (fluid, batch, operator) is kept as a categorical variable instead of refusing the
// file; mapped to a numeric key it is refused naming the cell; mapped to a key the template sets to
// a string it is passed as a string; an empty cell in a numeric column is still refused.
TEST(CalibrateData, TextColumnsAreCategoricalVariables)
{
  EXPECT_EQ(
      load_error("text", "v,e,fluid,T\n0.3,0.6,water,20\n0.5,0.7,\"ethanol, dry\",21\n", meta()),
      "");
  const Dataset d = load_dataset(out("text.csv"), "");
  ASSERT_EQ(d.categorical.size(), 1u);
  EXPECT_EQ(d.categorical[0], "fluid");
  EXPECT_EQ(d.text("fluid")[1], "ethanol, dry");
  ASSERT_EQ(d.extra.size(), 1u);
  EXPECT_EQ(d.extra[0], "T");
  const std::string e = load_error("textin", "v,e\n0.3,0.6\nfast,0.7\n", meta());
  EXPECT_NE(e.find("line 3, column 'v' (experiment.impact_velocity)"), std::string::npos) << e;
  EXPECT_NE(e.find("'fast' is not a number: a text column maps only to a case key"),
            std::string::npos)
      << e;
  const std::string m = meta("", "v = \"experiment.impact_velocity\"\nlaw = \"drag.model\"\n");
  EXPECT_EQ(load_error("textkey", "v,e,law\n0.3,0.6,beetstra\n0.5,0.7,beetstra\n", m), "");
  const auto sets = load_dataset(out("textkey.csv"), "").row_sets(0);
  EXPECT_NE(std::find(sets.begin(), sets.end(), "drag.model=\"beetstra\""), sets.end());
  const std::string e2 = load_error("textkey2", "v,e,law\n0.3,0.6,beetstra\n0.5,0.7,nolaw\n", m);
  EXPECT_NE(e2.find("row 2"), std::string::npos) << e2;
  const std::string e3 = load_error("blank", "v,e,T\n0.3,0.6,20\n0.5,0.7,\n", meta());
  EXPECT_NE(e3.find("line 3, column 'T'"), std::string::npos) << e3;
  EXPECT_NE(e3.find("'' is not a number"), std::string::npos) << e3;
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

// Issue 24 through the real binary: the observable mapped as an input exits 2 naming the column
// (nothing written); a CSV with a byte-order mark and a text column runs, and report.json tests
// the residual against the text column (Kruskal-Wallis, reported beside the numeric variables).
// Dry collisions (0.02 s a run; no candidate effect applies, so the loop ends after the analysis).
TEST(CalibrateData, CommandLineObservableAsInputAndTextColumn)
{
  write(out("cli_obs.csv"), "v,e\n0.3,0.6\n0.5,0.7\n");
  write(out("cli_obs.meta.toml"),
        meta("", "v = \"experiment.impact_velocity\"\ne = \"interaction.restitution\"\n"));
  const std::string dir = out("cli_obs_report");
  std::filesystem::remove_all(dir);
  const std::string log = out("cli_obs_stderr.txt");
  int status = std::system((std::string(CAKEFLOW_BINARY) + " calibrate --data " +
                            out("cli_obs.csv") + " --out " + dir + " --quiet 2>" + log)
                               .c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::stringstream ss;
  ss << std::ifstream(log).rdbuf();
  EXPECT_NE(ss.str().find("columns.e"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("'e' is the observable column"), std::string::npos) << ss.str();
  EXPECT_FALSE(std::filesystem::exists(dir + "/report.json"));

  const std::string m =
      "[dataset]\nexperiment = \"collision\"\ncase = \"" + std::string(CAKEFLOW_SOURCE_DIR) +
      "/cases/collision.toml\"\nobservable = \"restitution\"\nobservable_column = \"e\"\n"
      "[columns]\nd = \"species.particle.diameter\"\n";
  write(out("cli_text.csv"),
        "\xEF\xBB\xBF"
        "d,e,batch\n250e-6,0.80,A\n260e-6,0.81,A\n270e-6,0.79,A\n"
        "250e-6,0.85,B\n260e-6,0.86,B\n270e-6,0.84,B\n");
  write(out("cli_text.meta.toml"), m);
  const std::string dir2 = out("cli_text_report");
  std::filesystem::remove_all(dir2);
  status = std::system((std::string(CAKEFLOW_BINARY) + " calibrate --data " + out("cli_text.csv") +
                        " --out " + dir2 + " --quiet --jobs 2 2>" + out("cli_text_stderr.txt"))
                           .c_str());
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  std::stringstream rep;
  rep << std::ifstream(dir2 + "/report.json").rdbuf();
  EXPECT_NE(rep.str().find("\"variable\": \"batch\", \"test\": \"kruskal_wallis\""),
            std::string::npos)
      << rep.str();
  EXPECT_NE(rep.str().find("\"groups\": 2, \"rows_tested\": 6, \"p_method\": \"permutation\""),
            std::string::npos)
      << rep.str();
  std::stringstream md;
  md << std::ifstream(dir2 + "/report.md").rdbuf();
  EXPECT_NE(md.str().find("`batch`: text, 2 groups: Kruskal-Wallis H = "), std::string::npos)
      << md.str();
}
