// Issue 24: the command line's own errors (--out, --threads, --set, --version, no subcommand), the
// memory a case may take, and the CG residual history of every experiment, through the real binary.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_support.hpp"

namespace {

std::string src(const std::string& rel) { return std::string(CAKEFLOW_SOURCE_DIR) + "/" + rel; }
std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }
int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }
// stderr in a log of the test's own (ctest runs the tests in parallel).
cftest::CliResult cli(const std::string& args)
{
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  return cftest::run_cli(args, "cli_inputs_" + test + ".txt");
}

// The quickstart packing cut to 10 steps: a run that succeeds in well under a second.
std::string quick()
{
  return "run " + src("cases/quickstart.toml") + " --quiet --set time.end=5e-6";
}

std::string text_of(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

// --out problems are found before the run: exit 2, one line "--out DIR: problem", nothing written.
TEST(CliInputs, BadOutFolderIsRefusedBeforeTheRun)
{
  const std::string file = out("cli_out_is_a_file");
  std::ofstream(file) << "x";
  const std::string with_dir = out("cli_out_result_dir");
  std::filesystem::remove_all(with_dir);
  std::filesystem::create_directories(with_dir + "/result.h5");
  const struct {
    std::string dir, fragment;
  } bad[] = {
      {file, "--out " + file + ": exists and is not a folder"},
      {file + "/sub", "--out " + file + "/sub: cannot create the folder"},
      {with_dir, "--out " + with_dir + ": " + with_dir + "/result.h5 is a folder"},
  };
  for (const auto& b : bad) {
    const auto r = cli(quick() + " --out " + b.dir);
    EXPECT_EQ(r.code, 2) << b.dir << "\n" << r.err;
    EXPECT_NE(r.err.find(b.fragment), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("filesystem error"), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
  }
  const auto c =
      cli("calibrate --data " + src("cases/calibrate/restitution/restitution_vs_st.csv") +
          " --quiet --out " + file);
  EXPECT_EQ(c.code, 2) << c.err;
  EXPECT_NE(c.err.find("--out " + file + ": exists and is not a folder"), std::string::npos)
      << c.err;
  EXPECT_FALSE(std::filesystem::exists(with_dir + "/summary.json"));  // refused before the run
  EXPECT_FALSE(std::filesystem::exists(with_dir + "/result.h5.part"));
}

// --threads 0 says what it wants in a few words (no 300-digit range).
TEST(CliInputs, ThreadsZeroGivesAShortMessage)
{
  const auto r = cli(quick() + " --threads 0 --out " + out("cli_threads"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--threads: must be a whole number >= 1 (got '0')"), std::string::npos)
      << r.err;
  EXPECT_LT(r.err.size(), 120u) << r.err;
}

// One value per --set: a case path after it stays the case (and several --set still add up).
TEST(CliInputs, SetDoesNotSwallowTheCasePath)
{
  const std::string dir = out("cli_set_before_case");
  std::filesystem::remove_all(dir);
  const auto r = cli("run --set time.end=5e-6 --set species.particle.count=10 " +
                     src("cases/quickstart.toml") + " --quiet --out " + dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string s = text_of(dir + "/summary.json");
  EXPECT_NE(s.find("\"n_particles\": 10,"), std::string::npos) << s;
  EXPECT_NE(s.find("\"steps\": 10,"), std::string::npos) << s;
}

TEST(CliInputs, VersionAndUsage)
{
  const std::string log = out("cli_inputs_version.txt");
  ASSERT_EQ(std::system((std::string(CAKEFLOW_BINARY) + " --version > " + log).c_str()), 0);
  EXPECT_EQ(text_of(log).rfind("cakeflow 0.", 0), 0u) << text_of(log);
  const auto r = cli("");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("usage: cakeflow run CASE.toml"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
}

// A case that needs more memory than the machine has is refused before allocating, naming the key
// (1e11 particles: some 3e5 GB), instead of std::bad_alloc with exit 1.
TEST(CliInputs, HugeCountIsRefusedNamingTheKey)
{
  const auto r =
      cli(quick() + " --set species.particle.count=100000000000 --out " + out("cli_huge"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--set species.particle.count: the run needs about"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("of memory available"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
}

// Empty space costs no memory: 200 particles in a 10 cm box took 1.5 GB (the insertion's cell grid,
// 6.4e7 cells); bounded, it is about 45 MB. Limit 300 MB: several times the bounded peak, a fifth
// of the unbounded one. ru_maxrss of the children: the largest of this process's runs so far.
TEST(CliInputs, EmptySpaceCostsNoMemory)
{
  const auto r = cli(quick() + " --set domain.size=[0.1,0.1,0.1] --set species.particle.count=200" +
                     " --out " + out("cli_big_box"));
  ASSERT_EQ(r.code, 0) << r.err;
  rusage u{};
  ASSERT_EQ(getrusage(RUSAGE_CHILDREN, &u), 0);
  EXPECT_LT(u.ru_maxrss, 300L * 1024) << "peak " << u.ru_maxrss << " kB";
}

// Every experiment whose pressure solve fails leaves DIR/cg_residual_history.txt (docs/cases.md),
// not only fixed_bed: here a settling run with 2 Jacobi-CG iterations against a 1e-14 tolerance.
TEST(CliInputs, NonConvergingSolveLeavesTheHistoryInEveryExperiment)
{
  const std::string dir = out("cli_cg_settling");
  std::filesystem::remove_all(dir);
  const auto r = cli("run " + src("cases/settling.toml") + " --quiet --out " + dir +
                     " --set fluid.preconditioner=jacobi --set fluid.cg_max_iterations=2" +
                     " --set fluid.cg_tolerance=1e-14 --set time.end=1e-3");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("did not converge"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cg_residual_history.txt"), std::string::npos) << r.err;
  const std::string h = text_of(dir + "/cg_residual_history.txt");
  EXPECT_EQ(h.rfind("# pressure CG residual history", 0), 0u) << h;
  EXPECT_EQ(lines(h), 3) << h;  // the header and one line per iteration
  EXPECT_FALSE(std::filesystem::exists(dir + "/summary.json"));
}

// Multisphere species (issue 23): bad shapes (a zero or negative radius in either form, a
// disconnected sub-sphere) and the sphere drag options (Beetstra and the others) exit 2 with one
// line naming the key; a good clump case is refused by the experiments that do not run clumps
// (all but the dry packing), before anything is written.
TEST(CliInputs, BadMultisphereShapesAreRefusedNamingTheKey)
{
  const std::string file = out("cli_clump.toml");
  std::ofstream(file) << "[experiment]\nkind = \"packing\"\n[species.pair]\ncount = 10\n"
                         "shape = { sub_diameter = 250e-6, center_distance = 150e-6 }\n";
  const struct {
    std::string set, fragment;
  } bad[] = {
      {"species.pair.shape={spheres=[[0,0,0,1e-4],[5e-5,0,0,0]]}",
       "species.pair.shape.spheres: sub-sphere 2: the radius must be positive"},
      {"species.pair.shape={spheres=[[0,0,0,1e-4],[5e-5,0,0,-1e-4]]}",
       "species.pair.shape.spheres: sub-sphere 2: the radius must be positive (got -0.0001)"},
      {"species.pair.shape={sub_diameter=0,center_distance=0}",
       "species.pair.shape.sub_diameter: must be a positive number (got 0)"},
      {"species.pair.shape={spheres=[[0,0,0,1e-4],[1.5e-4,0,0,1e-4],[3e-3,0,0,1e-4]]}",
       "species.pair.shape.spheres: sub-sphere 3 is disconnected"},
      {"fluid.enabled=true --set experiment.kind=\"settling\" --set drag.model=\"lu_wei_wei\" "
       "--set drag.column_diameter=0.01",
       "--set drag.column_diameter: is an option of the sphere drag laws"},
      {"fluid.enabled=true --set experiment.kind=\"settling\" --set drag.model=\"beetstra\"",
       "--set drag.model: is beetstra, a sphere drag"},
      {"experiment.kind=\"collision\"",
       "species.pair.shape: multisphere species are not run by experiment kind collision"},
  };
  for (const auto& b : bad) {
    const std::string dir = out("cli_clump_out");
    std::filesystem::remove_all(dir);
    const auto r = cli("run " + file + " --quiet --out " + dir + " --set " + b.set);
    EXPECT_EQ(r.code, 2) << b.set << "\n" << r.err;
    EXPECT_NE(r.err.find(b.fragment), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << b.set;
  }
}
