// host/calibrate_report.hpp -- what the loop of `cakeflow calibrate` concluded, and its report writer.
//
// The loop (calibrate.cpp) analyses residuals into these types; the writer (calibrate_report.cpp)
// turns the findings into DIR/report.json, report.md and the figures (residuals_before.png,
// residuals_after.png, parity.png).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate_stats.hpp"
#include "calibrate_types.hpp"
#include "json.hpp"

namespace cakeflow::calib {

constexpr double kAlpha =
    0.05;  // significance level of every test (Bonferroni-corrected over variables)
constexpr int kPermutations = 2000;

inline std::string fmt(double v, const char* f = "%.6g")
{
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// A variable the residual may follow: numeric (v) or a text column's groups (labels, v empty).
struct Variable {
  std::string name, origin;  // origin: input | extra variable | text variable | group
  std::vector<double> v;
  std::vector<std::string> labels;
};

// The analysis of a residual.
struct Analysis {
  Metrics m;
  std::vector<double> r;      // model - measured (NaN where the row is not used)
  double sigma_scalar = NAN;  // the noise level used when none is declared
  std::string sigma_source;
  double chi2 = NAN, chi2_p = NAN;
  double bias_z = 0, bias_p = 1;
  std::vector<Structure> st;  // sorted by p_value
  bool noise_consistent = false;
};

// Structure `s` is significant (Bonferroni over the n_vars variables and the mean offset).
inline bool significant(const Structure& s, std::size_t n_vars)
{
  return s.p_value * (n_vars + 1) < kAlpha;
}

// An effect of the model being built.
struct Added {
  Effect effect;
  double value = NAN;  // fitted parameter (NaN: none)
};

// Everything the report shows, as the loop left it.
struct Findings {
  const Dataset& d;
  const std::vector<Variable>& vars;
  const std::vector<bool>& use;  // rows the final model is scored on
  const Analysis& before;        // the starting model
  const Analysis& after;         // the final model
  double sigma_scalar;           // the noise level fitted with when none is declared
  double heldout_before, heldout_after;
  const std::vector<double>& pred_before;
  const std::vector<double>& pred_after;
  const std::vector<Added>& added;
  const std::vector<JsonObject>& iterations;
  const std::vector<JsonObject>& effects_added;
  const std::vector<JsonObject>& failed_rows;
  int k_folds;
  long simulations;
  double simulation_seconds;
};

// DIR/report.json.
void write_report_json(const std::string& out_dir, const Findings& f);
// DIR/residuals_before.png, residuals_after.png and parity.png.
void write_figures(const std::string& out_dir, const Findings& f);
// DIR/report.md, for a person.
void write_report_md(const std::string& out_dir, const Findings& f);

}  // namespace cakeflow::calib
