// host/calibrate_stats.cpp -- statistics of the closed loop (see calibrate_stats.hpp).
#include "calibrate_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include <Eigen/Dense>

namespace cakeflow::calib {

Metrics metrics(const std::vector<double>& measured, const std::vector<double>& model)
{
  Metrics m;
  double s2 = 0, sa = 0, sb = 0;
  long nm = 0;
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (!std::isfinite(model[i]) || !std::isfinite(measured[i])) continue;
    const double r = model[i] - measured[i];
    s2 += r * r;
    sb += r;
    m.max_abs = std::max(m.max_abs, std::fabs(r));
    if (measured[i] != 0.0) {
      sa += std::fabs(r / measured[i]);
      ++nm;
    }
    ++m.n;
  }
  if (m.n > 0) {
    m.rmse = std::sqrt(s2 / m.n);
    m.bias = sb / m.n;
  }
  m.mape = nm > 0 ? 100.0 * sa / nm : 0.0;
  return m;
}

std::vector<double> ranks(const std::vector<double>& x)
{
  const std::size_t n = x.size();
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && x[idx[j + 1]] == x[idx[i]]) ++j;
    const double mean = 0.5 * (i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[idx[k]] = mean;
    i = j + 1;
  }
  return r;
}

namespace {

double pearson(const std::vector<double>& a, const std::vector<double>& b)
{
  const std::size_t n = a.size();
  if (n < 2) return 0.0;
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (saa <= 0 || sbb <= 0) return 0.0;
  return sab / std::sqrt(saa * sbb);
}

// The abscissa of the smooth fit, centred and scaled to [-1, 1]: the variable itself, or its log10.
std::vector<double> fit_axis(const std::vector<double>& x, bool log_axis)
{
  std::vector<double> t(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) t[i] = log_axis ? std::log10(x[i]) : x[i];
  const double tlo = *std::min_element(t.begin(), t.end());
  const double thi = *std::max_element(t.begin(), t.end());
  const double mid = 0.5 * (tlo + thi), half = 0.5 * (thi - tlo);
  for (double& v : t) v = half > 0 ? (v - mid) / half : 0.0;
  return t;
}

// A log axis is tried too for a positive variable spanning more than a decade.
bool log_candidate(const std::vector<double>& x)
{
  const double lo = *std::min_element(x.begin(), x.end());
  const double hi = *std::max_element(x.begin(), x.end());
  return lo > 0.0 && hi / lo > 10.0;
}

// Weighted quadratic fit of r on the prepared abscissa t: explained fraction about the mean.
double quad_ef(const std::vector<double>& t, const std::vector<double>& r,
               const std::vector<double>& w)
{
  const int n = static_cast<int>(t.size());
  // With fewer than 5 points a quadratic interpolates noise: fall back to a straight line.
  const int p = n >= 5 ? 3 : (n >= 3 ? 2 : 1);
  double sw = 0, swr = 0;
  for (int i = 0; i < n; ++i) {
    sw += w[i];
    swr += w[i] * r[i];
  }
  const double mean = sw > 0 ? swr / sw : 0.0;
  double sst = 0;
  for (int i = 0; i < n; ++i) sst += w[i] * (r[i] - mean) * (r[i] - mean);
  if (!(sst > 0) || p == 1) return 0.0;
  Eigen::MatrixXd A(n, p);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double sq = std::sqrt(w[i]);
    A(i, 0) = sq;
    A(i, 1) = sq * t[i];
    if (p > 2) A(i, 2) = sq * t[i] * t[i];
    b(i) = sq * r[i];
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  const double sse = (A * c - b).squaredNorm();
  return std::clamp(1.0 - sse / sst, 0.0, 1.0);
}

// The better of the linear-axis and (where it applies) log-axis fits; the permutation test applies
// the same choice to every shuffle, so its p-value accounts for it.
double best_ef(const std::vector<double>& tl, const std::vector<double>* tg,
               const std::vector<double>& r, const std::vector<double>& w, bool* used_log)
{
  const double a = quad_ef(tl, r, w);
  const double b = tg ? quad_ef(*tg, r, w) : -1.0;
  if (used_log) *used_log = b > a;
  return std::max(a, b);
}

}  // namespace

double spearman(const std::vector<double>& x, const std::vector<double>& y)
{
  return pearson(ranks(x), ranks(y));
}

double smooth_explained_fraction(const std::vector<double>& x, const std::vector<double>& r,
                                 const std::vector<double>& w, bool* log_axis)
{
  if (x.size() < 3) return 0.0;
  const std::vector<double> tl = fit_axis(x, false);
  const bool lg = log_candidate(x);
  const std::vector<double> tg = lg ? fit_axis(x, true) : std::vector<double>();
  return best_ef(tl, lg ? &tg : nullptr, r, w, log_axis);
}

Structure structure_test(const std::string& name, const std::vector<double>& x,
                         const std::vector<double>& r, const std::vector<double>& w, int n_perm,
                         std::uint32_t seed)
{
  Structure s;
  s.variable = name;
  const std::size_t n = x.size();
  if (n < 3) return s;
  const double xlo = *std::min_element(x.begin(), x.end());
  const double xhi = *std::max_element(x.begin(), x.end());
  if (!(xhi > xlo)) return s;  // a constant variable carries no structure
  const std::vector<double> tl = fit_axis(x, false);
  const bool lg = log_candidate(x);
  const std::vector<double> tg = lg ? fit_axis(x, true) : std::vector<double>();
  const std::vector<double>* tgp = lg ? &tg : nullptr;
  const std::vector<double> rx = ranks(x);
  s.statistic = pearson(rx, ranks(r));
  s.explained_fraction = best_ef(tl, tgp, r, w, &s.log_axis);
  // Permute the residuals (with their weights) against the variable.
  std::minstd_rand gen(seed ? seed : 1u);
  std::vector<std::size_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::vector<double> rp(n), wp(n);
  long ge_ef = 0, ge_rho = 0;
  for (int k = 0; k < n_perm; ++k) {
    std::shuffle(perm.begin(), perm.end(), gen);
    for (std::size_t i = 0; i < n; ++i) {
      rp[i] = r[perm[i]];
      wp[i] = w[perm[i]];
    }
    if (best_ef(tl, tgp, rp, wp, nullptr) >= s.explained_fraction - 1e-12) ++ge_ef;
    if (std::fabs(pearson(rx, ranks(rp))) >= std::fabs(s.statistic) - 1e-12) ++ge_rho;
  }
  const double p_ef = (1.0 + ge_ef) / (1.0 + n_perm);
  s.rank_p_value = (1.0 + ge_rho) / (1.0 + n_perm);
  s.p_value = std::min(1.0, 2.0 * std::min(p_ef, s.rank_p_value));
  return s;
}

double kruskal_wallis_h(const std::vector<std::string>& labels, const std::vector<double>& r)
{
  const std::size_t n = r.size();
  if (n < 2) return 0.0;
  const std::vector<double> rk = ranks(r);
  std::map<std::string, std::pair<double, long>> g;  // label -> (rank sum, rows)
  for (std::size_t i = 0; i < n; ++i) {
    g[labels[i]].first += rk[i];
    ++g[labels[i]].second;
  }
  if (g.size() < 2) return 0.0;
  const double N = static_cast<double>(n);
  double s = 0;
  for (const auto& [label, v] : g) s += v.first * v.first / v.second;
  const double h0 = 12.0 / (N * (N + 1.0)) * s - 3.0 * (N + 1.0);
  // Ties: sum over groups of equal r of t^3 - t.
  std::vector<double> sorted = r;
  std::sort(sorted.begin(), sorted.end());
  double ties = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && sorted[j + 1] == sorted[i]) ++j;
    const double t = static_cast<double>(j - i + 1);
    ties += t * t * t - t;
    i = j + 1;
  }
  const double c = 1.0 - ties / (N * N * N - N);
  return c > 0 ? std::max(0.0, h0 / c) : 0.0;
}

Structure category_test(const std::string& name, const std::vector<std::string>& labels,
                        const std::vector<double>& r, const std::vector<double>& w, int n_perm,
                        std::uint32_t seed)
{
  Structure s;
  s.variable = name;
  s.test = "kruskal_wallis";
  std::map<std::string, long> size;
  for (const auto& l : labels) ++size[l];
  std::vector<std::string> lt;
  std::vector<double> rt, wt;
  long smallest = 0;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (size[labels[i]] >= kMinGroupRows) {
      lt.push_back(labels[i]);
      rt.push_back(r[i]);
      wt.push_back(w[i]);
    }
  for (const auto& [l, k] : size)
    if (k >= kMinGroupRows) {
      ++s.groups;
      smallest = smallest == 0 ? k : std::min(smallest, k);
    }
  s.rows_tested = static_cast<long>(rt.size());
  if (s.groups < 2) {
    s.p_method = "not tested";
    s.note = std::to_string(size.size()) + " groups, " + std::to_string(s.groups) +
             " of them with >= " + std::to_string(kMinGroupRows) + " rows (2 needed)";
    return s;
  }
  s.statistic = kruskal_wallis_h(lt, rt);
  // Share of the weighted variance between the group means.
  std::map<std::string, std::pair<double, double>> gm;  // label -> (sum w r, sum w)
  double sw = 0, swr = 0;
  for (std::size_t i = 0; i < rt.size(); ++i) {
    gm[lt[i]].first += wt[i] * rt[i];
    gm[lt[i]].second += wt[i];
    sw += wt[i];
    swr += wt[i] * rt[i];
  }
  const double mean = sw > 0 ? swr / sw : 0.0;
  double sst = 0, ssb = 0;
  for (std::size_t i = 0; i < rt.size(); ++i) sst += wt[i] * (rt[i] - mean) * (rt[i] - mean);
  for (const auto& [l, v] : gm)
    if (v.second > 0) ssb += v.second * (v.first / v.second - mean) * (v.first / v.second - mean);
  s.explained_fraction = sst > 0 ? std::clamp(ssb / sst, 0.0, 1.0) : 0.0;
  const double p_chi2 = chi2_sf(s.statistic, s.groups - 1.0);
  if (smallest >= kChi2GroupRows) {
    s.p_method = "chi2";
    s.p_value = p_chi2;
  } else {
    s.p_method = "permutation";
    std::minstd_rand gen(seed ? seed : 1u);
    std::vector<double> rp = rt;
    long ge = 0;
    for (int k = 0; k < n_perm; ++k) {
      std::shuffle(rp.begin(), rp.end(), gen);
      if (kruskal_wallis_h(lt, rp) >= s.statistic - 1e-12) ++ge;
    }
    s.p_value = (1.0 + ge) / (1.0 + n_perm);
  }
  s.rank_p_value = s.p_value;
  return s;
}

double gamma_q(double a, double x)
{
  if (x <= 0.0) return 1.0;
  if (x < a + 1.0) {
    // Series for P(a, x).
    double sum = 1.0 / a, term = sum;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-15) break;
    }
    const double p = sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
    return std::clamp(1.0 - p, 0.0, 1.0);
  }
  // Continued fraction for Q(a, x) (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < 1e-15) break;
  }
  return std::clamp(std::exp(-x + a * std::log(x) - std::lgamma(a)) * h, 0.0, 1.0);
}

double chi2_sf(double chi2, double dof) { return dof > 0 ? gamma_q(0.5 * dof, 0.5 * chi2) : 1.0; }

double normal_two_sided(double z) { return std::erfc(std::fabs(z) / std::sqrt(2.0)); }

double successive_difference_sigma(const std::vector<double>& r, const std::vector<double>& order)
{
  const std::size_t n = r.size();
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return order[a] < order[b]; });
  double s = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double d = r[idx[i + 1]] - r[idx[i]];
    s += d * d;
  }
  return std::sqrt(s / (2.0 * (n - 1)));
}

double pchip(const std::vector<double>& x, const std::vector<double>& y, double t)
{
  const std::size_t n = x.size();
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  if (n == 1 || t <= x.front()) return y.front();
  if (t >= x.back()) return y.back();
  std::vector<double> h(n - 1), del(n - 1), m(n);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = x[i + 1] - x[i];
    del[i] = (y[i + 1] - y[i]) / h[i];
  }
  m[0] = del[0];
  m[n - 1] = del[n - 2];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (del[i - 1] * del[i] <= 0.0) {
      m[i] = 0.0;
    } else {
      const double w1 = 2 * h[i] + h[i - 1], w2 = h[i] + 2 * h[i - 1];
      m[i] = (w1 + w2) / (w1 / del[i - 1] + w2 / del[i]);
    }
  }
  std::size_t k = std::upper_bound(x.begin(), x.end(), t) - x.begin() - 1;
  const double s = (t - x[k]) / h[k];
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  return h00 * y[k] + h10 * h[k] * m[k] + h01 * y[k + 1] + h11 * h[k] * m[k + 1];
}

}  // namespace cakeflow::calib
