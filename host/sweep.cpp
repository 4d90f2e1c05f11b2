// host/sweep.cpp -- `cakeflow sweep` (see sweep.hpp; docs/cases.md, Sweeps).
#include "sweep.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "case.hpp"
#include "child_run.hpp"
#include "output.hpp"
#include "preflight.hpp"
#include "progress.hpp"

namespace cakeflow::sweep {
namespace fs = std::filesystem;

Axis parse_axis(const std::string& spec)
{
  const std::string who = "--vary " + spec;
  const auto eq = spec.find('=');
  if (eq == std::string::npos) throw CaseError(who, "", "expected KEY=V1,V2,...");
  Axis a;
  a.key = spec.substr(0, eq);
  if (a.key.empty() || a.key.find_first_of(" \t,") != std::string::npos)
    throw CaseError(who, "", "the key '" + a.key + "' is not a case key (expected KEY=V1,V2,...)");
  const std::string list = spec.substr(eq + 1);
  int depth = 0;
  char quote = 0;
  std::string cur;
  auto push = [&] {
    if (cur.empty()) throw CaseError(who, a.key, "an empty value in the list '" + list + "'");
    a.values.push_back(cur);
    cur.clear();
  };
  for (char ch : list) {
    if (quote) {
      if (ch == quote) quote = 0;
    } else if (ch == '"' || ch == '\'') {
      quote = ch;
    } else if (ch == '[' || ch == '{') {
      ++depth;
    } else if (ch == ']' || ch == '}') {
      --depth;
    } else if (ch == ',' && depth == 0) {
      push();
      continue;
    }
    cur += ch;
  }
  push();
  return a;
}

std::vector<RunSpec> make_table(const std::vector<Axis>& axes, bool zip, int seeds)
{
  std::vector<std::vector<std::string>> points;
  if (zip && !axes.empty()) {
    for (const Axis& a : axes)
      if (a.values.size() != axes[0].values.size())
        throw CaseError("--zip", "",
                        "the lists differ in length: " + axes[0].key + " has " +
                            std::to_string(axes[0].values.size()) + " values, " + a.key + " has " +
                            std::to_string(a.values.size()));
    for (std::size_t i = 0; i < axes[0].values.size(); ++i) {
      std::vector<std::string> p;
      for (const Axis& a : axes) p.push_back(a.values[i]);
      points.push_back(p);
    }
  } else {
    points.push_back({});  // the cross product, the last axis fastest
    for (const Axis& a : axes) {
      std::vector<std::vector<std::string>> next;
      for (const auto& p : points)
        for (const auto& v : a.values) {
          next.push_back(p);
          next.back().push_back(v);
        }
      points = std::move(next);
    }
  }
  std::vector<RunSpec> runs;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int s = 1; s <= std::max(seeds, 1); ++s)
      runs.push_back({i, points[i], seeds > 0 ? s : 0, seeds > 0});
  return runs;
}

std::vector<std::string> overrides(const std::vector<Axis>& axes, const RunSpec& r)
{
  std::vector<std::string> sets;
  for (std::size_t k = 0; k < axes.size(); ++k) sets.push_back(axes[k].key + "=" + r.values[k]);
  if (r.seed_set) sets.push_back("random.seed=" + std::to_string(r.seed));
  return sets;
}

namespace {

void flatten_into(const Json& j, const std::string& prefix,
                  std::vector<std::pair<std::string, Json>>& out)
{
  for (const auto& kv : j.items()) {
    const std::string name = prefix.empty() ? kv.key() : prefix + "." + kv.key();
    const Json& v = kv.value();
    if (v.is_object()) flatten_into(v, name, out);
    else if (v.is_number() || v.is_boolean() || v.is_string()) out.emplace_back(name, v);
  }
}

}  // namespace

std::vector<std::pair<std::string, Json>> flatten_scalars(const Json& j)
{
  std::vector<std::pair<std::string, Json>> out;
  if (j.is_object()) flatten_into(j, "", out);
  return out;
}

MeanSem mean_sem(const std::vector<double>& v)
{
  if (v.empty()) return {NAN, NAN};
  double sum = 0;
  for (double x : v) sum += x;
  const double mean = sum / static_cast<double>(v.size());
  if (v.size() < 2) return {mean, NAN};
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  const double n = static_cast<double>(v.size());
  return {mean, std::sqrt(ss / (n - 1.0)) / std::sqrt(n)};
}

namespace {

// ---- the table, checked ------------------------------------------------------------------------

// What a sweep is: the case file and its text, the axes, zip and seeds (not --jobs/--threads,
// which do not change a result). A rerun into DIR must have the same one.
Json definition(const SweepOptions& opt, const std::vector<Axis>& axes, const std::string& text)
{
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a of the case file's text
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ULL;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  Json d = Json::object();
  d["case"] = fs::weakly_canonical(opt.case_file).string();
  d["case_fnv1a"] = std::string(hex);
  Json v = Json::array();
  for (const Axis& a : axes) v.push_back(Json{{"key", a.key}, {"values", a.values}});
  d["vary"] = v;
  d["zip"] = opt.zip;
  d["seeds"] = opt.seeds;
  return d;
}

std::string read_text(const std::string& path, bool& ok)
{
  std::ifstream in(path, std::ios::binary);
  ok = static_cast<bool>(in);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The point of a run in words: "k1=v1, k2=v2".
std::string point_words(const std::vector<Axis>& axes, const RunSpec& r)
{
  std::string s;
  for (std::size_t k = 0; k < axes.size(); ++k)
    s += (k ? ", " : "") + axes[k].key + "=" + r.values[k];
  return s;
}

// Loads every run's case in-process with its overrides (the path `run --set` takes) and checks its
// memory; fills the seed of runs without --seeds. Throws CaseError naming the key and the value.
void check_runs(const SweepOptions& opt, const std::vector<Axis>& axes, std::vector<RunSpec>& runs)
{
  const double avail = available_memory();
  for (RunSpec& r : runs) {
    try {
      const Case c = load_case(opt.case_file, overrides(axes, r));
      check_memory(c, avail);
      if (!r.seed_set) r.seed = c.seed;
    } catch (const CaseError& e) {
      const std::string msg = e.what();
      // The varied key the message names, else the whole point.
      std::string who = "sweep point " + point_words(axes, r);
      for (std::size_t k = 0; k < axes.size(); ++k)
        if (msg.find(axes[k].key) != std::string::npos) {
          who = "--vary " + axes[k].key + "=" + r.values[k];
          break;
        }
      throw CaseError(who, "", msg);
    }
  }
}

// ---- the runs' records and the CSVs ------------------------------------------------------------

enum class State { Pending, Ok, Failed };
struct Record {
  State state = State::Pending;
  std::string status;
  std::vector<std::pair<std::string, Json>> scalars;
};

std::string csv_field(const std::string& s)
{
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char ch : s) o += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return o + "\"";
}

std::string csv_value(const Json& v)
{
  if (v.is_string()) return csv_field(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_float() && !std::isfinite(v.get<double>())) return "";
  return v.dump();
}

// The shortest text that reads back as `v` (as summary.json writes it), empty for NaN.
std::string csv_number(double v) { return std::isfinite(v) ? Json(v).dump() : std::string(); }

std::string run_name(std::size_t i, std::size_t total)
{
  const int width = std::max<int>(4, static_cast<int>(std::to_string(total).size()));
  std::string s = std::to_string(i + 1);
  return std::string(width - std::min<int>(width, static_cast<int>(s.size())), '0') + s;
}

struct Tables {
  const std::vector<Axis>& axes;
  const std::vector<RunSpec>& runs;
  const std::vector<Record>& rec;
  std::vector<std::string> fixed;  // run, the varied keys, seed, status
};

// The summary columns: every scalar name of the finished (or, numeric_ok, the ok runs' numbers), in
// table order, first seen first; names of the fixed columns are left out.
std::vector<std::string> summary_columns(const Tables& t, bool numeric_ok)
{
  std::vector<std::string> cols;
  std::set<std::string> seen(t.fixed.begin(), t.fixed.end());
  for (const Record& r : t.rec) {
    if (r.state == State::Pending || (numeric_ok && r.state != State::Ok)) continue;
    for (const auto& kv : r.scalars) {
      if (numeric_ok && (!kv.second.is_number() || kv.second.is_boolean())) continue;
      if (seen.insert(kv.first).second) cols.push_back(kv.first);
    }
  }
  return cols;
}

const Json* find_scalar(const Record& r, const std::string& name)
{
  for (const auto& kv : r.scalars)
    if (kv.first == name) return &kv.second;
  return nullptr;
}

std::string runs_csv(const Tables& t)
{
  const std::vector<std::string> cols = summary_columns(t, false);
  std::string s;
  for (std::size_t i = 0; i < t.fixed.size(); ++i) s += (i ? "," : "") + csv_field(t.fixed[i]);
  for (const auto& c : cols) s += "," + csv_field(c);
  s += "\n";
  for (std::size_t i = 0; i < t.runs.size(); ++i) {
    const Record& r = t.rec[i];
    if (r.state == State::Pending) continue;
    s += std::to_string(i + 1);
    for (const auto& v : t.runs[i].values) s += "," + csv_field(v);
    s += "," + std::to_string(t.runs[i].seed) + "," + csv_field(r.status);
    for (const auto& c : cols) {
      const Json* v = find_scalar(r, c);
      s += "," + (v ? csv_value(*v) : std::string());
    }
    s += "\n";
  }
  return s;
}

std::string points_csv(const Tables& t)
{
  const std::vector<std::string> cols = summary_columns(t, true);
  std::string s;
  for (const Axis& a : t.axes) s += csv_field(a.key) + ",";
  s += "n";
  for (const auto& c : cols) s += "," + csv_field(c + "_mean") + "," + csv_field(c + "_sem");
  s += "\n";
  for (std::size_t i = 0; i < t.runs.size();) {
    std::size_t j = i;
    while (j < t.runs.size() && t.runs[j].point == t.runs[i].point) ++j;
    long n = 0;
    for (std::size_t k = i; k < j; ++k) n += t.rec[k].state == State::Ok;
    for (const auto& v : t.runs[i].values) s += csv_field(v) + ",";
    s += std::to_string(n);
    for (const auto& c : cols) {
      std::vector<double> x;
      for (std::size_t k = i; k < j; ++k) {
        const Json* v = t.rec[k].state == State::Ok ? find_scalar(t.rec[k], c) : nullptr;
        if (v && v->is_number()) x.push_back(v->get<double>());
      }
      const MeanSem m = mean_sem(x);
      s += "," + csv_number(m.mean) + "," + csv_number(m.sem);
    }
    s += "\n";
    i = j;
  }
  return s;
}

// A run folder holding a committed summary.json (a commit a kill left half done is completed):
// the run is finished; its scalars go into `r`.
bool read_committed(const std::string& dir, Record& r)
{
  if (!fs::is_directory(dir)) return false;
  try {
    io::finish_commit(dir);
  } catch (const std::exception&) {
    return false;
  }
  bool ok = false;
  const std::string text = read_text((fs::path(dir) / "summary.json").string(), ok);
  if (!ok) return false;
  const Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return false;
  r.state = State::Ok;
  r.status = "ok";
  r.scalars = flatten_scalars(j);
  return true;
}

// ---- the children ------------------------------------------------------------------------------

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int sig) { g_stop = sig; }

// Starts `EXE run CASE --set ... --out DIR --threads T --quiet` (stdout and stderr to DIR/log.txt)
// in a process group of its own (a Ctrl-C reaches the sweep, which stops its children) that dies
// with the sweep. Returns its pid, or -1.
pid_t spawn_run(const SweepOptions& opt, const std::vector<std::string>& sets,
                const std::string& dir, int threads)
{
  const ChildRunArgv argv(opt.exe, opt.case_file, dir, threads, sets);
  const std::string log = (fs::path(dir) / "log.txt").string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // The child: only async-signal-safe calls until exec.
  setpgid(0, 0);
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(127);
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
  }
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  execv(opt.exe.c_str(), argv.argv());
  _exit(127);
}

std::string failed_status(int status)
{
  if (WIFSIGNALED(status)) return "failed (signal " + std::to_string(WTERMSIG(status)) + ")";
  return "failed (exit " + std::to_string(WEXITSTATUS(status)) + ")";
}

// The sweep folder: made, locked against a second sweep into it (the lock goes with the process),
// its definition written or compared. Returns the lock's descriptor. Throws CaseError.
int open_sweep_dir(const SweepOptions& opt, const Json& def)
{
  const std::string who = "--out " + opt.out_dir;
  const fs::path defpath = fs::path(opt.out_dir) / "sweep.json";
  bool have = false;
  const std::string old = read_text(defpath.string(), have);
  if (have) {
    const Json o = Json::parse(old, nullptr, false);
    if (o.is_discarded() || !o.is_object())
      throw CaseError(defpath.string(), "", "not a sweep definition; choose another --out");
    for (const auto& kv : def.items()) {
      if (o.contains(kv.key()) && o[kv.key()] == kv.value()) continue;
      const std::string what = kv.key() == "case_fnv1a"
                                   ? "the case file's text changed since this sweep began"
                                   : kv.key() + " was " +
                                         (o.contains(kv.key()) ? o[kv.key()].dump() : "absent") +
                                         ", now " + kv.value().dump();
      throw CaseError(defpath.string(), "",
                      "this folder holds another sweep (" + what +
                          "); rerun with its arguments to resume it, or choose another --out");
    }
  } else if (fs::exists(opt.out_dir) && !fs::is_empty(opt.out_dir)) {
    throw CaseError(who, "", "holds files but no sweep.json; choose an empty or new folder");
  }
  check_out_dir(opt.out_dir);
  const int fd = open(opt.out_dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0 || flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (fd >= 0) close(fd);
    throw CaseError(who, "", "another sweep is running into this folder");
  }
  if (!have) io::write_text_atomic(defpath.string(), def.dump(2) + "\n");
  fs::create_directories(fs::path(opt.out_dir) / "runs");
  return fd;
}

struct Loop {
  const SweepOptions& opt;
  Tables t;
  std::vector<Record>& rec;
  int threads;

  void write_csvs() const
  {
    io::write_text_atomic((fs::path(opt.out_dir) / "runs.csv").string(), runs_csv(t));
    io::write_text_atomic((fs::path(opt.out_dir) / "points.csv").string(), points_csv(t));
  }
  std::string dir_of(std::size_t i) const
  {
    return (fs::path(opt.out_dir) / "runs" / run_name(i, t.runs.size())).string();
  }
  // A child that ended: its record (a child ended by the sweep's own stop stays pending).
  void collect(std::size_t i, int status)
  {
    Record& r = rec[i];
    const bool exited_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (exited_ok && read_committed(dir_of(i), r)) return;
    if (g_stop && !exited_ok) return;
    r = Record{State::Failed, exited_ok ? "failed (no summary.json)" : failed_status(status), {}};
    bool ok = false;
    const std::string text = read_text((fs::path(dir_of(i)) / "summary.json").string(), ok);
    const Json j = ok ? Json::parse(text, nullptr, false) : Json();
    if (ok && !j.is_discarded()) r.scalars = flatten_scalars(j);
  }
  int run();
};

int Loop::run()
{
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < t.runs.size(); ++i)
    if (!read_committed(dir_of(i), rec[i])) todo.push_back(i);
  write_csvs();
  const std::size_t total = t.runs.size(), skipped = total - todo.size();
  if (skipped > 0 && !opt.quiet)
    std::fprintf(stderr, "cakeflow: sweep: %zu of %zu runs already done in %s, %zu to run\n",
                 skipped, total, opt.out_dir.c_str(), todo.size());
  Progress bar("sweep", static_cast<double>(todo.size()), !opt.quiet);
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0, done = 0, failed = 0;
  bool stopping = false;
  auto words = [&] {
    return std::to_string(skipped + done) + "/" + std::to_string(total) + " runs, " +
           std::to_string(failed) + " failed";
  };
  while ((next < todo.size() && !g_stop) || !running.empty()) {
    while (!g_stop && next < todo.size() && static_cast<int>(running.size()) < opt.jobs) {
      const std::size_t i = todo[next++];
      fs::remove_all(dir_of(i));  // a failed or partial run is redone from nothing
      fs::create_directories(dir_of(i));
      const pid_t pid = spawn_run(opt, overrides(t.axes, t.runs[i]), dir_of(i), threads);
      if (pid < 0) {
        rec[i] = Record{State::Failed, "failed (cannot start " + opt.exe + ")", {}};
        ++done, ++failed;
        continue;
      }
      running[pid] = i;
    }
    if (running.empty()) break;
    if (g_stop && !stopping) {
      for (const auto& kv : running) kill(kv.first, SIGTERM);
      stopping = true;
    }
    // Polled, so that a signal between the checks above and the wait is seen within 20 ms.
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      usleep(20000);
      continue;
    }
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::size_t i = it->second;
    running.erase(it);
    collect(i, status);
    if (rec[i].state == State::Pending) continue;  // ended by the sweep's stop
    ++done;
    failed += rec[i].state == State::Failed;
    write_csvs();
    bar.update(static_cast<double>(done), words());
  }
  if (g_stop) {
    std::fprintf(stderr,
                 "cakeflow: sweep: stopped by signal %d; %s; rerun the same command to resume\n",
                 static_cast<int>(g_stop), words().c_str());
    return 128 + static_cast<int>(g_stop);
  }
  bar.finish(words());
  std::size_t bad = 0;
  for (const Record& r : rec) bad += r.state != State::Ok;
  if (bad > 0) {
    std::fprintf(stderr,
                 "cakeflow: sweep: %zu of %zu runs failed (%s/runs.csv, runs/NNNN/log.txt)\n", bad,
                 total, opt.out_dir.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int run_sweep(const SweepOptions& opt_in)
{
  SweepOptions opt = opt_in;
  opt.jobs = std::max(1, opt.jobs);
  std::vector<Axis> axes;
  std::set<std::string> keys;
  for (const auto& spec : opt.vary) {
    axes.push_back(parse_axis(spec));
    if (!keys.insert(axes.back().key).second)
      throw CaseError("--vary " + spec, axes.back().key, "varied twice");
    if (opt.seeds > 0 && axes.back().key == "random.seed")
      throw CaseError("--vary " + spec, "random.seed",
                      "--seeds sets random.seed = 1..N; vary it or use --seeds, not both");
  }
  std::vector<RunSpec> runs = make_table(axes, opt.zip, opt.seeds);
  bool ok = false;
  const std::string text = read_text(opt.case_file, ok);
  check_runs(opt, axes, runs);  // a missing case file is load_case's CaseError
  const Json def = definition(opt, axes, text);
  const int lock = open_sweep_dir(opt, def);
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = opt.threads > 0 ? opt.threads : std::max(1, static_cast<int>(hw) / opt.jobs);

  std::vector<Record> rec(runs.size());
  Tables t{axes, runs, rec, {"run"}};
  for (const Axis& a : axes) t.fixed.push_back(a.key);
  t.fixed.push_back("seed");
  t.fixed.push_back("status");
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  Loop loop{opt, t, rec, threads};
  int code = 1;
  try {
    code = loop.run();
  } catch (...) {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    close(lock);
    throw;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  close(lock);
  return code;
}

}  // namespace cakeflow::sweep
