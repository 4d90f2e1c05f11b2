// host/progress.hpp -- progress bar on stderr for long runs (off with --quiet).
#pragma once

#include <chrono>
#include <string>

namespace cakeflow {

class Progress {
 public:
  Progress(std::string label, double total, bool enabled);
  // Reports progress `done` of `total` (simulated seconds); redraws at most every 0.5 s.
  void update(double done, const std::string& extra = "");
  void finish(const std::string& extra = "");

 private:
  std::string label_;
  double total_;
  bool enabled_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
  int last_decile_ = -1;
};

}  // namespace cakeflow
