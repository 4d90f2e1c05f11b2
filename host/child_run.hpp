// host/child_run.hpp -- the command line of a child `cakeflow run`, shared by the sweep
// (host/sweep.cpp) and the calibration runner (host/calibrate_runner.cpp).
#pragma once

#include <string>
#include <vector>

namespace cakeflow {

// `EXE run CASE --out DIR --threads T --quiet --set S...` as the NULL-terminated argv that
// execv/posix_spawn take. argv() points into the object's own strings: build it before a fork
// (nothing is allocated after it) and keep the object alive until the exec or spawn returns.
class ChildRunArgv {
 public:
  ChildRunArgv(const std::string& exe, const std::string& case_file, const std::string& dir,
               int threads, const std::vector<std::string>& sets)
      : args_{exe, "run", case_file, "--out", dir, "--threads", std::to_string(threads), "--quiet"}
  {
    for (const auto& s : sets) {
      args_.push_back("--set");
      args_.push_back(s);
    }
    for (auto& a : args_) ptrs_.push_back(a.data());
    ptrs_.push_back(nullptr);
  }
  ChildRunArgv(const ChildRunArgv&) = delete;  // ptrs_ point into args_
  ChildRunArgv& operator=(const ChildRunArgv&) = delete;
  char* const* argv() const { return ptrs_.data(); }

 private:
  std::vector<std::string> args_;
  std::vector<char*> ptrs_;
};

}  // namespace cakeflow
