// host/calibrate_report.cpp -- the report of `cakeflow calibrate`: report.json, report.md and the figures.
#include "calibrate_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "output.hpp"
#include "plot.hpp"

namespace cakeflow::calib {
namespace fs = std::filesystem;

namespace {

JsonObject metrics_json(const Metrics& m, double heldout)
{
  JsonObject o;
  o.set("rmse", m.rmse)
      .set("mape", m.mape)
      .set("bias", m.bias)
      .set("max_abs", m.max_abs)
      .set("heldout_rmse", heldout);
  o.set("n", m.n);
  return o;
}

JsonObject structure_json(const Structure& s, const std::vector<Variable>& vars, std::size_t n_vars)
{
  JsonObject o;
  o.set("variable", s.variable).set("test", s.test);
  o.set("statistic", s.statistic).set("p_value", s.p_value);
  o.set("explained_fraction", s.explained_fraction).set("rank_p_value", s.rank_p_value);
  o.set("significant", s.p_value * (n_vars + 1) < kAlpha);
  if (s.test == "kruskal_wallis") {
    o.set("groups", static_cast<long>(s.groups)).set("rows_tested", s.rows_tested);
    o.set("p_method", s.p_method);
    if (!s.note.empty()) o.set("note", s.note);
  }
  for (const auto& v : vars)
    if (v.name == s.variable) o.set("origin", v.origin);
  return o;
}

std::vector<JsonObject> structures_json(const Analysis& a, const std::vector<Variable>& vars)
{
  std::vector<JsonObject> st;
  for (const auto& s : a.st) st.push_back(structure_json(s, vars, vars.size()));
  return st;
}

// What the final residual still follows: every significant structure, and a significant mean offset.
std::vector<JsonObject> unexplained_json(const Findings& f)
{
  const Analysis& a = f.after;
  const std::size_t n = f.d.rows(), nv = f.vars.size();
  std::vector<JsonObject> unexplained;
  for (const auto& s : a.st) {
    if (!significant(s, nv)) continue;
    // Size of the unexplained error: the rms of the smooth fit's part of the residual.
    double var = 0;
    long cnt = 0;
    double mean = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(a.r[i])) {
        mean += a.r[i];
        ++cnt;
      }
    mean /= std::max(1L, cnt);
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(a.r[i])) var += (a.r[i] - mean) * (a.r[i] - mean);
    var /= std::max(1L, cnt);
    JsonObject u = structure_json(s, f.vars, nv);
    u.set("unexplained_rmse", std::sqrt(s.explained_fraction * var));
    unexplained.push_back(u);
  }
  if (a.bias_p * (nv + 1) < kAlpha) {
    JsonObject u;
    u.set("variable", "(mean offset)").set("statistic", a.bias_z).set("p_value", a.bias_p);
    u.set("unexplained_rmse", std::fabs(a.m.bias));
    unexplained.push_back(u);
  }
  return unexplained;
}

const Variable* find_var(const std::vector<Variable>& vars, const std::string& name)
{
  for (const auto& v : vars)
    if (v.name == name) return &v;
  return nullptr;
}

// One line of report.md on a structure test: Spearman and the smooth fit, or Kruskal-Wallis.
std::string structure_md(const Structure& s)
{
  if (s.test == "kruskal_wallis") {
    if (s.p_method == "not tested") return "text, not tested: " + s.note;
    return "text, " + std::to_string(s.groups) +
           " groups: Kruskal-Wallis H = " + fmt(s.statistic, "%.3g") +
           ", p = " + fmt(s.p_value, "%.3g") + " (" + s.p_method + "), group means explain " +
           fmt(100 * s.explained_fraction, "%.0f") + " %";
  }
  return "Spearman " + fmt(s.statistic, "%.3f") + ", p = " + fmt(s.p_value, "%.3g") +
         ", smooth fit explains " + fmt(100 * s.explained_fraction, "%.0f") + " %";
}

// A text variable on a plot's axis: its groups numbered 1, 2, ... in sorted order.
std::vector<double> group_codes(const Variable& x, std::string& legend)
{
  std::vector<std::string> sorted = x.labels;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  for (std::size_t k = 0; k < sorted.size() && legend.size() < 60; ++k)
    legend += (k ? ", " : "") + std::to_string(k + 1) + " = " + sorted[k];
  std::vector<double> c;
  for (const auto& l : x.labels)
    c.push_back(1.0 + (std::lower_bound(sorted.begin(), sorted.end(), l) - sorted.begin()));
  return c;
}

void residual_plot(const std::string& path, const std::string& title, const Variable* x,
                   const Dataset& d, const std::vector<double>& r, const std::vector<double>& sigma,
                   bool logx)
{
  plot::Figure f;
  f.title = title;
  f.xlabel = x ? x->name : "row";
  f.ylabel = "model - measured (" + d.observable + ")";
  f.zero_line = true;
  f.logx = logx;
  std::string legend;
  const std::vector<double> xs = x && !x->labels.empty() ? group_codes(*x, legend)
                                 : x                     ? x->v
                                                         : std::vector<double>();
  if (!legend.empty()) {
    f.xlabel += " (" + legend + ")";
    f.logx = false;
  }
  plot::Series s;
  s.label = "residual";
  for (std::size_t i = 0; i < d.rows(); ++i) {
    if (!std::isfinite(r[i])) continue;
    s.x.push_back(x ? xs[i] : static_cast<double>(i + 1));
    s.y.push_back(r[i]);
    if (!sigma.empty()) s.yerr.push_back(sigma[i]);
  }
  if (!sigma.empty() && s.yerr.size() != s.y.size()) s.yerr.clear();
  f.series.push_back(s);
  plot::write_png(f, path);
}

}  // namespace

void write_report_json(const std::string& out_dir, const Findings& f)
{
  const Dataset& d = f.d;
  const Analysis& a_before = f.before;
  const Analysis& a = f.after;
  const std::size_t n = d.rows(), nv = f.vars.size();
  JsonObject rep;
  rep.set("dataset", d.name)
      .set("data_file", d.csv)
      .set("meta_file", d.meta)
      .set("case", d.case_file);
  rep.set("experiment", d.experiment)
      .set("n_points", static_cast<long>(n))
      .set("n_used", static_cast<long>(std::count(f.use.begin(), f.use.end(), true)));
  rep.set("observable", d.observable).set("residual_definition", "model - measured");
  rep.set("noise", JsonObject()
                       .set("source", a_before.sigma_source)
                       .set("sigma", d.sigma.empty() ? f.sigma_scalar : NAN));
  rep.set("before", metrics_json(a_before.m, f.heldout_before)
                        .set("chi2", a_before.chi2)
                        .set("chi2_p_value", a_before.chi2_p));
  std::vector<JsonObject> st = structures_json(a_before, f.vars);
  {
    JsonObject o;
    o.set("variable", "(mean offset)")
        .set("statistic", a_before.bias_z)
        .set("p_value", a_before.bias_p);
    o.set("explained_fraction", 0.0).set("significant", a_before.bias_p * (nv + 1) < kAlpha);
    st.push_back(o);
  }
  rep.set("residual_structure", st);
  rep.set("effects_added", f.effects_added);
  rep.set("after",
          metrics_json(a.m, f.heldout_after).set("chi2", a.chi2).set("chi2_p_value", a.chi2_p));
  rep.set("residual_structure_after", structures_json(a, f.vars));
  rep.set("unexplained", unexplained_json(f));
  std::vector<JsonObject> rows_json;
  for (std::size_t i = 0; i < n; ++i) {
    JsonObject o;
    o.set("row", static_cast<long>(i + 1)).set("measured", d.y[i]).set("before", f.pred_before[i]);
    o.set("after", f.use[i] ? f.pred_after[i] : NAN).set("used", static_cast<bool>(f.use[i]));
    rows_json.push_back(o);
  }
  rep.set("rows", rows_json);
  rep.set("consistent_with_noise", a.noise_consistent);
  rep.set("iterations", f.iterations);
  rep.set("failed_rows", f.failed_rows);
  rep.set("folds", static_cast<long>(f.k_folds))
      .set("significance", kAlpha)
      .set("permutations", static_cast<long>(kPermutations));
  rep.set("simulations", f.simulations).set("simulation_wall_time", f.simulation_seconds);
  io::write_text_atomic((fs::path(out_dir) / "report.json").string(), rep.dump());
}

void write_figures(const std::string& out_dir, const Findings& f)
{
  const Dataset& d = f.d;
  const Analysis& a_before = f.before;
  const std::size_t n = d.rows();
  // Residual vs the variable it followed most, before and after; parity.
  const std::string title = d.name.size() > 44 ? d.name.substr(0, 41) + "..." : d.name;
  // (With no structure at all, the experiment's main group or the diameter.)
  const Variable* xv =
      a_before.st.empty() ? nullptr : find_var(f.vars, a_before.st.front().variable);
  bool logx = !a_before.st.empty() && a_before.st.front().log_axis;
  if (!a_before.st.empty() && a_before.st.front().p_value >= 0.2)
    for (const char* name : {"St", "Re_p", "eps", "d"})
      if (const Variable* v = find_var(f.vars, name)) {
        xv = v;
        const double lo = *std::min_element(v->v.begin(), v->v.end()),
                     hi = *std::max_element(v->v.begin(), v->v.end());
        logx = lo > 0 && hi / lo > 10.0;
        break;
      }
  residual_plot((fs::path(out_dir) / "residuals_before.png").string(), title + ": starting model",
                xv, d, a_before.r, d.sigma, logx);
  residual_plot((fs::path(out_dir) / "residuals_after.png").string(),
                title + (f.added.empty() ? ": no effect added" : ": final model"), xv, d, f.after.r,
                d.sigma, logx);
  plot::Figure fig;
  fig.title = title + ": model vs measured";
  fig.xlabel = "measured " + d.observable;
  fig.ylabel = "model " + d.observable;
  fig.diagonal = true;
  plot::Series b, af;
  b.label = "starting model";
  b.rgb = 0xd62728;
  af.label = f.added.empty() ? "final model (= starting)" : "final model";
  af.rgb = 0x1f77b4;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(f.pred_before[i])) {
      b.x.push_back(d.y[i]);
      b.y.push_back(f.pred_before[i]);
    }
    if (f.use[i] && std::isfinite(f.pred_after[i])) {
      af.x.push_back(d.y[i]);
      af.y.push_back(f.pred_after[i]);
    }
  }
  fig.series = {b, af};
  plot::write_png(fig, (fs::path(out_dir) / "parity.png").string());
}

void write_report_md(const std::string& out_dir, const Findings& f)
{
  const Dataset& d = f.d;
  const Analysis& a_before = f.before;
  const Analysis& a = f.after;
  const std::size_t n = d.rows(), nv = f.vars.size();
  const auto& added = f.added;
  std::ostringstream md;
  md << "# Calibration report: " << d.name << "\n\n";
  md << "- Data: `" << d.csv << "` (" << n << " rows), observable `" << d.observable << "` of a `"
     << d.experiment << "` experiment; template case `" << d.case_file << "`.\n";
  md << "- Noise: " << a_before.sigma_source;
  if (d.sigma.empty() && std::isfinite(f.sigma_scalar)) md << ", sigma = " << fmt(f.sigma_scalar);
  md << ".\n- " << f.simulations << " simulations, " << fmt(f.simulation_seconds, "%.0f")
     << " s.\n\n";
  md << "| | RMSE | MAPE % | bias | max abs | held-out RMSE |\n|---|---|---|---|---|---|\n";
  md << "| before | " << fmt(a_before.m.rmse) << " | " << fmt(a_before.m.mape, "%.3g") << " | "
     << fmt(a_before.m.bias) << " | " << fmt(a_before.m.max_abs) << " | " << fmt(f.heldout_before)
     << " |\n";
  md << "| after | " << fmt(a.m.rmse) << " | " << fmt(a.m.mape, "%.3g") << " | " << fmt(a.m.bias)
     << " | " << fmt(a.m.max_abs) << " | " << fmt(f.heldout_after) << " |\n\n";
  md << "## Structure of the starting residual\n\n";
  int shown = 0;
  for (const auto& s : a_before.st) {
    if (shown++ >= 5) break;
    md << "- `" << s.variable << "`: " << structure_md(s)
       << (s.p_value * (nv + 1) < kAlpha ? " (significant)" : "") << "\n";
  }
  md << "- mean offset: z = " << fmt(a_before.bias_z, "%.2f")
     << ", p = " << fmt(a_before.bias_p, "%.3g") << "\n\n";
  md << "## Effects added\n\n";
  if (f.effects_added.empty())
    md << "None: "
       << (a_before.noise_consistent ? "the starting residual is consistent with the noise."
                                     : "no candidate improved the held-out error and BIC.")
       << "\n";
  for (std::size_t k = 0; k < added.size(); ++k) {
    md << "- **" << added[k].effect.name << "**: " << added[k].effect.description;
    if (!added[k].effect.params.empty())
      md << "; `" << added[k].effect.params[0].key << "` = " << fmt(added[k].value);
    md << "\n";
  }
  md << "\n## Unexplained\n\n";
  if (unexplained_json(f).empty())
    md << "Nothing: the final residual shows no significant structure.\n";
  for (const auto& s : a.st)
    if (significant(s, nv))
      md << "- the residual still follows `" << s.variable << "` (" << structure_md(s)
         << " of its variance); no candidate effect acts through it.\n";
  if (a.bias_p * (nv + 1) < kAlpha)
    md << "- a mean offset of " << fmt(a.m.bias) << " (z = " << fmt(a.bias_z, "%.2f")
       << ", p = " << fmt(a.bias_p, "%.3g") << ") that no remaining candidate removes.\n";
  md << "\nPlots: `residuals_before.png`, `residuals_after.png`, `parity.png`. Details: `report.json`.\n";
  io::write_text_atomic((fs::path(out_dir) / "report.md").string(), md.str());
}

}  // namespace cakeflow::calib
