// host/calibrate.cpp -- the closed loop of `cakeflow calibrate` (issue 5; see calibrate.hpp).
//
// Virtual experiments are `cakeflow run` child processes (one per row and model, `jobs` at once, one
// OpenMP thread each): the real engine with the template case and the row's overrides, isolated so a
// row that fails to simulate is reported and the loop goes on without it.
#include "calibrate.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "calibrate_stats.hpp"
#include "case.hpp"
#include "json.hpp"
#include "output.hpp"
#include "plot.hpp"
#include "progress.hpp"

extern char** environ;

namespace cakeflow::calib {
namespace fs = std::filesystem;

namespace {

constexpr double kAlpha = 0.05;  // significance level of every test (Bonferroni-corrected over variables)
constexpr int kPermutations = 2000;

std::string fmt(double v, const char* f = "%.6g")
{
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// ---------------------------------------------------------------- reading a child's summary.json
// The flat numeric and boolean keys of a summary.json (what an experiment reports).
std::map<std::string, double> read_summary(const std::string& path)
{
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string t = ss.str();
  std::map<std::string, double> out;
  std::size_t pos = 0;
  while ((pos = t.find('"', pos)) != std::string::npos) {
    const std::size_t end = t.find('"', pos + 1);
    if (end == std::string::npos) break;
    const std::string key = t.substr(pos + 1, end - pos - 1);
    std::size_t v = t.find_first_not_of(" \t\r\n", end + 1);
    if (v == std::string::npos || t[v] != ':') {
      pos = end + 1;
      continue;
    }
    v = t.find_first_not_of(" \t\r\n", v + 1);
    if (v == std::string::npos) break;
    if (t.compare(v, 4, "true") == 0) out[key] = 1.0;
    else if (t.compare(v, 5, "false") == 0) out[key] = 0.0;
    else if (t[v] == '-' || std::isdigit(static_cast<unsigned char>(t[v]))) out[key] = std::strtod(t.c_str() + v, nullptr);
    pos = t[v] == '"' ? t.find('"', v + 1) + 1 : v;
  }
  return out;
}

std::string last_line(const std::string& path)
{
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.empty() ? "no output" : last;
}

// ---------------------------------------------------------------- virtual experiments
struct Outcome {
  bool ok = false;
  std::map<std::string, double> summary;
  std::string error;
};

class Runner {
 public:
  Runner(const CalibrateOptions& opt, std::string case_file, std::string observable)
      : opt_(opt), case_(std::move(case_file)), observable_(std::move(observable))
  {
    jobs_ = opt.jobs > 0 ? opt.jobs : std::max(1, omp_get_max_threads());
    runs_ = (fs::path(opt.out_dir) / "runs").string();
  }
  long runs_done() const { return runs_done_; }
  double seconds() const { return seconds_; }

  // Runs the template with each entry's overrides (memoised by the override list). `tag` names the
  // folder DIR/runs/TAG/row_N; only the tags "before" and "after" are kept unless --keep-runs (the
  // final model's rows are usually memoised from its fit, and then not run again).
  std::vector<Outcome> run(const std::vector<std::vector<std::string>>& sets, const std::string& label,
                           const std::string& tag)
  {
    std::vector<Outcome> out(sets.size());
    std::vector<std::size_t> todo;
    for (std::size_t i = 0; i < sets.size(); ++i) {
      const auto it = memo_.find(key(sets[i]));
      if (it != memo_.end() && tag != "before")
        out[i] = it->second;
      else
        todo.push_back(i);
    }
    const bool keep = opt_.keep_runs || tag == "before" || tag == "after";
    Progress bar("calibrate: " + label, static_cast<double>(todo.size()), !opt_.quiet);
    const auto t0 = std::chrono::steady_clock::now();
    std::map<pid_t, std::size_t> running;
    std::size_t next = 0, done = 0;
    auto dir_of = [&](std::size_t i) { return (fs::path(runs_) / tag / ("row_" + std::to_string(i + 1))).string(); };
    while (next < todo.size() || !running.empty()) {
      while (next < todo.size() && static_cast<int>(running.size()) < jobs_) {
        const std::size_t i = todo[next++];
        const std::string dir = dir_of(i);
        fs::remove_all(dir);
        fs::create_directories(dir);
        std::vector<std::string> args = {opt_.exe, "run", case_, "--out", dir, "--quiet", "--threads", "1"};
        for (const auto& s : sets[i]) {
          args.push_back("--set");
          args.push_back(s);
        }
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        const std::string log = dir + "/log.txt";
        posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&fa, 1, 2);
        pid_t pid = 0;
        const int rc = posix_spawn(&pid, opt_.exe.c_str(), &fa, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&fa);
        if (rc != 0) {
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

 private:
  static std::string key(const std::vector<std::string>& s)
  {
    std::string k;
    for (const auto& x : s) k += x + "\n";
    return k;
  }
  const CalibrateOptions& opt_;
  std::string case_, observable_, runs_;
  int jobs_ = 1;
  long runs_done_ = 0;
  double seconds_ = 0;
  std::map<std::string, Outcome> memo_;
};

// ---------------------------------------------------------------- the model being built
struct Added {
  Effect effect;
  double value = NAN;  // fitted parameter (NaN: none)
};

std::string num(double v)
{
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// Overrides of row i for the model `added` plus, optionally, a candidate at parameter value theta.
std::vector<std::string> model_sets(const Dataset& d, std::size_t i, const std::vector<Added>& added,
                                    const Effect* cand = nullptr, double theta = NAN)
{
  std::vector<std::string> s = d.row_sets(i);
  auto apply = [&](const Effect& e, double v) {
    for (const auto& x : e.sets) s.push_back(x);
    if (!e.length_column.empty()) s.push_back("drag.column_diameter=" + num(d.column(e.length_column)[i]));
    if (!e.params.empty()) s.push_back(e.params[0].key + "=" + num(v));
  };
  for (const auto& a : added) apply(a.effect, a.value);
  if (cand) apply(*cand, theta);
  return s;
}

std::vector<double> observable(const std::vector<Outcome>& o, const std::string& key)
{
  std::vector<double> v(o.size(), NAN);
  for (std::size_t i = 0; i < o.size(); ++i)
    if (o[i].ok) v[i] = o[i].summary.at(key);
  return v;
}

// ---------------------------------------------------------------- variables the residual may follow
struct Variable {
  std::string name, origin;  // origin: input | extra | group
  std::vector<double> v;
};

std::vector<Variable> variables(const Dataset& d, const std::vector<Outcome>& base, const std::vector<bool>& use)
{
  std::vector<Variable> vars;
  for (const auto& [col, key] : d.mapping) vars.push_back({col, "input (" + key + ")", d.column(col)});
  for (const auto& col : d.extra) vars.push_back({col, "extra variable", d.column(col)});
  // Dimensionless groups the engine can form for the experiment, per row.
  const std::size_t n = d.rows();
  std::map<std::string, std::vector<double>> g;
  auto put = [&](const std::string& name, std::size_t i, double v) {
    auto& x = g[name];
    if (x.empty()) x.assign(n, NAN);
    x[i] = v;
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!use[i]) continue;
    const Case c = load_case(d.case_file, d.row_sets(i));
    const SpeciesSpec* sp = &c.species.front();
    for (const auto& s : c.species)
      if (s.diameter > sp->diameter) sp = &s;
    const double dp = sp->diameter, rhop = sp->density;
    const double rhof = c.fluid.enabled ? c.fluid.density : 0.0, mu = c.fluid.viscosity;
    const double gmag = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] + c.domain.gravity[1] * c.domain.gravity[1] + c.domain.gravity[2] * c.domain.gravity[2]);
    const auto& s = base[i].summary;
    auto get = [&](const char* k) { const auto it = s.find(k); return it == s.end() ? NAN : it->second; };
    put("d", i, dp);
    if (d.experiment == "collision") {
      put("St", i, get("stokes_number"));                 // Eq. 3.1 at the measured impact speed
      put("impact_velocity", i, get("impact_velocity"));
    } else if (d.experiment == "settling") {
      const double u = get("terminal_velocity");
      if (c.fluid.enabled) {
        put("Re_p", i, rhof * u * dp / mu);
        put("Ar", i, gmag * dp * dp * dp * rhof * (rhop - rhof) / (mu * mu));
      }
      if (c.domain.cell_size > 0) put("h/d_p", i, c.domain.cell_size / dp);
      for (const auto& col : d.extra) {
        const double D = d.column(col)[i];
        if (D > 1.5 * dp && D < 10.0) put("d/" + col, i, dp / D);
      }
    } else if (d.experiment == "packing" || d.experiment == "consolidation") {
      // Eq. 4.4 at W_a = 1 mJ/m^2: E* = E / (2 (1 - nu^2)), R* = R / 2 for two equal spheres.
      const double E = sp->youngs_modulus / (2.0 * (1.0 - sp->poisson_ratio * sp->poisson_ratio));
      const double R = 0.25 * dp, W = 1e-3;
      put("Cn_1mJ", i, 0.211 / ((rhop - rhof) * gmag) * std::cbrt(std::pow(W, 5) / (E * E * std::pow(R, 8))));
    } else if (d.experiment == "fixed_bed") {
      put("Re_p", i, rhof * std::fabs(c.fluid.inlet_velocity) * dp / mu);
      put("eps", i, get("void_fraction_bulk"));
    } else if (d.experiment == "suspension") {
      put("eps", i, get("void_fraction"));
      put("Re_t", i, get("terminal_reynolds_number"));
    }
  }
  for (auto& [name, v] : g) {
    bool dup = false, clash = false;
    for (const auto& x : vars) {
      dup = dup || x.v == v;
      clash = clash || x.name == name;
    }
    // A group the data also carries as a column keeps both: the column is measured, the group the model's.
    if (!dup) vars.push_back({clash ? name + " (model)" : name, "group", v});
  }
  return vars;
}

// ---------------------------------------------------------------- analysis of a residual
struct Analysis {
  Metrics m;
  std::vector<double> r;        // model - measured (NaN where the row is not used)
  double sigma_scalar = NAN;    // the noise level used when none is declared
  std::string sigma_source;
  double chi2 = NAN, chi2_p = NAN;
  double bias_z = 0, bias_p = 1;
  std::vector<Structure> st;    // sorted by p_value
  bool noise_consistent = false;
};

template <class T>
std::vector<T> pick(const std::vector<T>& v, const std::vector<std::size_t>& idx)
{
  std::vector<T> o;
  for (auto i : idx) o.push_back(v[i]);
  return o;
}

Analysis analyse(const Dataset& d, const std::vector<double>& pred, const std::vector<bool>& use,
                 const std::vector<Variable>& vars, int k_params, std::uint32_t seed)
{
  Analysis a;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < d.rows(); ++i)
    if (use[i] && std::isfinite(pred[i])) idx.push_back(i);
  a.r.assign(d.rows(), NAN);
  for (auto i : idx) a.r[i] = pred[i] - d.y[i];
  a.m = metrics(pick(d.y, idx), pick(pred, idx));
  const std::size_t n = idx.size();
  const std::vector<double> r = pick(a.r, idx);
  std::vector<double> sig;
  if (!d.sigma.empty()) {
    sig = pick(d.sigma, idx);
    a.sigma_source = "declared (" + d.uncertainty_column + ")";
  } else {
    // Replicates: rows with identical inputs and extras; pooled within-group variance of y.
    std::map<std::vector<double>, std::vector<double>> groups;
    for (auto i : idx) {
      std::vector<double> key;
      for (const auto& [col, k] : d.mapping) key.push_back(d.column(col)[i]);
      for (const auto& col : d.extra) key.push_back(d.column(col)[i]);
      groups[key].push_back(d.y[i]);
    }
    double ss = 0;
    long dof = 0;
    for (const auto& [k, ys] : groups) {
      if (ys.size() < 2) continue;
      const double mean = std::accumulate(ys.begin(), ys.end(), 0.0) / ys.size();
      for (double y : ys) ss += (y - mean) * (y - mean);
      dof += static_cast<long>(ys.size()) - 1;
    }
    if (dof >= 3) {
      a.sigma_scalar = std::sqrt(ss / dof);
      a.sigma_source = "replicates (" + std::to_string(dof) + " degrees of freedom)";
    } else {
      // Residual scatter: successive differences along the variable the residual follows most.
      std::vector<double> w1(n, 1.0);
      double best = -1;
      const std::vector<double>* order = nullptr;
      for (const auto& v : vars) {
        const double ef = smooth_explained_fraction(pick(v.v, idx), r, w1);
        if (ef > best) {
          best = ef;
          order = &v.v;
        }
      }
      a.sigma_scalar = order ? successive_difference_sigma(r, pick(*order, idx)) : NAN;
      a.sigma_source = "residual scatter (successive differences)";
    }
    sig.assign(n, a.sigma_scalar > 0 ? a.sigma_scalar : 1.0);
  }
  std::vector<double> w(n);
  double chi2 = 0, swr = 0, sw = 0;
  for (std::size_t j = 0; j < n; ++j) {
    w[j] = 1.0 / (sig[j] * sig[j]);
    chi2 += r[j] * r[j] * w[j];
    swr += w[j] * r[j];
    sw += w[j];
  }
  // Chi-square against the noise only where the noise is known independently of these residuals.
  if (!d.sigma.empty() || a.sigma_source.rfind("replicates", 0) == 0) {
    a.chi2 = chi2;
    a.chi2_p = chi2_sf(chi2, std::max(1.0, static_cast<double>(n) - k_params));
  }
  // Mean offset: weighted mean residual over its standard error.
  a.bias_z = sw > 0 ? (swr / sw) * std::sqrt(sw) : 0.0;
  a.bias_p = normal_two_sided(a.bias_z);
  std::uint32_t s = seed;
  for (const auto& v : vars) a.st.push_back(structure_test(v.name, pick(v.v, idx), r, w, kPermutations, ++s));
  std::stable_sort(a.st.begin(), a.st.end(), [](const Structure& x, const Structure& y) {
    return x.p_value < y.p_value || (x.p_value == y.p_value && x.explained_fraction > y.explained_fraction);
  });
  const double m = static_cast<double>(vars.size() + 1);  // Bonferroni over variables + offset
  bool any = a.bias_p * m < kAlpha;
  for (const auto& x : a.st) any = any || x.p_value * m < kAlpha;
  a.noise_consistent = !any && !(std::isfinite(a.chi2_p) && a.chi2_p < kAlpha);
  return a;
}

bool significant(const Analysis& a, const Structure& s, std::size_t n_vars)
{
  (void)a;
  return s.p_value * (n_vars + 1) < kAlpha;
}

// BIC of a model with k free parameters: chi2 + k ln n with a known sigma, else n ln(RSS/n) + k ln n.
double bic(const Dataset& d, const std::vector<double>& pred, const std::vector<bool>& use, int k, double sigma_scalar)
{
  double chi2 = 0, rss = 0;
  long n = 0;
  for (std::size_t i = 0; i < d.rows(); ++i) {
    if (!use[i] || !std::isfinite(pred[i])) continue;
    const double r = pred[i] - d.y[i];
    const double s = d.sigma.empty() ? sigma_scalar : d.sigma[i];
    chi2 += r * r / (s * s);
    rss += r * r;
    ++n;
  }
  if (n == 0) return INFINITY;
  const bool known = !d.sigma.empty() || std::isfinite(sigma_scalar);
  return (known ? chi2 : n * std::log(std::max(rss, 1e-300) / n)) + k * std::log(static_cast<double>(n));
}

// ---------------------------------------------------------------- fitting one candidate
struct Candidate {
  Effect effect;
  double score = 0;           // how much of the residual structure its variables explain
  std::string because;        // which variable
  bool evaluated = false, accepted = false;
  std::string verdict;
  double theta = NAN, sigma_theta = NAN, lo95 = NAN, hi95 = NAN;
  bool bounded = true;
  std::vector<Outcome> runs;  // all rows at theta (full-data fit)
  std::vector<double> pred, heldout_pred;
  Metrics m;
  double heldout_rmse = NAN, bic = NAN;
  std::vector<std::size_t> failed;
};

double to_u(const EffectParam& p, double theta) { return p.log ? std::log10(theta) : theta; }
double to_theta(const EffectParam& p, double u) { return p.log ? std::pow(10.0, u) : u; }

// Weighted chi-square of rows `rows` at parameter u from the per-row interpolants.
struct Surface {
  std::vector<double> u;                  // grid, increasing
  std::vector<std::vector<double>> pred;  // pred[row][grid]
  double eval(std::size_t row, double t) const { return pchip(u, pred[row], t); }
};

struct FitResult {
  double u = NAN, chi2 = NAN;
  std::vector<double> grid_u, grid_chi2;
};

FitResult fit_rows(const Dataset& d, const Surface& s, const std::vector<std::size_t>& rows, double w_scalar)
{
  FitResult f;
  const double lo = s.u.front(), hi = s.u.back();
  const int N = 600;
  auto chi2 = [&](double t) {
    double c = 0;
    for (auto i : rows) {
      const double r = s.eval(i, t) - d.y[i];
      const double sg = d.sigma.empty() ? w_scalar : d.sigma[i];
      c += r * r / (sg * sg);
    }
    return c;
  };
  int best = 0;
  for (int k = 0; k <= N; ++k) {
    const double t = lo + (hi - lo) * k / N;
    f.grid_u.push_back(t);
    f.grid_chi2.push_back(chi2(t));
    if (f.grid_chi2[k] < f.grid_chi2[best]) best = k;
  }
  // Golden-section refinement inside the neighbouring grid cells.
  double a = f.grid_u[std::max(0, best - 1)], b = f.grid_u[std::min(N, best + 1)];
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - gr * (b - a), e = a + gr * (b - a);
  double fc = chi2(c), fe = chi2(e);
  for (int it = 0; it < 60; ++it) {
    if (fc < fe) {
      b = e;
      e = c;
      fe = fc;
      c = b - gr * (b - a);
      fc = chi2(c);
    } else {
      a = c;
      c = e;
      fc = fe;
      e = a + gr * (b - a);
      fe = chi2(e);
    }
  }
  f.u = 0.5 * (a + b);
  f.chi2 = chi2(f.u);
  if (f.grid_chi2[best] < f.chi2) {
    f.u = f.grid_u[best];
    f.chi2 = f.grid_chi2[best];
  }
  return f;
}

}  // namespace

namespace {

struct Loop {
  const CalibrateOptions& opt;
  const Dataset& d;
  Runner& runner;
  std::vector<bool> use;
  std::vector<Variable> vars;
  std::vector<std::size_t> fold;  // fold of each row
  int k_folds = 0;

  std::vector<std::size_t> used_rows() const
  {
    std::vector<std::size_t> r;
    for (std::size_t i = 0; i < d.rows(); ++i)
      if (use[i]) r.push_back(i);
    return r;
  }

  std::vector<std::vector<std::string>> sets_all(const std::vector<Added>& added, const Effect* e, double theta) const
  {
    std::vector<std::vector<std::string>> s;
    for (std::size_t i = 0; i < d.rows(); ++i) s.push_back(model_sets(d, i, added, e, theta));
    return s;
  }

  // Runs only the used rows (others get an empty outcome).
  std::vector<Outcome> run_rows(const std::vector<std::vector<std::string>>& sets, const std::vector<std::size_t>& rows,
                                const std::string& label, const std::string& tag)
  {
    std::vector<std::vector<std::string>> sub;
    for (auto i : rows) sub.push_back(sets[i]);
    const auto o = runner.run(sub, label, tag);
    std::vector<Outcome> out(d.rows());
    for (std::size_t j = 0; j < rows.size(); ++j) out[rows[j]] = o[j];
    return out;
  }

  void evaluate(Candidate& c, const std::vector<Added>& added, int k_model, double sigma_scalar)
  {
    c.evaluated = true;
    const std::vector<std::size_t> rows = used_rows();
    const double w_scalar = std::isfinite(sigma_scalar) && sigma_scalar > 0 ? sigma_scalar : 1.0;
    if (c.effect.params.empty()) {
      c.runs = run_rows(sets_all(added, &c.effect, NAN), rows, c.effect.name, "cand_" + c.effect.name);
      c.pred = observable(c.runs, d.observable);
      c.heldout_pred = c.pred;  // nothing is fitted: the held-out prediction is the prediction
    } else {
      const EffectParam& p = c.effect.params[0];
      const double ulo = to_u(p, p.lo), uhi = to_u(p, p.hi);
      // Coarse grid of real runs, then a finer one around its best point.
      std::map<double, std::vector<Outcome>> grid;
      auto run_at = [&](double u, const std::string& what) {
        if (grid.count(u)) return;
        grid[u] = run_rows(sets_all(added, &c.effect, to_theta(p, u)), rows,
                           c.effect.name + " " + p.key + "=" + fmt(to_theta(p, u), "%.3g") + what, "grid_" + c.effect.name);
      };
      const int G = 5;
      for (int g = 0; g < G; ++g) run_at(ulo + (uhi - ulo) * g / (G - 1), "");
      auto chi2_at = [&](const std::vector<Outcome>& o) -> double {
        double s = 0;
        for (auto i : rows) {
          if (!o[i].ok) return INFINITY;
          const double r = o[i].summary.at(d.observable) - d.y[i];
          const double sg = d.sigma.empty() ? w_scalar : d.sigma[i];
          s += r * r / (sg * sg);
        }
        return s;
      };
      double ubest = ulo, cbest = INFINITY;
      for (const auto& [u, o] : grid)
        if (chi2_at(o) < cbest) {
          cbest = chi2_at(o);
          ubest = u;
        }
      const double du = (uhi - ulo) / (G - 1);
      for (double f : {-0.5, 0.5}) {
        const double u = std::clamp(ubest + f * du, ulo, uhi);
        run_at(u, " (refine)");
      }
      // Rows that failed anywhere on the grid are left out of this candidate's fit.
      Surface s;
      for (const auto& [u, o] : grid) s.u.push_back(u);
      s.pred.assign(d.rows(), {});
      std::vector<std::size_t> ok_rows;
      for (auto i : rows) {
        bool ok = true;
        for (const auto& [u, o] : grid) {
          ok = ok && o[i].ok;
          if (o[i].ok) s.pred[i].push_back(o[i].summary.at(d.observable));
        }
        if (ok) ok_rows.push_back(i);
        else c.failed.push_back(i);
      }
      if (ok_rows.size() < 2) {
        c.verdict = "rejected: fewer than 2 rows simulate with this effect";
        return;
      }
      const FitResult full = fit_rows(d, s, ok_rows, w_scalar);
      c.theta = to_theta(p, full.u);
      // Uncertainty from delta chi2 = 1 (68 %) and 4 (95 %), with chi2 scaled by the reduced chi2
      // when the fit is worse than the noise (or the noise is only estimated).
      const double dof = std::max(1.0, static_cast<double>(ok_rows.size()) - (k_model + 1));
      const double scale = d.sigma.empty() && !std::isfinite(sigma_scalar) ? full.chi2 / dof
                                                                               : std::max(1.0, full.chi2 / dof);
      auto crossing = [&](double delta, int dir) {
        const auto& gu = full.grid_u;
        const auto& gc = full.grid_chi2;
        int k = static_cast<int>(std::lower_bound(gu.begin(), gu.end(), full.u) - gu.begin());
        k = std::clamp(k, 0, static_cast<int>(gu.size()) - 1);
        for (int j = k; j >= 0 && j < static_cast<int>(gu.size()); j += dir)
          if ((gc[j] - full.chi2) / scale > delta) return std::make_pair(gu[j], true);
        return std::make_pair(dir < 0 ? gu.front() : gu.back(), false);
      };
      const auto l1 = crossing(1.0, -1), h1 = crossing(1.0, +1);
      const auto l4 = crossing(4.0, -1), h4 = crossing(4.0, +1);
      c.bounded = l4.second && h4.second;
      c.sigma_theta = 0.5 * (to_theta(p, h1.first) - to_theta(p, l1.first));
      c.lo95 = to_theta(p, l4.first);
      c.hi95 = to_theta(p, h4.first);
      // Real runs at the fitted value.
      c.runs = run_rows(sets_all(added, &c.effect, c.theta), rows, c.effect.name + " at the fit", "fit_" + c.effect.name);
      c.pred = observable(c.runs, d.observable);
      // k-fold cross-validation: fit on the other folds, run the held-out rows at that value.
      std::vector<double> theta_of(d.rows(), NAN);
      for (int f = 0; f < k_folds; ++f) {
        std::vector<std::size_t> train;
        for (auto i : ok_rows)
          if (static_cast<int>(fold[i]) != f) train.push_back(i);
        const FitResult ff = fit_rows(d, s, train, w_scalar);
        for (auto i : rows)
          if (static_cast<int>(fold[i]) == f) theta_of[i] = to_theta(p, ff.u);
      }
      std::vector<std::vector<std::string>> hs(d.rows());
      for (auto i : rows) hs[i] = model_sets(d, i, added, &c.effect, theta_of[i]);
      c.heldout_pred = observable(run_rows(hs, rows, c.effect.name + " held-out folds", "cv_" + c.effect.name), d.observable);
    }
    std::vector<std::size_t> ok;
    for (auto i : rows)
      if (std::isfinite(c.pred[i]) && std::isfinite(c.heldout_pred[i])) ok.push_back(i);
    c.m = metrics(pick(d.y, ok), pick(c.pred, ok));
    c.heldout_rmse = metrics(pick(d.y, ok), pick(c.heldout_pred, ok)).rmse;
    c.bic = bic(d, c.pred, use, k_model + static_cast<int>(c.effect.params.size()), sigma_scalar);
    for (auto i : rows)
      if (!std::isfinite(c.pred[i]) && std::find(c.failed.begin(), c.failed.end(), i) == c.failed.end())
        c.failed.push_back(i);
  }
};

JsonObject metrics_json(const Metrics& m, double heldout)
{
  JsonObject o;
  o.set("rmse", m.rmse).set("mape", m.mape).set("bias", m.bias).set("max_abs", m.max_abs).set("heldout_rmse", heldout);
  o.set("n", m.n);
  return o;
}

JsonObject structure_json(const Structure& s, const std::vector<Variable>& vars, std::size_t n_vars)
{
  JsonObject o;
  o.set("variable", s.variable).set("statistic", s.statistic).set("p_value", s.p_value);
  o.set("explained_fraction", s.explained_fraction).set("rank_p_value", s.rank_p_value);
  o.set("significant", s.p_value * (n_vars + 1) < kAlpha);
  for (const auto& v : vars)
    if (v.name == s.variable) o.set("origin", v.origin);
  return o;
}

const Variable* find_var(const std::vector<Variable>& vars, const std::string& name)
{
  for (const auto& v : vars)
    if (v.name == name) return &v;
  return nullptr;
}

void residual_plot(const std::string& path, const std::string& title, const Variable* x, const Dataset& d,
                   const std::vector<double>& r, const std::vector<double>& sigma, bool logx)
{
  plot::Figure f;
  f.title = title;
  f.xlabel = x ? x->name : "row";
  f.ylabel = "model - measured (" + d.observable + ")";
  f.zero_line = true;
  f.logx = logx;
  plot::Series s;
  s.label = "residual";
  for (std::size_t i = 0; i < d.rows(); ++i) {
    if (!std::isfinite(r[i])) continue;
    s.x.push_back(x ? x->v[i] : static_cast<double>(i + 1));
    s.y.push_back(r[i]);
    if (!sigma.empty()) s.yerr.push_back(sigma[i]);
  }
  if (!sigma.empty() && s.yerr.size() != s.y.size()) s.yerr.clear();
  f.series.push_back(s);
  plot::write_png(f, path);
}

}  // namespace

int calibrate(const CalibrateOptions& opt, CalibrationResult* result)
{
  const Dataset d = load_dataset(opt.data, opt.meta);
  fs::create_directories(opt.out_dir);
  Runner runner(opt, d.case_file, d.observable);
  const std::size_t n = d.rows();
  if (!opt.quiet)
    std::fprintf(stderr, "cakeflow calibrate: %s, %zu rows of %s (%s), template %s\n", d.name.c_str(), n,
                 d.observable.c_str(), d.experiment.c_str(), d.case_file.c_str());

  // ---- the starting model: the template with each row's overrides
  std::vector<Added> added;
  std::vector<std::vector<std::string>> s0;
  for (std::size_t i = 0; i < n; ++i) s0.push_back(model_sets(d, i, added));
  const std::vector<Outcome> base = runner.run(s0, "starting model", "before");
  std::vector<bool> use(n);
  std::vector<JsonObject> failed_rows;
  for (std::size_t i = 0; i < n; ++i) {
    use[i] = base[i].ok;
    if (!base[i].ok) {
      JsonObject f;
      f.set("row", static_cast<long>(i + 1)).set("stage", "starting model").set("error", base[i].error);
      failed_rows.push_back(f);
      std::fprintf(stderr, "cakeflow calibrate: row %zu failed to simulate: %s\n", i + 1, base[i].error.c_str());
    }
  }
  const long n_used = std::count(use.begin(), use.end(), true);
  if (n_used < 2) {
    std::fprintf(stderr, "cakeflow calibrate: only %ld of %zu rows simulate; nothing to calibrate\n", n_used, n);
    return 1;
  }
  Loop loop{opt, d, runner, use, {}, std::vector<std::size_t>(n, 0), 0};
  loop.vars = variables(d, base, use);
  loop.k_folds = static_cast<int>(std::min<long>(opt.folds, n_used));
  {
    std::vector<std::size_t> idx = loop.used_rows();
    std::minstd_rand gen(static_cast<std::uint32_t>(opt.seed));
    std::shuffle(idx.begin(), idx.end(), gen);
    for (std::size_t j = 0; j < idx.size(); ++j) loop.fold[idx[j]] = j % loop.k_folds;
  }
  const std::size_t nv = loop.vars.size();

  std::vector<double> pred = observable(base, d.observable);
  const std::vector<double> pred_before = pred;
  Analysis a = analyse(d, pred, use, loop.vars, 0, static_cast<std::uint32_t>(opt.seed));
  const Analysis a_before = a;
  // The noise level used for fitting and BIC when none is declared: fixed at the start.
  const double sigma_scalar = d.sigma.empty() ? a.sigma_scalar : NAN;
  double heldout = a.m.rmse;  // nothing fitted yet: held-out error = error
  const double heldout_before = heldout;
  double cur_bic = bic(d, pred, use, 0, sigma_scalar);
  int k_model = 0;
  std::vector<JsonObject> iterations;
  std::vector<JsonObject> effects_added;
  std::vector<std::string> groups;
  std::vector<Outcome> cur_runs = base;
  std::vector<std::array<double, 3>> fitted_uncertainty;  // sigma, lo95, hi95 of each added effect

  for (int it = 0; it < opt.max_effects; ++it) {
    JsonObject iter;
    iter.set("iteration", static_cast<long>(it + 1)).set("rmse", a.m.rmse).set("heldout_rmse", heldout);
    iter.set("chi2", a.chi2).set("chi2_p_value", a.chi2_p).set("offset_z", a.bias_z).set("offset_p_value", a.bias_p);
    if (a.noise_consistent) {
      iter.set("decision", "residual consistent with noise: stop");
      iterations.push_back(iter);
      break;
    }
    // Rank the candidates by the structure their variables explain.
    const Case cur_case = load_case(d.case_file, model_sets(d, loop.used_rows().front(), added));
    CaseView view;
    view.fluid = cur_case.fluid.enabled;
    view.lubrication = cur_case.lubrication.enabled;
    view.adhesion = cur_case.interaction.work_of_adhesion > 0;
    view.drag_model = name_of(cur_case.drag.model);
    view.restitution_model = name_of(cur_case.interaction.restitution_model);
    for (const auto& sp : cur_case.species) view.diameter = std::max(view.diameter, sp.diameter);
    std::vector<Candidate> cands;
    for (const Effect& e : effect_library(d, view, groups)) {
      Candidate c;
      c.effect = e;
      for (const auto& s : a.st)
        for (const auto& v : e.acts_through)
          if (s.variable == v && s.p_value < 0.2 && s.explained_fraction > c.score) {
            c.score = s.explained_fraction;
            c.because = v;
          }
      if (e.uniform && a.bias_p * (nv + 1) < kAlpha && c.score < 0.5) {
        c.score = std::max(c.score, 0.5);
        c.because = "(mean offset)";
      }
      cands.push_back(c);
    }
    const bool chi2_rejects = std::isfinite(a.chi2_p) && a.chi2_p < kAlpha;
    std::stable_sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
    int tried = 0;
    for (auto& c : cands) {
      if (tried >= 4) break;
      if (c.score <= 0 && !chi2_rejects) continue;
      loop.evaluate(c, added, k_model, sigma_scalar);
      ++tried;
    }
    Candidate* best = nullptr;
    for (auto& c : cands)
      if (c.evaluated && std::isfinite(c.heldout_rmse) && (!best || c.heldout_rmse < best->heldout_rmse)) best = &c;
    std::vector<JsonObject> cj;
    for (auto& c : cands) {
      JsonObject o;
      o.set("name", c.effect.name).set("score", c.score).set("because", c.because).set("evaluated", c.evaluated);
      if (c.evaluated) {
        if (!c.effect.params.empty()) o.set(c.effect.params[0].key, c.theta);
        o.set("rmse", c.m.rmse).set("heldout_rmse", c.heldout_rmse).set("bic_change", c.bic - cur_bic);
        if (c.verdict.empty()) {
          const bool better_heldout = c.heldout_rmse < heldout;
          const bool better_bic = c.bic < cur_bic - 2.0;
          if (&c == best && better_heldout && better_bic) c.verdict = "added";
          else if (!better_heldout) c.verdict = "rejected: held-out error " + fmt(c.heldout_rmse) + " not below " + fmt(heldout);
          else if (!better_bic) c.verdict = "rejected: BIC does not improve by 2 (" + fmt(c.bic - cur_bic) + ")";
          else c.verdict = "rejected: another candidate has the lower held-out error";
        }
        o.set("verdict", c.verdict);
      }
      cj.push_back(o);
    }
    iter.set("candidates", cj);
    if (!best || best->verdict != "added") {
      iter.set("decision", tried == 0 ? "no candidate effect acts through the structured variables: stop"
                                      : "no candidate improves the held-out error and BIC: stop");
      iterations.push_back(iter);
      break;
    }
    // Add it.
    Added ad{best->effect, best->effect.params.empty() ? NAN : best->theta};
    added.push_back(ad);
    fitted_uncertainty.push_back({best->sigma_theta, best->lo95, best->hi95});
    groups.push_back(best->effect.group);
    k_model += static_cast<int>(best->effect.params.size());
    pred = best->pred;
    cur_runs = best->runs;
    heldout = best->heldout_rmse;
    cur_bic = best->bic;
    for (auto i : best->failed) {
      use[i] = false;
      JsonObject f;
      f.set("row", static_cast<long>(i + 1)).set("stage", "with " + best->effect.name).set("error", "did not simulate");
      failed_rows.push_back(f);
    }
    loop.use = use;
    JsonObject e;
    e.set("name", best->effect.name).set("description", best->effect.description);
    JsonObject params, unc, iv;
    if (!best->effect.params.empty()) {
      const auto& p = best->effect.params[0];
      params.set(p.key, best->theta);
      unc.set(p.key, best->sigma_theta);
      iv.set(p.key, std::vector<double>{best->lo95, best->hi95});
      e.set("parameters", params).set("uncertainty", unc).set("interval_95", iv).set("unit", p.unit);
      e.set("interval_within_range", best->bounded);
    } else {
      e.set("parameters", params);
    }
    e.set("switches", best->effect.sets);
    if (!best->effect.length_column.empty()) e.set("column_diameter_from", best->effect.length_column);
    e.set("acts_through", best->effect.acts_through).set("because", best->because);
    e.set("heldout_rmse", best->heldout_rmse).set("rmse", best->m.rmse);
    effects_added.push_back(e);
    iter.set("decision", "added " + best->effect.name);
    iterations.push_back(iter);
    if (!opt.quiet) std::fprintf(stderr, "cakeflow calibrate: added %s (held-out RMSE %s)\n", best->effect.name.c_str(), fmt(heldout).c_str());
    a = analyse(d, pred, use, loop.vars, k_model, static_cast<std::uint32_t>(opt.seed) + 7919u * (it + 1));
  }

  // ---- the final model, run and kept under DIR/runs/after
  if (!added.empty()) {
    std::vector<std::vector<std::string>> sf;
    for (std::size_t i = 0; i < n; ++i) sf.push_back(model_sets(d, i, added));
    const auto fin = loop.run_rows(sf, loop.used_rows(), "final model", "after");
    pred = observable(fin, d.observable);
    a = analyse(d, pred, use, loop.vars, k_model, static_cast<std::uint32_t>(opt.seed) + 104729u);
  }

  // ---- what is left unexplained
  std::vector<JsonObject> unexplained;
  for (const auto& s : a.st) {
    if (!significant(a, s, nv)) continue;
    // Size of the unexplained error: the rms of the smooth fit's part of the residual.
    double var = 0;
    long cnt = 0;
    double mean = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(a.r[i])) { mean += a.r[i]; ++cnt; }
    mean /= std::max(1L, cnt);
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(a.r[i])) var += (a.r[i] - mean) * (a.r[i] - mean);
    var /= std::max(1L, cnt);
    JsonObject u = structure_json(s, loop.vars, nv);
    u.set("unexplained_rmse", std::sqrt(s.explained_fraction * var));
    unexplained.push_back(u);
  }
  if (a.bias_p * (nv + 1) < kAlpha) {
    JsonObject u;
    u.set("variable", "(mean offset)").set("statistic", a.bias_z).set("p_value", a.bias_p);
    u.set("unexplained_rmse", std::fabs(a.m.bias));
    unexplained.push_back(u);
  }

  // ---- report.json
  JsonObject rep;
  rep.set("dataset", d.name).set("data_file", d.csv).set("meta_file", d.meta).set("case", d.case_file);
  rep.set("experiment", d.experiment).set("n_points", static_cast<long>(n)).set("n_used", static_cast<long>(std::count(use.begin(), use.end(), true)));
  rep.set("observable", d.observable).set("residual_definition", "model - measured");
  rep.set("noise", JsonObject().set("source", a_before.sigma_source).set("sigma", d.sigma.empty() ? sigma_scalar : NAN));
  rep.set("before", metrics_json(a_before.m, heldout_before).set("chi2", a_before.chi2).set("chi2_p_value", a_before.chi2_p));
  std::vector<JsonObject> st;
  for (const auto& s : a_before.st) st.push_back(structure_json(s, loop.vars, nv));
  {
    JsonObject o;
    o.set("variable", "(mean offset)").set("statistic", a_before.bias_z).set("p_value", a_before.bias_p);
    o.set("explained_fraction", 0.0).set("significant", a_before.bias_p * (nv + 1) < kAlpha);
    st.push_back(o);
  }
  rep.set("residual_structure", st);
  rep.set("effects_added", effects_added);
  rep.set("after", metrics_json(a.m, heldout).set("chi2", a.chi2).set("chi2_p_value", a.chi2_p));
  std::vector<JsonObject> after_st;
  for (const auto& s : a.st) after_st.push_back(structure_json(s, loop.vars, nv));
  rep.set("residual_structure_after", after_st);
  rep.set("unexplained", unexplained);
  std::vector<JsonObject> rows_json;
  for (std::size_t i = 0; i < n; ++i) {
    JsonObject o;
    o.set("row", static_cast<long>(i + 1)).set("measured", d.y[i]).set("before", pred_before[i]);
    o.set("after", use[i] ? pred[i] : NAN).set("used", static_cast<bool>(use[i]));
    rows_json.push_back(o);
  }
  rep.set("rows", rows_json);
  rep.set("consistent_with_noise", a.noise_consistent);
  rep.set("iterations", iterations);
  rep.set("failed_rows", failed_rows);
  rep.set("folds", static_cast<long>(loop.k_folds)).set("significance", kAlpha).set("permutations", static_cast<long>(kPermutations));
  rep.set("simulations", runner.runs_done()).set("simulation_wall_time", runner.seconds());
  io::write_text_atomic((fs::path(opt.out_dir) / "report.json").string(), rep.dump());
  if (result) {
    *result = CalibrationResult();
    for (const auto& ad : added) {
      CalibrationResult::Added x;
      x.name = ad.effect.name;
      if (!ad.effect.params.empty()) x.key = ad.effect.params[0].key;
      x.value = ad.value;
      result->effects.push_back(x);
    }
    for (std::size_t k = 0; k < fitted_uncertainty.size() && k < result->effects.size(); ++k) {
      result->effects[k].sigma = fitted_uncertainty[k][0];
      result->effects[k].lo95 = fitted_uncertainty[k][1];
      result->effects[k].hi95 = fitted_uncertainty[k][2];
    }
    result->rmse_before = a_before.m.rmse;
    result->rmse_after = a.m.rmse;
    result->heldout_before = heldout_before;
    result->heldout_after = heldout;
    double sy = 0;
    for (double y : d.y) sy += y * y;
    result->rms_measured = std::sqrt(sy / n);
    for (const auto& s : a.st)
      if (significant(a, s, nv)) result->unexplained.push_back(s.variable);
    if (a.bias_p * (nv + 1) < kAlpha) result->unexplained.push_back("(mean offset)");
    result->consistent_with_noise = a.noise_consistent;
    result->failed_rows = static_cast<long>(failed_rows.size());
  }

  // ---- plots: residual vs the variable it followed most, before and after; parity
  const std::string title = d.name.size() > 44 ? d.name.substr(0, 41) + "..." : d.name;
  // (With no structure at all, the experiment's main group or the diameter.)
  const Variable* xv = a_before.st.empty() ? nullptr : find_var(loop.vars, a_before.st.front().variable);
  bool logx = !a_before.st.empty() && a_before.st.front().log_axis;
  if (!a_before.st.empty() && a_before.st.front().p_value >= 0.2)
    for (const char* name : {"St", "Re_p", "eps", "d"})
      if (const Variable* v = find_var(loop.vars, name)) {
        xv = v;
        const double lo = *std::min_element(v->v.begin(), v->v.end()), hi = *std::max_element(v->v.begin(), v->v.end());
        logx = lo > 0 && hi / lo > 10.0;
        break;
      }
  const std::vector<double> r_before = a_before.r;
  residual_plot((fs::path(opt.out_dir) / "residuals_before.png").string(), title + ": starting model", xv, d,
                r_before, d.sigma, logx);
  residual_plot((fs::path(opt.out_dir) / "residuals_after.png").string(),
                title + (added.empty() ? ": no effect added" : ": final model"), xv, d, a.r, d.sigma, logx);
  {
    plot::Figure f;
    f.title = title + ": model vs measured";
    f.xlabel = "measured " + d.observable;
    f.ylabel = "model " + d.observable;
    f.diagonal = true;
    plot::Series b, af;
    b.label = "starting model";
    b.rgb = 0xd62728;
    af.label = added.empty() ? "final model (= starting)" : "final model";
    af.rgb = 0x1f77b4;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isfinite(pred_before[i])) { b.x.push_back(d.y[i]); b.y.push_back(pred_before[i]); }
      if (use[i] && std::isfinite(pred[i])) { af.x.push_back(d.y[i]); af.y.push_back(pred[i]); }
    }
    f.series = {b, af};
    plot::write_png(f, (fs::path(opt.out_dir) / "parity.png").string());
  }

  // ---- report.md, for a person
  std::ostringstream md;
  md << "# Calibration report: " << d.name << "\n\n";
  md << "- Data: `" << d.csv << "` (" << n << " rows), observable `" << d.observable << "` of a `" << d.experiment
     << "` experiment; template case `" << d.case_file << "`.\n";
  md << "- Noise: " << a_before.sigma_source;
  if (d.sigma.empty() && std::isfinite(sigma_scalar)) md << ", sigma = " << fmt(sigma_scalar);
  md << ".\n- " << runner.runs_done() << " simulations, " << fmt(runner.seconds(), "%.0f") << " s.\n\n";
  md << "| | RMSE | MAPE % | bias | max abs | held-out RMSE |\n|---|---|---|---|---|---|\n";
  md << "| before | " << fmt(a_before.m.rmse) << " | " << fmt(a_before.m.mape, "%.3g") << " | " << fmt(a_before.m.bias)
     << " | " << fmt(a_before.m.max_abs) << " | " << fmt(heldout_before) << " |\n";
  md << "| after | " << fmt(a.m.rmse) << " | " << fmt(a.m.mape, "%.3g") << " | " << fmt(a.m.bias) << " | "
     << fmt(a.m.max_abs) << " | " << fmt(heldout) << " |\n\n";
  md << "## Structure of the starting residual\n\n";
  int shown = 0;
  for (const auto& s : a_before.st) {
    if (shown++ >= 5) break;
    md << "- `" << s.variable << "`: Spearman " << fmt(s.statistic, "%.3f") << ", p = " << fmt(s.p_value, "%.3g")
       << ", smooth fit explains " << fmt(100 * s.explained_fraction, "%.0f") << " %"
       << (s.p_value * (nv + 1) < kAlpha ? " (significant)" : "") << "\n";
  }
  md << "- mean offset: z = " << fmt(a_before.bias_z, "%.2f") << ", p = " << fmt(a_before.bias_p, "%.3g") << "\n\n";
  md << "## Effects added\n\n";
  if (effects_added.empty()) md << "None: " << (a_before.noise_consistent ? "the starting residual is consistent with the noise." : "no candidate improved the held-out error and BIC.") << "\n";
  for (std::size_t k = 0; k < added.size(); ++k) {
    md << "- **" << added[k].effect.name << "**: " << added[k].effect.description;
    if (!added[k].effect.params.empty()) md << "; `" << added[k].effect.params[0].key << "` = " << fmt(added[k].value);
    md << "\n";
  }
  md << "\n## Unexplained\n\n";
  if (unexplained.empty()) md << "Nothing: the final residual shows no significant structure.\n";
  for (const auto& s : a.st)
    if (significant(a, s, nv))
      md << "- the residual still follows `" << s.variable << "` (Spearman " << fmt(s.statistic, "%.3f") << ", p = "
         << fmt(s.p_value, "%.3g") << ", " << fmt(100 * s.explained_fraction, "%.0f")
         << " % of its variance); no candidate effect acts through it.\n";
  if (a.bias_p * (nv + 1) < kAlpha)
    md << "- a mean offset of " << fmt(a.m.bias) << " (z = " << fmt(a.bias_z, "%.2f") << ", p = " << fmt(a.bias_p, "%.3g")
       << ") that no remaining candidate removes.\n";
  md << "\nPlots: `residuals_before.png`, `residuals_after.png`, `parity.png`. Details: `report.json`.\n";
  io::write_text_atomic((fs::path(opt.out_dir) / "report.md").string(), md.str());
  if (!opt.quiet) std::fprintf(stderr, "cakeflow calibrate: report in %s/ (report.json, report.md, *.png)\n", opt.out_dir.c_str());
  return 0;
}

}  // namespace cakeflow::calib
