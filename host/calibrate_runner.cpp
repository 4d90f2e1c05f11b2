// host/calibrate_runner.cpp -- the virtual experiments of `cakeflow calibrate` (see calibrate_runner.hpp).
#include "calibrate_runner.hpp"

#include <fcntl.h>
#include <omp.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "child_run.hpp"
#include "json.hpp"
#include "progress.hpp"

extern char** environ;

namespace cakeflow::calib {
namespace fs = std::filesystem;

namespace {

// A parsed number as strtod reads its text. The parser reads "-0" (how -0.0 is written) as the
// signed integer 0; a non-negative integer always parses as unsigned, so the sign is recoverable.
double to_double(const Json& v)
{
  if (v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() == 0) return -0.0;
  return v.get<double>();
}

// Every numeric and boolean key of `j` and of the objects nested in it, in document order (a key
// seen again later wins).
void flatten(const Json& j, std::map<std::string, double>& out)
{
  if (j.is_object()) {
    for (const auto& kv : j.items()) {
      const Json& v = kv.value();
      if (v.is_boolean()) out[kv.key()] = v.get<bool>() ? 1.0 : 0.0;
      else if (v.is_number()) out[kv.key()] = to_double(v);
      flatten(v, out);
    }
  } else if (j.is_array()) {
    for (const auto& v : j) flatten(v, out);
  }
}

std::string last_line(const std::string& path)
{
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.empty() ? "no output" : last;
}

}  // namespace

std::map<std::string, double> read_summary(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::map<std::string, double> out;
  const Json j = Json::parse(ss.str(), nullptr, /*allow_exceptions=*/false);
  if (!j.is_discarded()) flatten(j, out);
  return out;
}

std::vector<double> observable(const std::vector<Outcome>& o, const std::string& key)
{
  std::vector<double> v(o.size(), NAN);
  for (std::size_t i = 0; i < o.size(); ++i)
    if (o[i].ok) v[i] = o[i].summary.at(key);
  return v;
}

Runner::Runner(const CalibrateOptions& opt, std::string case_file, std::string observable)
    : opt_(opt), case_(std::move(case_file)), observable_(std::move(observable))
{
  jobs_ = opt.jobs > 0 ? opt.jobs : std::max(1, omp_get_max_threads());
  runs_ = (fs::path(opt.out_dir) / "runs").string();
}

std::string Runner::key(const std::vector<std::string>& s)
{
  std::string k;
  for (const auto& x : s) k += x + "\n";
  return k;
}

bool Runner::spawn(const std::vector<std::string>& sets, const std::string& dir, pid_t* pid) const
{
  const ChildRunArgv argv(opt_.exe, case_, dir, 1, sets);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = dir + "/log.txt";
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  const int rc = posix_spawn(pid, opt_.exe.c_str(), &fa, nullptr, argv.argv(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0;
}

Outcome Runner::collect(int status, const std::string& dir) const
{
  Outcome o;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    o.summary = read_summary(dir + "/summary.json");
    const auto v = o.summary.find(observable_);
    o.ok = v != o.summary.end() && std::isfinite(v->second);
    if (!o.ok) o.error = "summary.json has no finite '" + observable_ + "'";
  } else {
    o.error = (WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) + ": "
                                   : "exit code " + std::to_string(WEXITSTATUS(status)) + ": ") +
              last_line(dir + "/log.txt");
  }
  return o;
}

std::vector<Outcome> Runner::run(const std::vector<std::vector<std::string>>& sets,
                                 const std::string& label, const std::string& tag)
{
  std::vector<Outcome> out(sets.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const auto it = memo_.find(key(sets[i]));
    if (it != memo_.end() && tag != "before") out[i] = it->second;
    else todo.push_back(i);
  }
  const bool keep = opt_.keep_runs || tag == "before" || tag == "after";
  Progress bar("calibrate: " + label, static_cast<double>(todo.size()), !opt_.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0, done = 0;
  auto dir_of = [&](std::size_t i) {
    return (fs::path(runs_) / tag / ("row_" + std::to_string(i + 1))).string();
  };
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < jobs_) {
      const std::size_t i = todo[next++];
      const std::string dir = dir_of(i);
      fs::remove_all(dir);
      fs::create_directories(dir);
      pid_t pid = 0;
      if (!spawn(sets[i], dir, &pid)) {
        out[i].error = "cannot start " + opt_.exe;
        ++done;
        continue;
      }
      running[pid] = i;
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid <= 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t i = it->second;
    running.erase(it);
    const std::string dir = dir_of(i);
    const Outcome o = collect(status, dir);
    memo_[key(sets[i])] = o;
    out[i] = o;
    if (!keep) fs::remove_all(dir);
    ++done;
    ++runs_done_;
    bar.update(static_cast<double>(done));
  }
  bar.finish(std::to_string(todo.size()) + " runs");
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!keep) fs::remove_all(fs::path(runs_) / tag);
  return out;
}

}  // namespace cakeflow::calib
