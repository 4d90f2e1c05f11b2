// host/calibrate_runner.hpp -- the virtual experiments of `cakeflow calibrate`: `cakeflow run` children.
//
// One child process per row and model (`jobs` at once, one OpenMP thread each): the real engine
// with the template case and the row's overrides, isolated so a row that fails to simulate is
// reported and the loop goes on without it.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

#include "calibrate_types.hpp"

namespace cakeflow::calib {

// What one virtual experiment gave: its summary.json's numbers, or why it failed.
struct Outcome {
  bool ok = false;
  std::map<std::string, double> summary;
  std::string error;
};

// The numeric and boolean (1/0) keys of a summary.json, nested objects flattened (empty if the
// file is missing or does not parse).
std::map<std::string, double> read_summary(const std::string& path);

class Runner {
 public:
  Runner(const CalibrateOptions& opt, std::string case_file, std::string observable);
  long runs_done() const { return runs_done_; }
  double seconds() const { return seconds_; }

  // Runs the template with each entry's overrides (memoised by the override list). `tag` names the
  // folder DIR/runs/TAG/row_N; only the tags "before" and "after" are kept unless --keep-runs (the
  // final model's rows are usually memoised from its fit, and then not run again).
  std::vector<Outcome> run(const std::vector<std::vector<std::string>>& sets,
                           const std::string& label, const std::string& tag);

 private:
  static std::string key(const std::vector<std::string>& s);
  // Starts `cakeflow run` for one row in `dir` (stdout and stderr to dir/log.txt); false if it cannot.
  bool spawn(const std::vector<std::string>& sets, const std::string& dir, pid_t* pid) const;
  // The outcome of a child that ended with wait status `status`.
  Outcome collect(int status, const std::string& dir) const;

  const CalibrateOptions& opt_;
  std::string case_, observable_, runs_;
  int jobs_ = 1;
  long runs_done_ = 0;
  double seconds_ = 0;
  std::map<std::string, Outcome> memo_;
};

// The observable of every outcome (NaN where the run failed).
std::vector<double> observable(const std::vector<Outcome>& o, const std::string& key);

}  // namespace cakeflow::calib
