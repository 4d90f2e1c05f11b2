// tests/restart_support.hpp -- a small packing run through the real binary, started, killed with
// SIGKILL and inspected: the helpers of test_restart.cpp and validate_killed_runs.cpp.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"
#include "output.hpp"

namespace cftest {

// 300 spheres in a 2 x 2 x 4 mm box, never settled (min_time 1 s), a checkpoint and a snapshot
// every 5 ms: about 1 s for 30 ms on one core.
inline std::string small_pour(double end)
{
  std::ostringstream s;
  s << std::string(CAKEFLOW_SOURCE_DIR) << "/cases/packing.toml --quiet"
    << " --set species.particle.count=300 --set domain.size=[2e-3,2e-3,4e-3]"
    << " --set insertion.region_max=[2e-3,2e-3,3.9e-3] --set experiment.min_time=1"
    << " --set output.checkpoint_interval=0.005 --set output.snapshot_interval=0.005"
    << " --set time.end=" << end;
  return s.str();
}

inline std::string slurp(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The result set of a folder, file name -> bytes ("" for a missing file).
inline std::map<std::string, std::string> result_set(const std::string& dir)
{
  std::map<std::string, std::string> out;
  for (const char* f : {"summary.json", "result.h5", "result.xdmf", "checkpoint.h5"}) {
    const std::string p = dir + "/" + f;
    out[f] = std::filesystem::exists(p) ? slurp(p) : "";
  }
  return out;
}

// The snapshot times listed in DIR/result.xdmf, as written (text, full precision).
inline std::vector<std::string> xdmf_times(const std::string& dir)
{
  std::vector<std::string> t;
  std::istringstream in(slurp(dir + "/result.xdmf"));
  for (std::string l; std::getline(in, l);) {
    const auto k = l.find("<Time Value=\"");
    if (k != std::string::npos) t.push_back(l.substr(k + 13, l.find('"', k + 13) - k - 13));
  }
  return t;
}

// `cakeflow run ARGS` started in the background (OMP_NUM_THREADS=1, output discarded).
inline pid_t start_run(const std::string& args)
{
  const std::string cmd = "OMP_NUM_THREADS=1 exec " + std::string(CAKEFLOW_BINARY) + " run " +
                          args + " >/dev/null 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// SIGKILL, then the exit status: -1 killed, else the exit code (it had finished).
inline int kill_run(pid_t pid)
{
  ::kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Waits up to `ms` milliseconds for the run to end by itself; true if it did (it is not reaped:
// kill_run() still gives its exit status).
inline bool wait_for_exit(pid_t pid, double ms)
{
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double, std::milli>(ms);
  while (std::chrono::steady_clock::now() < end) {
    siginfo_t info{};
    if (waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
        info.si_pid == pid)
      return true;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

// Waits (up to 60 s) until `path` exists; false if the run ended or the time ran out first.
inline bool wait_for(const std::string& path, pid_t pid)
{
  for (int i = 0; i < 60000; ++i) {
    if (std::filesystem::exists(path)) return true;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Positions of a checkpoint in id order, as raw bytes (bitwise comparison).
inline std::string positions(const std::string& checkpoint)
{
  cakeflow::ParticleSoA p(16);
  double t;
  long s;
  cakeflow::io::read_checkpoint(checkpoint, t, s, p);
  std::vector<std::pair<long, std::size_t>> order;
  for (std::size_t i = 0; i < p.x.size(); ++i) order.emplace_back(p.id[i], i);
  std::sort(order.begin(), order.end());
  std::string out;
  for (const auto& o : order)
    for (const double* v : {&p.x[o.second], &p.y[o.second], &p.z[o.second]})
      out.append(reinterpret_cast<const char*>(v), sizeof(double));
  return out;
}

}  // namespace cftest
