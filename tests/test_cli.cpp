// The command line: exit code 2 and one clear message for every class of bad input; nothing
// already written is lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace {

struct Result {
  int code;
  std::string err;
};

Result run(const std::string& args)
{
  // A log of the test's own: ctest runs the tests in parallel processes.
  const std::string log = std::string(CAKEFLOW_TEST_OUT) + "/cli_stderr_" +
                          ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".txt";
  std::filesystem::create_directories(CAKEFLOW_TEST_OUT);
  const std::string cmd = std::string(CAKEFLOW_BINARY) + " " + args + " >/dev/null 2>" + log;
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

std::string src(const std::string& rel) { return std::string(CAKEFLOW_SOURCE_DIR) + "/" + rel; }
std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Cli, InfoPrintsVersionAndDevices)
{
  const std::string log = out("info.txt");
  ASSERT_EQ(std::system((std::string(CAKEFLOW_BINARY) + " info > " + log).c_str()), 0);
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("cakeflow 0."), std::string::npos);
  EXPECT_NE(ss.str().find("devices visible"), std::string::npos);
}

TEST(Cli, BadInputExitsWithTwoAndOneMessage)
{
  const std::string c = src("cases/collision.toml");
  const struct {
    std::string args, fragment;
  } cases[] = {
      {"run " + c + " --quiet --set interaction.restitutoin=0.5",
       "interaction.restitutoin: unknown key"},
      {"run " + c + " --quiet --set time.dt=fast", "time.dt: expected a number"},
      {"run " + c + " --quiet --set interaction.adhesive_load=gross",
       "interaction.adhesive_load: 'gross' is not one of: net, thornton_yin"},
      {"run " + c + " --quiet --set species.particle.diameter=0",
       "species.particle.diameter: must be a positive"},
      {"run " + c + " --quiet --set species.particle.youngs_modulus=-1e8",
       "youngs_modulus: must be a positive"},
      {"run " + out("missing.toml"), "missing.toml: cannot read"},
      {"run " + c + " --threads 0", "command line"},
      {"run " + c + " --no-such-flag", "command line"},
      {"run", "command line"},
      {"run " + c + " --quiet --set time.dt=1e-5", "time.dt: 1e-05 s exceeds 0.4 x min"},
      {"run " + src("cases/packing.toml") + " --quiet --restart " + c, "--restart"},
  };
  for (const auto& k : cases) {
    const Result r = run(k.args + " --out " + out("cli_bad"));
    EXPECT_EQ(r.code, 2) << k.args << "\n" << r.err;
    EXPECT_NE(r.err.find(k.fragment), std::string::npos) << k.args << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1) << "one message, got:\n" << r.err;
  }
}

TEST(Cli, MissingSpeciesFileNamesTheKey)
{
  const std::string p = out("nospecies.toml");
  std::ofstream(p) << "[experiment]\nkind = \"packing\"\n";
  const Result r = run("run " + p + " --quiet --out " + out("cli_bad_species_file"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(p + ": species: no species defined"), std::string::npos) << r.err;
}

TEST(Cli, ForceAllowsAnUnstableStep)
{
  // dt = 2e-6 s is above 0.4 t_Rayleigh = 1.37e-6 s: refused, and run with --force.
  const std::string base = "run " + src("cases/collision.toml") +
                           " --quiet --set time.dt=2e-6 --out " + out("cli_force");
  EXPECT_EQ(run(base).code, 2);
  const Result r = run(base + " --force");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST(Cli, FailedRunLeavesEarlierResultsIntact)
{
  const std::string dir = out("cli_keep");
  std::filesystem::create_directories(dir);
  ASSERT_EQ(run("run " + src("cases/collision.toml") + " --quiet --out " + dir).code, 0);
  std::ifstream a(dir + "/summary.json");
  std::stringstream before;
  before << a.rdbuf();
  ASSERT_FALSE(before.str().empty());
  EXPECT_TRUE(std::filesystem::exists(dir + "/result.h5"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/result.xdmf"));
  EXPECT_EQ(
      run("run " + src("cases/collision.toml") + " --quiet --set time.dt=-1 --out " + dir).code, 2);
  std::ifstream b(dir + "/summary.json");
  std::stringstream after;
  after << b.rdbuf();
  EXPECT_EQ(before.str(), after.str());
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_NE(e.path().extension(), ".tmp") << "left a temp file " << e.path();
    EXPECT_NE(e.path().extension(), ".part") << "left a partial file " << e.path();
  }
}
