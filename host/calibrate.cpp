// host/calibrate.cpp -- the closed loop of `cakeflow calibrate` (issue 5; see calibrate.hpp).
//
// The loop itself: the starting model, the variables the residual may follow, the analysis of a
// residual, fitting one candidate effect, and adding effects until nothing improves. The virtual
// experiments run in calibrate_runner.cpp, the report is written by calibrate_report.cpp.
#include "calibrate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>

#include "calibrate_report.hpp"
#include "calibrate_runner.hpp"
#include "calibrate_stats.hpp"
#include "case.hpp"
#include "json.hpp"

namespace cakeflow::calib {
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------- the model being built
std::string num(double v)
{
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// Overrides of row i for the model `added` plus, optionally, a candidate at parameter value theta.
std::vector<std::string> model_sets(const Dataset& d, std::size_t i,
                                    const std::vector<Added>& added, const Effect* cand = nullptr,
                                    double theta = NAN)
{
  std::vector<std::string> s = d.row_sets(i);
  auto apply = [&](const Effect& e, double v) {
    for (const auto& x : e.sets) s.push_back(x);
    if (!e.length_column.empty())
      s.push_back("drag.column_diameter=" + num(d.column(e.length_column)[i]));
    if (!e.params.empty()) s.push_back(e.params[0].key + "=" + num(v));
  };
  for (const auto& a : added) apply(a.effect, a.value);
  if (cand) apply(*cand, theta);
  return s;
}

// ---------------------------------------------------------------- variables the residual may follow
std::vector<Variable> variables(const Dataset& d, const std::vector<Outcome>& base,
                                const std::vector<bool>& use)
{
  std::vector<Variable> vars;
  for (const auto& [col, key] : d.mapping)
    if (d.text(col).empty()) vars.push_back({col, "input (" + key + ")", d.column(col), {}});
    else vars.push_back({col, "input (" + key + ")", {}, d.text(col)});
  for (const auto& col : d.extra) vars.push_back({col, "extra variable", d.column(col), {}});
  for (const auto& col : d.categorical) vars.push_back({col, "text variable", {}, d.text(col)});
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
    const double gmag = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] +
                                  c.domain.gravity[1] * c.domain.gravity[1] +
                                  c.domain.gravity[2] * c.domain.gravity[2]);
    const auto& s = base[i].summary;
    auto get = [&](const char* k) {
      const auto it = s.find(k);
      return it == s.end() ? NAN : it->second;
    };
    put("d", i, dp);
    if (d.kind == ExperimentKind::Collision) {
      put("St", i, get("stokes_number"));  // Eq. 3.1 at the measured impact speed
      put("impact_velocity", i, get("impact_velocity"));
    } else if (d.kind == ExperimentKind::Settling) {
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
    } else if (d.kind == ExperimentKind::Packing || d.kind == ExperimentKind::Consolidation) {
      // Eq. 4.4 at W_a = 1 mJ/m^2: E* = E / (2 (1 - nu^2)), R* = R / 2 for two equal spheres.
      const double E = sp->youngs_modulus / (2.0 * (1.0 - sp->poisson_ratio * sp->poisson_ratio));
      const double R = 0.25 * dp, W = 1e-3;
      put("Cn_1mJ", i,
          0.211 / ((rhop - rhof) * gmag) * std::cbrt(std::pow(W, 5) / (E * E * std::pow(R, 8))));
    } else if (d.kind == ExperimentKind::FixedBed) {
      put("Re_p", i, rhof * std::fabs(c.fluid.inlet_velocity) * dp / mu);
      put("eps", i, get("void_fraction_bulk"));
    } else if (d.kind == ExperimentKind::Suspension) {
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
    if (!dup) vars.push_back({clash ? name + " (model)" : name, "group", v, {}});
  }
  return vars;
}

// ---------------------------------------------------------------- analysis of a residual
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
    // Replicates: rows with identical inputs, extras and text cells; pooled within-group
    // variance of y.
    std::map<std::pair<std::vector<double>, std::vector<std::string>>, std::vector<double>> groups;
    for (auto i : idx) {
      std::pair<std::vector<double>, std::vector<std::string>> key;
      for (const auto& [col, k] : d.mapping)
        if (d.text(col).empty()) key.first.push_back(d.column(col)[i]);
        else key.second.push_back(d.text(col)[i]);
      for (const auto& col : d.extra) key.first.push_back(d.column(col)[i]);
      for (const auto& col : d.categorical) key.second.push_back(d.text(col)[i]);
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
        if (!v.labels.empty()) continue;  // a text variable gives no order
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
  for (const auto& v : vars)
    a.st.push_back(v.labels.empty()
                       ? structure_test(v.name, pick(v.v, idx), r, w, kPermutations, ++s)
                       : category_test(v.name, pick(v.labels, idx), r, w, kPermutations, ++s));
  std::stable_sort(a.st.begin(), a.st.end(), [](const Structure& x, const Structure& y) {
    return x.p_value < y.p_value ||
           (x.p_value == y.p_value && x.explained_fraction > y.explained_fraction);
  });
  const double m = static_cast<double>(vars.size() + 1);  // Bonferroni over variables + offset
  bool any = a.bias_p * m < kAlpha;
  for (const auto& x : a.st) any = any || x.p_value * m < kAlpha;
  a.noise_consistent = !any && !(std::isfinite(a.chi2_p) && a.chi2_p < kAlpha);
  return a;
}

// BIC of a model with k free parameters: chi2 + k ln n with a known sigma, else n ln(RSS/n) + k ln n.
double bic(const Dataset& d, const std::vector<double>& pred, const std::vector<bool>& use, int k,
           double sigma_scalar)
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
  return (known ? chi2 : n * std::log(std::max(rss, 1e-300) / n)) +
         k * std::log(static_cast<double>(n));
}

// ---------------------------------------------------------------- fitting one candidate
struct Candidate {
  Effect effect;
  double score = 0;     // how much of the residual structure its variables explain
  std::string because;  // which variable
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

FitResult fit_rows(const Dataset& d, const Surface& s, const std::vector<std::size_t>& rows,
                   double w_scalar)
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

// ---------------------------------------------------------------- the loop
// The model being built, and what the loop has recorded so far.
struct Model {
  std::vector<Added> added;
  std::vector<std::string> groups;                        // groups of the added effects
  std::vector<std::array<double, 3>> fitted_uncertainty;  // sigma, lo95, hi95 of each added effect
  int k_model = 0;                                        // free parameters
  std::vector<double> pred;
  Analysis a;  // of the current residual
  double heldout = NAN, bic = NAN;
  std::vector<JsonObject> iterations, effects_added, failed_rows;
};

struct Loop {
  const CalibrateOptions& opt;
  const Dataset& d;
  Runner& runner;
  std::vector<bool> use;
  std::vector<Variable> vars;
  std::vector<std::size_t> fold;  // fold of each row
  int k_folds = 0;
  double sigma_scalar = NAN;  // the noise level used for fitting and BIC when none is declared

  std::vector<std::size_t> used_rows() const
  {
    std::vector<std::size_t> r;
    for (std::size_t i = 0; i < d.rows(); ++i)
      if (use[i]) r.push_back(i);
    return r;
  }

  std::vector<std::vector<std::string>> sets_all(const std::vector<Added>& added, const Effect* e,
                                                 double theta) const
  {
    std::vector<std::vector<std::string>> s;
    for (std::size_t i = 0; i < d.rows(); ++i) s.push_back(model_sets(d, i, added, e, theta));
    return s;
  }

  // Runs only the used rows (others get an empty outcome).
  std::vector<Outcome> run_rows(const std::vector<std::vector<std::string>>& sets,
                                const std::vector<std::size_t>& rows, const std::string& label,
                                const std::string& tag)
  {
    std::vector<std::vector<std::string>> sub;
    for (auto i : rows) sub.push_back(sets[i]);
    const auto o = runner.run(sub, label, tag);
    std::vector<Outcome> out(d.rows());
    for (std::size_t j = 0; j < rows.size(); ++j) out[rows[j]] = o[j];
    return out;
  }

  // Folds of the k-fold cross-validation: the used rows shuffled with the seed, dealt round-robin.
  void assign_folds(long n_used)
  {
    k_folds = static_cast<int>(std::min<long>(opt.folds, n_used));
    std::vector<std::size_t> idx = used_rows();
    std::minstd_rand gen(static_cast<std::uint32_t>(opt.seed));
    std::shuffle(idx.begin(), idx.end(), gen);
    for (std::size_t j = 0; j < idx.size(); ++j) fold[idx[j]] = j % k_folds;
  }

  // ---------------------------------------------------------------- runs of one candidate
  // Coarse grid of real runs, then a finer one around its best point: the per-row interpolants.
  // Rows that failed anywhere on the grid are left out of this candidate's fit (ok_rows: the others).
  Surface grid_surface(Candidate& c, const std::vector<Added>& added,
                       const std::vector<std::size_t>& rows, double w_scalar,
                       std::vector<std::size_t>& ok_rows)
  {
    const EffectParam& p = c.effect.params[0];
    const double ulo = to_u(p, p.lo), uhi = to_u(p, p.hi);
    std::map<double, std::vector<Outcome>> grid;
    auto run_at = [&](double u, const std::string& what) {
      if (grid.count(u)) return;
      grid[u] = run_rows(sets_all(added, &c.effect, to_theta(p, u)), rows,
                         c.effect.name + " " + p.key + "=" + fmt(to_theta(p, u), "%.3g") + what,
                         "grid_" + c.effect.name);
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
    Surface s;
    for (const auto& [u, o] : grid) s.u.push_back(u);
    s.pred.assign(d.rows(), {});
    for (auto i : rows) {
      bool ok = true;
      for (const auto& [u, o] : grid) {
        ok = ok && o[i].ok;
        if (o[i].ok) s.pred[i].push_back(o[i].summary.at(d.observable));
      }
      if (ok) ok_rows.push_back(i);
      else c.failed.push_back(i);
    }
    return s;
  }

  // Uncertainty from delta chi2 = 1 (68 %) and 4 (95 %), with chi2 scaled by the reduced chi2
  // when the fit is worse than the noise (or the noise is only estimated).
  void interval(Candidate& c, const FitResult& full, std::size_t n_ok, int k_model) const
  {
    const EffectParam& p = c.effect.params[0];
    const double dof = std::max(1.0, static_cast<double>(n_ok) - (k_model + 1));
    const double scale = d.sigma.empty() && !std::isfinite(sigma_scalar)
                             ? full.chi2 / dof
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
  }

  // k-fold cross-validation: fit on the other folds, run the held-out rows at that value.
  void cross_validate(Candidate& c, const Surface& s, const std::vector<std::size_t>& ok_rows,
                      const std::vector<std::size_t>& rows, const std::vector<Added>& added,
                      double w_scalar)
  {
    const EffectParam& p = c.effect.params[0];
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
    c.heldout_pred = observable(
        run_rows(hs, rows, c.effect.name + " held-out folds", "cv_" + c.effect.name), d.observable);
  }

  // Fits the candidate's parameter on the grid's interpolants, runs the rows at the fit and the
  // held-out folds. False (with the verdict) when fewer than 2 rows simulate with it.
  bool fit_parameter(Candidate& c, const std::vector<Added>& added, int k_model,
                     const std::vector<std::size_t>& rows, double w_scalar)
  {
    const EffectParam& p = c.effect.params[0];
    std::vector<std::size_t> ok_rows;
    const Surface s = grid_surface(c, added, rows, w_scalar, ok_rows);
    if (ok_rows.size() < 2) {
      c.verdict = "rejected: fewer than 2 rows simulate with this effect";
      return false;
    }
    const FitResult full = fit_rows(d, s, ok_rows, w_scalar);
    c.theta = to_theta(p, full.u);
    interval(c, full, ok_rows.size(), k_model);
    // Real runs at the fitted value.
    c.runs = run_rows(sets_all(added, &c.effect, c.theta), rows, c.effect.name + " at the fit",
                      "fit_" + c.effect.name);
    c.pred = observable(c.runs, d.observable);
    cross_validate(c, s, ok_rows, rows, added, w_scalar);
    return true;
  }

  void evaluate(Candidate& c, const std::vector<Added>& added, int k_model)
  {
    c.evaluated = true;
    const std::vector<std::size_t> rows = used_rows();
    const double w_scalar = std::isfinite(sigma_scalar) && sigma_scalar > 0 ? sigma_scalar : 1.0;
    if (c.effect.params.empty()) {
      c.runs =
          run_rows(sets_all(added, &c.effect, NAN), rows, c.effect.name, "cand_" + c.effect.name);
      c.pred = observable(c.runs, d.observable);
      c.heldout_pred = c.pred;  // nothing is fitted: the held-out prediction is the prediction
    } else if (!fit_parameter(c, added, k_model, rows, w_scalar)) {
      return;
    }
    std::vector<std::size_t> ok;
    for (auto i : rows)
      if (std::isfinite(c.pred[i]) && std::isfinite(c.heldout_pred[i])) ok.push_back(i);
    c.m = metrics(pick(d.y, ok), pick(c.pred, ok));
    c.heldout_rmse = metrics(pick(d.y, ok), pick(c.heldout_pred, ok)).rmse;
    c.bic = bic(d, c.pred, use, k_model + static_cast<int>(c.effect.params.size()), sigma_scalar);
    for (auto i : rows)
      if (!std::isfinite(c.pred[i]) &&
          std::find(c.failed.begin(), c.failed.end(), i) == c.failed.end())
        c.failed.push_back(i);
  }

  // ---------------------------------------------------------------- one iteration of the loop
  // The candidates of the effect library, ranked by the structure their variables explain.
  std::vector<Candidate> rank_candidates(const Model& m) const
  {
    const Analysis& a = m.a;
    const std::size_t nv = vars.size();
    const Case cur_case = load_case(d.case_file, model_sets(d, used_rows().front(), m.added));
    CaseView view;
    view.fluid = cur_case.fluid.enabled;
    view.lubrication = cur_case.lubrication.enabled;
    view.adhesion = cur_case.interaction.work_of_adhesion > 0;
    view.drag_model = cur_case.drag.model;
    view.restitution_model = cur_case.interaction.restitution_model;
    for (const auto& sp : cur_case.species) view.diameter = std::max(view.diameter, sp.diameter);
    std::vector<Candidate> cands;
    for (const Effect& e : effect_library(d, view, m.groups)) {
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
    std::stable_sort(cands.begin(), cands.end(),
                     [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
    return cands;
  }

  // The verdict on every evaluated candidate (only `best` can be added), as report.json lists them.
  static std::vector<JsonObject> judge(std::vector<Candidate>& cands, const Candidate* best,
                                       const Model& m)
  {
    std::vector<JsonObject> cj;
    for (auto& c : cands) {
      JsonObject o;
      o.set("name", c.effect.name)
          .set("score", c.score)
          .set("because", c.because)
          .set("evaluated", c.evaluated);
      if (c.evaluated) {
        if (!c.effect.params.empty()) o.set(c.effect.params[0].key, c.theta);
        o.set("rmse", c.m.rmse)
            .set("heldout_rmse", c.heldout_rmse)
            .set("bic_change", c.bic - m.bic);
        if (c.verdict.empty()) {
          const bool better_heldout = c.heldout_rmse < m.heldout;
          const bool better_bic = c.bic < m.bic - 2.0;
          if (&c == best && better_heldout && better_bic) c.verdict = "added";
          else if (!better_heldout)
            c.verdict =
                "rejected: held-out error " + fmt(c.heldout_rmse) + " not below " + fmt(m.heldout);
          else if (!better_bic)
            c.verdict = "rejected: BIC does not improve by 2 (" + fmt(c.bic - m.bic) + ")";
          else c.verdict = "rejected: another candidate has the lower held-out error";
        }
        o.set("verdict", c.verdict);
      }
      cj.push_back(o);
    }
    return cj;
  }

  // Adds `best` to the model; the rows it does not simulate are left out from now on.
  void add(Model& m, const Candidate& best)
  {
    m.added.push_back(Added{best.effect, best.effect.params.empty() ? NAN : best.theta});
    m.fitted_uncertainty.push_back({best.sigma_theta, best.lo95, best.hi95});
    m.groups.push_back(best.effect.group);
    m.k_model += static_cast<int>(best.effect.params.size());
    m.pred = best.pred;
    m.heldout = best.heldout_rmse;
    m.bic = best.bic;
    for (auto i : best.failed) {
      use[i] = false;
      JsonObject f;
      f.set("row", static_cast<long>(i + 1))
          .set("stage", "with " + best.effect.name)
          .set("error", "did not simulate");
      m.failed_rows.push_back(f);
    }
    JsonObject e;
    e.set("name", best.effect.name).set("description", best.effect.description);
    JsonObject params, unc, iv;
    if (!best.effect.params.empty()) {
      const auto& p = best.effect.params[0];
      params.set(p.key, best.theta);
      unc.set(p.key, best.sigma_theta);
      iv.set(p.key, std::vector<double>{best.lo95, best.hi95});
      e.set("parameters", params)
          .set("uncertainty", unc)
          .set("interval_95", iv)
          .set("unit", p.unit);
      e.set("interval_within_range", best.bounded);
    } else {
      e.set("parameters", params);
    }
    e.set("switches", best.effect.sets);
    if (!best.effect.length_column.empty())
      e.set("column_diameter_from", best.effect.length_column);
    e.set("acts_through", best.effect.acts_through).set("because", best.because);
    e.set("heldout_rmse", best.heldout_rmse).set("rmse", best.m.rmse);
    m.effects_added.push_back(e);
  }

  // Iteration `it`: ranks and evaluates up to 4 candidates and adds the best if it improves both
  // the held-out error and the BIC. False when the loop stops.
  bool iterate(Model& m, int it)
  {
    JsonObject iter;
    iter.set("iteration", static_cast<long>(it + 1))
        .set("rmse", m.a.m.rmse)
        .set("heldout_rmse", m.heldout);
    iter.set("chi2", m.a.chi2)
        .set("chi2_p_value", m.a.chi2_p)
        .set("offset_z", m.a.bias_z)
        .set("offset_p_value", m.a.bias_p);
    if (m.a.noise_consistent) {
      iter.set("decision", "residual consistent with noise: stop");
      m.iterations.push_back(iter);
      return false;
    }
    std::vector<Candidate> cands = rank_candidates(m);
    const bool chi2_rejects = std::isfinite(m.a.chi2_p) && m.a.chi2_p < kAlpha;
    int tried = 0;
    for (auto& c : cands) {
      if (tried >= 4) break;
      if (c.score <= 0 && !chi2_rejects) continue;
      evaluate(c, m.added, m.k_model);
      ++tried;
    }
    Candidate* best = nullptr;
    for (auto& c : cands)
      if (c.evaluated && std::isfinite(c.heldout_rmse) &&
          (!best || c.heldout_rmse < best->heldout_rmse))
        best = &c;
    iter.set("candidates", judge(cands, best, m));
    if (!best || best->verdict != "added") {
      iter.set("decision", tried == 0
                               ? "no candidate effect acts through the structured variables: stop"
                               : "no candidate improves the held-out error and BIC: stop");
      m.iterations.push_back(iter);
      return false;
    }
    add(m, *best);
    iter.set("decision", "added " + best->effect.name);
    m.iterations.push_back(iter);
    if (!opt.quiet)
      std::fprintf(stderr, "cakeflow calibrate: added %s (held-out RMSE %s)\n",
                   best->effect.name.c_str(), fmt(m.heldout).c_str());
    m.a = analyse(d, m.pred, use, vars, m.k_model,
                  static_cast<std::uint32_t>(opt.seed) + 7919u * (it + 1));
    return true;
  }
};

// Which rows of the starting model simulate; the others go to failed_rows.
std::vector<bool> starting_rows(const std::vector<Outcome>& base,
                                std::vector<JsonObject>& failed_rows)
{
  std::vector<bool> use(base.size());
  for (std::size_t i = 0; i < base.size(); ++i) {
    use[i] = base[i].ok;
    if (!base[i].ok) {
      JsonObject f;
      f.set("row", static_cast<long>(i + 1))
          .set("stage", "starting model")
          .set("error", base[i].error);
      failed_rows.push_back(f);
      std::fprintf(stderr, "cakeflow calibrate: row %zu failed to simulate: %s\n", i + 1,
                   base[i].error.c_str());
    }
  }
  return use;
}

CalibrationResult result_of(const Findings& f, const Model& m)
{
  CalibrationResult r;
  for (const auto& ad : f.added) {
    CalibrationResult::Added x;
    x.name = ad.effect.name;
    if (!ad.effect.params.empty()) x.key = ad.effect.params[0].key;
    x.value = ad.value;
    r.effects.push_back(x);
  }
  for (std::size_t k = 0; k < m.fitted_uncertainty.size() && k < r.effects.size(); ++k) {
    r.effects[k].sigma = m.fitted_uncertainty[k][0];
    r.effects[k].lo95 = m.fitted_uncertainty[k][1];
    r.effects[k].hi95 = m.fitted_uncertainty[k][2];
  }
  r.rmse_before = f.before.m.rmse;
  r.rmse_after = f.after.m.rmse;
  r.heldout_before = f.heldout_before;
  r.heldout_after = f.heldout_after;
  double sy = 0;
  for (double y : f.d.y) sy += y * y;
  r.rms_measured = std::sqrt(sy / f.d.rows());
  const std::size_t nv = f.vars.size();
  for (const auto& s : f.after.st)
    if (significant(s, nv)) r.unexplained.push_back(s.variable);
  if (f.after.bias_p * (nv + 1) < kAlpha) r.unexplained.push_back("(mean offset)");
  r.consistent_with_noise = f.after.noise_consistent;
  r.failed_rows = static_cast<long>(f.failed_rows.size());
  return r;
}

}  // namespace

int calibrate(const CalibrateOptions& opt, CalibrationResult* result)
{
  const Dataset d = load_dataset(opt.data, opt.meta);
  fs::create_directories(opt.out_dir);
  Runner runner(opt, d.case_file, d.observable);
  const std::size_t n = d.rows();
  if (!opt.quiet)
    std::fprintf(stderr, "cakeflow calibrate: %s, %zu rows of %s (%s), template %s\n",
                 d.name.c_str(), n, d.observable.c_str(), d.experiment.c_str(),
                 d.case_file.c_str());

  // ---- the starting model: the template with each row's overrides
  Model m;
  std::vector<std::vector<std::string>> s0;
  for (std::size_t i = 0; i < n; ++i) s0.push_back(model_sets(d, i, m.added));
  const std::vector<Outcome> base = runner.run(s0, "starting model", "before");
  Loop loop{opt, d, runner, starting_rows(base, m.failed_rows), {}, std::vector<std::size_t>(n, 0)};
  const long n_used = std::count(loop.use.begin(), loop.use.end(), true);
  if (n_used < 2) {
    std::fprintf(stderr,
                 "cakeflow calibrate: only %ld of %zu rows simulate; nothing to calibrate\n",
                 n_used, n);
    return 1;
  }
  loop.vars = variables(d, base, loop.use);
  loop.assign_folds(n_used);

  const std::vector<double> pred_before = observable(base, d.observable);
  m.pred = pred_before;
  m.a = analyse(d, m.pred, loop.use, loop.vars, 0, static_cast<std::uint32_t>(opt.seed));
  const Analysis a_before = m.a;
  // The noise level used for fitting and BIC when none is declared: fixed at the start.
  loop.sigma_scalar = d.sigma.empty() ? m.a.sigma_scalar : NAN;
  m.heldout = m.a.m.rmse;  // nothing fitted yet: held-out error = error
  const double heldout_before = m.heldout;
  m.bic = bic(d, m.pred, loop.use, 0, loop.sigma_scalar);

  for (int it = 0; it < opt.max_effects; ++it)
    if (!loop.iterate(m, it)) break;

  // ---- the final model, run and kept under DIR/runs/after
  if (!m.added.empty()) {
    std::vector<std::vector<std::string>> sf;
    for (std::size_t i = 0; i < n; ++i) sf.push_back(model_sets(d, i, m.added));
    const auto fin = loop.run_rows(sf, loop.used_rows(), "final model", "after");
    m.pred = observable(fin, d.observable);
    m.a = analyse(d, m.pred, loop.use, loop.vars, m.k_model,
                  static_cast<std::uint32_t>(opt.seed) + 104729u);
  }

  // ---- report.json, report.md, the figures
  const Findings f{d,
                   loop.vars,
                   loop.use,
                   a_before,
                   m.a,
                   loop.sigma_scalar,
                   heldout_before,
                   m.heldout,
                   pred_before,
                   m.pred,
                   m.added,
                   m.iterations,
                   m.effects_added,
                   m.failed_rows,
                   loop.k_folds,
                   runner.runs_done(),
                   runner.seconds()};
  write_report_json(opt.out_dir, f);
  if (result) *result = result_of(f, m);
  // report.md before the figures: a figure that cannot be drawn (no matplotlib) stops the run with
  // its message, but the reports are already written.
  write_report_md(opt.out_dir, f);
  write_figures(opt.out_dir, f);
  if (!opt.quiet)
    std::fprintf(stderr, "cakeflow calibrate: report in %s/ (report.json, report.md, *.png)\n",
                 opt.out_dir.c_str());
  return 0;
}

}  // namespace cakeflow::calib
