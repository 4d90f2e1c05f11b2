// Validation of `cakeflow calibrate` (issue 5): synthetic datasets made by running the engine with an
// effect switched on that the dataset does not declare, plus Gaussian noise of known sigma (seeded),
// then the loop is run from the template WITHOUT that effect. It must
//   - name the right effect,
//   - recover its parameter: the true value inside the reported 95 % interval (2 sigma),
//   - bring the held-out RMSE within 1.5 sigma (the bound; an unbiased model scores ~1 sigma),
// and a pure-noise dataset must end with no effect added, a dataset whose residual follows an extra
// column nothing covers must end with that column under `unexplained`.
//
//   validate_calibrate SCENARIO OUT_DIR CAKEFLOW_EXE     SCENARIO: lubrication | noise |
//                          extra_variable | wall_hindrance | ergun_inertial | adhesion (long)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "calibrate.hpp"
#include "case.hpp"
#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

struct Scenario {
  std::string template_case, experiment, observable;
  std::vector<std::string> effect_sets;                      // what made the data (the "truth")
  std::vector<std::pair<std::string, std::string>> columns;  // column -> case key
  std::vector<std::vector<double>> rows;                     // values of the mapped columns
  std::vector<std::string> extra_names;
  std::vector<std::vector<double>> extra;  // per row
  std::vector<std::string> per_row_truth;  // e.g. drag.column_diameter=<extra D>
  double sigma = 0.0;
  bool relative = false;  // sigma is relative to the value (1 sigma = sigma x y)
  double (*extra_effect)(const std::vector<double>&) = nullptr;  // added to the data, not modelled
};

std::string num(double v)
{
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// Runs the truth for every row, adds the noise, writes DIR/data.csv and DIR/data.meta.toml.
void make_dataset(const Scenario& s, const std::string& dir, const std::string& name, unsigned seed)
{
  std::filesystem::create_directories(dir);
  std::mt19937 gen(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::ofstream csv(dir + "/data.csv");
  for (const auto& [c, k] : s.columns) csv << c << ",";
  for (const auto& e : s.extra_names) csv << e << ",";
  csv << "y,y_err\n";
  for (std::size_t i = 0; i < s.rows.size(); ++i) {
    std::vector<std::string> sets = s.effect_sets;
    for (std::size_t k = 0; k < s.columns.size(); ++k)
      sets.push_back(s.columns[k].second + "=" + num(s.rows[i][k]));
    if (!s.per_row_truth.empty()) sets.push_back(s.per_row_truth[0] + "=" + num(s.extra[i][0]));
    const Case c = load_case(s.template_case, sets);
    RunOptions o;
    o.quiet = true;
    o.threads = 1;
    o.out_dir = dir + "/truth_" + std::to_string(i);
    const double y0 = cftest::summary_number(run_case(c, o), s.observable);
    std::filesystem::remove_all(o.out_dir);
    const double sig = s.relative ? s.sigma * y0 : s.sigma;
    double y = y0 + sig * noise(gen);
    if (s.extra_effect) y += s.extra_effect(s.extra[i]);
    for (double v : s.rows[i]) csv << num(v) << ",";
    for (double v : s.extra.empty() ? std::vector<double>{} : s.extra[i]) csv << num(v) << ",";
    csv << num(y) << "," << num(sig) << "\n";
  }
  std::ofstream meta(dir + "/data.meta.toml");
  meta << "[dataset]\nname = \"" << name << "\"\nexperiment = \"" << s.experiment << "\"\ncase = \""
       << s.template_case << "\"\nobservable = \"" << s.observable
       << "\"\nobservable_column = \"y\"\nuncertainty_column = \"y_err\"\n[columns]\n";
  for (const auto& [c, k] : s.columns) meta << c << " = \"" << k << "\"\n";
}

}  // namespace

// What a scenario's calibration must find.
struct Expectation {
  std::string effect, key,
      unexplained;    // the effect added first, its key, a variable left unexplained
  double value = 0;   // the true value of key
  bool none = false;  // no effect may be added
};

// The synthetic data of scenario `which` and what calibrating it must find; false if unknown.
bool build_scenario(const std::string& which, const std::string& src, Scenario& s, Expectation& w)
{
  const std::vector<double> speeds = {0.1, 0.15, 0.2, 0.3, 0.45, 0.7, 1.1, 1.8};
  if (which == "lubrication" || which == "noise" || which == "extra_variable") {
    // Restitution in ethanol of a 500 um ZrO2 sphere launched at the wall (St 31-550; below St ~90
    // the amplification, which fades at low Re, tells amplified from classical lubrication), template
    // without lubrication; sigma 0.02 is the scatter of Fig. 4.3's measurements.
    s.template_case = src + "/cases/calibrate/restitution/collision_without_lubrication.toml";
    s.experiment = "collision";
    s.observable = "restitution";
    s.columns = {{"v", "experiment.impact_velocity"}};
    for (double v : speeds) s.rows.push_back({v});
    s.sigma = 0.02;
    s.extra_names = {"temperature"};
    // A temperature column in a shuffled order, uncorrelated with the speed.
    const double temps[] = {31, 18, 42, 25, 12, 37, 22, 46};
    for (double t : temps) s.extra.push_back({t});
    if (which == "lubrication") {
      s.effect_sets = {"lubrication.enabled=true", "lubrication.amplification=true",
                       "lubrication.roughness=0.01"};
      w.effect = "lubrication_amplified";
      w.key = "lubrication.roughness";
      w.value = 0.01;
    } else if (which == "noise") {
      w.none = true;
    } else {
      // The residual follows temperature (e.g. a viscosity the template holds fixed): 0.006 per K,
      // +-0.1 over the range, 5 sigma; no candidate acts through a temperature.
      s.extra_effect = [](const std::vector<double>& x) { return 0.006 * (x[0] - 29.0); };
      w.none = true;
      w.unexplained = "temperature";
    }
  } else if (which == "wall_hindrance") {
    // Settling of ZrO2 spheres in ethanol in bounded columns of diameter D (an extra column the
    // meta does not map): the truth multiplies the drag by Francis's wall factor with n = 4.
    s.template_case = src + "/tests/calibrate/settling_small.toml";
    s.experiment = "settling";
    s.observable = "terminal_velocity";
    s.columns = {{"d", "species.particle.diameter"}};
    const double d[] = {150e-6, 200e-6, 250e-6, 300e-6, 175e-6, 225e-6, 275e-6, 325e-6};
    const double D[] = {2.0e-3, 6.0e-3, 1.6e-3, 10e-3, 1.2e-3, 4e-3, 2.5e-3, 3.0e-3};
    for (int i = 0; i < 8; ++i) {
      s.rows.push_back({d[i]});
      s.extra.push_back({D[i]});
    }
    s.extra_names = {"D_column"};
    s.per_row_truth = {"drag.column_diameter"};
    s.effect_sets = {"drag.wall_exponent=4"};
    s.sigma = 1e-3;  // 1 mm/s: a camera's resolution of a few-cm/s settling speed
    w.effect = "wall_hindrance";
    w.key = "drag.wall_exponent";
    w.value = 4.0;
  } else if (which == "ergun_inertial") {
    // Flow through a prescribed bed (eps 0.403, 250 um, ethanol) at U = 1e-3 .. 0.1 m/s (Re_p
    // 0.2-18); the truth is Ergun with a rough bed's inertial coefficient B = 3.0 (Eq. 2.31), the
    // template Beetstra; sigma 2 % of dp/H (a differential pressure transducer).
    s.template_case = src + "/cases/fixed_bed.toml";
    s.experiment = "fixed_bed";
    s.observable = "pressure_drop_per_height";
    s.columns = {{"U", "fluid.inlet_velocity"}};
    for (double u : {1e-3, 2e-3, 4e-3, 7e-3, 1.2e-2, 2e-2, 3.5e-2, 6e-2, 1e-1})
      s.rows.push_back({u});
    s.effect_sets = {"drag.model=ergun", "drag.inertial_coefficient=3.0"};
    s.sigma = 0.02;
    s.relative = true;
    w.effect = "ergun_inertial";
    w.key = "drag.inertial_coefficient";
    w.value = 3.0;
  } else if (which == "adhesion") {
    // Cakes of 1000 glass spheres of 40-160 um (the template of cases/calibrate/adhesion/, box in
    // diameters, dt scaled with d) made with W_a = 3 mJ/m^2; adhesion raises the fine cakes most.
    // sigma 0.01: above the seed-to-seed scatter of these cakes' top-height void fraction.
    s.template_case = src + "/cases/calibrate/adhesion/cake_without_adhesion.toml";
    s.experiment = "packing";
    s.observable = "void_fraction_top";
    s.columns = {{"d", "species.particle.diameter"}, {"dt", "time.dt"}};
    for (double d : {40e-6, 60e-6, 80e-6, 120e-6, 160e-6}) s.rows.push_back({d, 2e-7 * d / 40e-6});
    s.effect_sets = {"interaction.work_of_adhesion=0.003"};
    s.sigma = 0.01;
    w.effect = "jkr_adhesion";
    w.key = "interaction.work_of_adhesion";
    w.value = 0.003;
  } else {
    return false;
  }
  return true;
}

// 1 if the calibration missed what the scenario expects (the reasons printed), else 0.
int check(const std::string& which, const Scenario& s, const Expectation& w,
          const calib::CalibrationResult& r)
{
  int fail = 0;
  if (w.none && !r.effects.empty()) {
    std::printf("FAIL: an effect was added to data that holds none the library covers\n");
    fail = 1;
  }
  if (!w.effect.empty()) {
    if (r.effects.empty() || r.effects.front().name != w.effect) {
      std::printf("FAIL: expected %s to be added first\n", w.effect.c_str());
      fail = 1;
    } else {
      const auto& e = r.effects.front();
      if (!(w.value >= e.lo95 && w.value <= e.hi95)) {
        std::printf("FAIL: the true %s = %g is outside the reported 95 %% interval\n",
                    w.key.c_str(), w.value);
        fail = 1;
      }
    }
    const double sig = s.relative ? s.sigma * r.rms_measured : s.sigma;  // rms of the rows' sigma
    if (!(r.heldout_after <= 1.5 * sig)) {
      std::printf("FAIL: held-out RMSE %.4g above 1.5 sigma = %.4g\n", r.heldout_after, 1.5 * sig);
      fail = 1;
    }
  }
  if (!w.unexplained.empty()) {
    bool named = false;
    for (const auto& u : r.unexplained) named = named || u == w.unexplained;
    if (!named) {
      std::printf("FAIL: '%s' is not named under unexplained\n", w.unexplained.c_str());
      fail = 1;
    }
  }
  if (which == "noise" && !r.consistent_with_noise) {
    std::printf("FAIL: the pure-noise residual is not reported consistent with the noise\n");
    fail = 1;
  }
  return fail;
}

int main(int argc, char** argv)
{
  if (argc < 4) {
    std::fprintf(stderr, "usage: validate_calibrate SCENARIO OUT_DIR CAKEFLOW_EXE\n");
    return 2;
  }
  const std::string which = argv[1], out = std::string(argv[2]) + "/calibrate_" + which,
                    exe = argv[3];
  const std::string src = CAKEFLOW_SOURCE_DIR;
  std::filesystem::remove_all(out);
  Scenario s;
  Expectation w;
  if (!build_scenario(which, src, s, w)) {
    std::fprintf(stderr, "validate_calibrate: unknown scenario '%s'\n", which.c_str());
    return 2;
  }
  make_dataset(s, out, "synthetic " + which, 20261214u);

  calib::CalibrateOptions opt;
  opt.data = out + "/data.csv";
  opt.out_dir = out + "/report";
  opt.exe = exe;
  opt.quiet = true;
  calib::CalibrationResult r;
  const int rc = calib::calibrate(opt, &r);
  std::printf("scenario %s: exit %d; RMSE %.4g -> %.4g, held-out %.4g -> %.4g (sigma %.4g)\n",
              which.c_str(), rc, r.rmse_before, r.rmse_after, r.heldout_before, r.heldout_after,
              s.sigma);
  for (const auto& e : r.effects)
    std::printf("  added %s: %s = %.4g +- %.3g (95 %%: %.4g .. %.4g)\n", e.name.c_str(),
                e.key.c_str(), e.value, e.sigma, e.lo95, e.hi95);
  for (const auto& u : r.unexplained) std::printf("  unexplained: %s\n", u.c_str());
  const int fail = rc != 0 || check(which, s, w, r);
  std::printf("%s\n", fail ? "FAILED" : "passed");
  return fail;
}
