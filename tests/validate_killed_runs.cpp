// Killed runs (docs/cases.md, "Killed runs, checkpoints and restarts"): a pour killed with SIGKILL
// at 24 random moments (seeded, so the moments are the same every time), half of them into a
// folder that holds an earlier complete result set, half into an empty one. After each kill the
// folder holds the earlier set byte for byte (or none, in the empty folder), or, if the run had
// finished, the new complete set; besides it only the documented partial files. Each kill that
// left checkpoint.partial.h5 is resumed from it into the same folder, and the resumed run ends
// with the positions of the uninterrupted run, bit for bit, and the same snapshot times.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "restart_support.hpp"

using namespace cftest;

namespace {

std::string out(const std::string& rel) { return std::string(CAKEFLOW_TEST_OUT) + "/" + rel; }

// What a killed run may leave besides the result set (docs/cases.md).
bool documented_partial(const std::string& name)
{
  static const std::set<std::string> names = {"result.h5.part",        "result.h5.prev",
                                              "checkpoint.partial.h5", "checkpoint.partial.h5.tmp",
                                              "checkpoint.h5.new",     "checkpoint.h5.new.tmp",
                                              "result.xdmf.new",       "result.xdmf.new.tmp",
                                              "summary.json.new",      "summary.json.new.tmp",
                                              "commit.journal",        "commit.journal.tmp"};
  return names.count(name) > 0;
}

}  // namespace

TEST(KilledRuns, LeaveTheEarlierSetOrNothingNewAndResumeBitwise)
{
  const std::string ref = out("killed_ref"), earlier = out("killed_earlier");
  std::filesystem::remove_all(ref);
  std::filesystem::remove_all(earlier);
  // The uninterrupted 30 ms run, and an earlier complete set (another, 10 ms run).
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_cli("run " + small_pour(0.03) + " --out " + ref, "killed_ref.txt").code, 0);
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(run_cli("run " + small_pour(0.01) + " --out " + earlier, "killed_e.txt").code, 0);
  const auto earlier_set = result_set(earlier), ref_set = result_set(ref);
  const std::string ref_pos = positions(ref + "/checkpoint.h5");
  const auto ref_times = xdmf_times(ref);

  std::mt19937 rng(20240601);
  // Kill moments from 2 % to 95 % of the run's wall time: from before the first checkpoint to the
  // final renames. The wall time is the latest measured one (the uninterrupted run's, then that
  // of any run that finished before its kill), so a machine whose load changes still lands kills
  // inside the runs; attempts go on until 24 kills have landed (at most 96 attempts). A run that
  // finished before its kill must have left the new complete set.
  std::uniform_real_distribution<double> fraction(0.02, 0.95);
  double run_ms = wall_ms;
  int killed = 0, resumed = 0;
  for (int i = 0; i < 96 && killed < 24; ++i) {
    const std::string dir = out("killed_" + std::to_string(i));
    std::filesystem::remove_all(dir);
    const bool populated = i % 2 == 0;
    if (populated) std::filesystem::copy(earlier, dir);
    else std::filesystem::create_directories(dir);
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = start_run(small_pour(0.03) + " --out " + dir);
    const double wait = fraction(rng) * run_ms;
    const bool ended = wait_for_exit(pid, wait);
    if (ended)
      run_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                   .count();
    const int code = kill_run(pid);
    // A kill inside the final renames leaves their journal: the next run completes them.
    const bool mid_commit = std::filesystem::exists(dir + "/commit.journal");
    if (mid_commit) cakeflow::io::finish_commit(dir);
    const auto now = result_set(dir);
    if (code == 0 || mid_commit) {
      // The new set, complete: the uninterrupted run's final state.
      EXPECT_EQ(positions(dir + "/checkpoint.h5"), ref_pos) << i;
      EXPECT_EQ(now.at("result.xdmf"), ref_set.at("result.xdmf")) << i;
      EXPECT_FALSE(now.at("summary.json").empty()) << i;
      continue;
    }
    ASSERT_EQ(code, -1) << i << ": the run failed by itself";
    ++killed;
    if (populated) EXPECT_TRUE(now == earlier_set) << i << ": the earlier set changed";
    else
      for (const auto& f : now) EXPECT_TRUE(f.second.empty()) << i << ": " << f.first;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (!now.count(name)) EXPECT_TRUE(documented_partial(name)) << i << ": left " << name;
    }
    if (!std::filesystem::exists(dir + "/checkpoint.partial.h5")) continue;
    // The resume, into the killed run's folder.
    const CliResult r = run_cli(
        "run " + small_pour(0.03) + " --restart " + dir + "/checkpoint.partial.h5 --out " + dir,
        "killed_resume.txt");
    ASSERT_EQ(r.code, 0) << i << ": " << r.err;
    ++resumed;
    EXPECT_EQ(positions(dir + "/checkpoint.h5"), ref_pos) << i << ": not bitwise";
    EXPECT_EQ(xdmf_times(dir), ref_times) << i;
    EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoint.partial.h5")) << i;
  }
  std::printf("killed %d times, resumed %d times (reference run %.0f ms)\n", killed, resumed,
              wall_ms);
  EXPECT_GE(killed, 20) << "too few kills inside the run in 96 attempts";
  EXPECT_GE(resumed, 10);
}
