// host/calibrate_stats.hpp -- the statistics of the closed loop (issue 5): error metrics, tests of
// residual structure against a variable, the chi-square test against the noise, and the 1-D fits.
// Plain functions on vectors; deterministic (permutations come from a seeded minstd_rand).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cakeflow::calib {

// Residual r = model - measured. rmse, mape (mean |r / measured| in %), bias (mean r), max |r|.
struct Metrics {
  double rmse = 0, mape = 0, bias = 0, max_abs = 0;
  long n = 0;
};
Metrics metrics(const std::vector<double>& measured, const std::vector<double>& model);

// Average ranks (ties share their mean rank), 1-based.
std::vector<double> ranks(const std::vector<double>& x);
// Spearman's rank correlation of x and y (0 when either is constant).
double spearman(const std::vector<double>& x, const std::vector<double>& y);

// A smooth 1-D description of r(x): weighted least squares on 1, t, t^2 with t the variable
// centred and scaled, or its log10 (the better of the two, when positive and spanning more than a
// decade). Returns the fraction of the weighted variance of r about its weighted mean it explains.
double smooth_explained_fraction(const std::vector<double>& x, const std::vector<double>& r,
                                 const std::vector<double>& w, bool* log_axis = nullptr);

struct Structure {
  std::string variable;
  std::string test = "spearman";  // spearman (a numeric variable) | kruskal_wallis (a text one)
  double statistic = 0;           // Spearman rho of residual vs variable; Kruskal-Wallis H
  double p_value = 1;             // permutation p of the smooth fit's explained fraction
  double rank_p_value = 1;        // permutation p of |rho|
  double explained_fraction = 0;  // of the residual variance about its mean, by the smooth fit
  bool log_axis = false;
  // Kruskal-Wallis only: the groups tested (those with >= kMinGroupRows rows), the rows in them,
  // how p was found (chi2 | permutation | not tested) and why a column was not tested.
  int groups = 0;
  long rows_tested = 0;
  std::string p_method;
  std::string note;
};

// A text column's group needs this many rows to enter the rank test (one row has no spread).
constexpr long kMinGroupRows = 2;
// Every tested group this large: p from chi-square (k - 1 dof); else from permutations.
constexpr long kChi2GroupRows = 5;

// Kruskal-Wallis H of r across the groups given by `labels`, corrected for ties:
// H = [12 / (N (N + 1)) sum_g R_g^2 / n_g - 3 (N + 1)] / [1 - sum_t (t^3 - t) / (N^3 - N)],
// R_g the rank sum of group g (average ranks). 0 when every r is tied or there is one group.
double kruskal_wallis_h(const std::vector<std::string>& labels, const std::vector<double>& r);
// Tests whether r differs between the groups of a text variable: Kruskal-Wallis H over the groups of
// >= kMinGroupRows rows (the others are left out); at least 2 such groups or it is not tested
// (p = 1, with a note). p from chi-square with (groups - 1) dof when every tested group has
// >= kChi2GroupRows rows, else from n_perm shuffles of r over the tested rows. explained_fraction:
// the share of the weighted residual variance between the group means.
Structure category_test(const std::string& name, const std::vector<std::string>& labels,
                        const std::vector<double>& r, const std::vector<double>& w, int n_perm,
                        std::uint32_t seed);
// Tests whether r follows x: permutation tests (n_perm shuffles of r) of the smooth fit's explained
// fraction and of |Spearman rho|; the reported p_value is the smaller of the two times 2 (Bonferroni
// over the two statistics).
Structure structure_test(const std::string& name, const std::vector<double>& x,
                         const std::vector<double>& r, const std::vector<double>& w, int n_perm,
                         std::uint32_t seed);

// Upper tail Q(a, x) of the regularised incomplete gamma function; chi-square survival
// P(X > chi2 | dof) = Q(dof / 2, chi2 / 2).
double gamma_q(double a, double x);
double chi2_sf(double chi2, double dof);
// Two-sided normal p-value of z.
double normal_two_sided(double z);

// Noise estimate from the residuals alone: the von Neumann successive-difference estimate
// sqrt(sum (r[i+1] - r[i])^2 / (2 (n - 1))) with r ordered by `order` (a smooth trend in that
// variable then barely inflates it).
double successive_difference_sigma(const std::vector<double>& r, const std::vector<double>& order);

// Monotone piecewise-cubic (Fritsch-Carlson) interpolation of y(x) at t; x strictly increasing.
// Outside [x0, xn] the end value is held.
double pchip(const std::vector<double>& x, const std::vector<double>& y, double t);

}  // namespace cakeflow::calib
