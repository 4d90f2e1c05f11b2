// Validation of the coupled solver on one settling sphere (issue 4 (a), (b); reference sec. 4.3.1.1,
// Fig. 4.2), run through cases/settling.toml exactly as a user would:
//   validate_settling zro2_ethanol OUT   250 um ZrO2 in ethanol, h/d_p = 3: within 3 % of
//                                        Turton-Clark (Eq. 3.4), 8.19 cm/s
//   validate_settling zro2_water OUT     442.37 um ZrO2 in water, h/d_p = 3: within 3 % of 15.37 cm/s
//   validate_settling sweep OUT          250 um in ethanol at h/d_p = 1, 2, 2.5, 3, 5: writes
//                                        OUT/settling_sweep.md (compare Fig. 4.2); no bound
// The 3 % bound is the issue's; Turton-Clark itself fits measured data within a few per cent.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

double key(const std::string& json, const std::string& k) { return cftest::summary_number(json, k); }

struct Run {
  double terminal, turton_clark, ratio, wall;
  bool reached;
};

Run run(const std::vector<std::string>& sets, const std::string& out)
{
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/settling.toml", sets);
  RunOptions o;
  o.quiet = true;
  o.out_dir = out;
  const std::string s = run_case(c, o);
  return {key(s, "terminal_velocity"), key(s, "turton_clark_velocity"), key(s, "cell_size_ratio"),
          key(s, "wall_time"), s.find("\"terminal_reached\": true") != std::string::npos};
}

int check(const char* name, const Run& r, double expected)
{
  const double err = r.terminal / expected - 1.0;
  std::printf("%s: terminal velocity %.5f m/s (h/d_p %.2f, plateau %s), Turton-Clark %.5f m/s, "
              "reference %.4f m/s: %+.2f %% (bound 3 %%), %.1f s\n",
              name, r.terminal, r.ratio, r.reached ? "yes" : "no", r.turton_clark, expected,
              100.0 * err, r.wall);
  return (std::fabs(err) <= 0.03 && r.reached) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv)
{
  if (argc < 3) {
    std::fprintf(stderr, "usage: validate_settling zro2_ethanol|zro2_water|sweep OUTDIR\n");
    return 2;
  }
  const std::string what = argv[1], out = argv[2];
  std::filesystem::create_directories(out);
  if (what == "zro2_ethanol") return check(what.c_str(), run({}, out + "/zro2_ethanol"), 0.0819);
  if (what == "zro2_water") {
    // 442.37 um in water; the same 30 d x 30 d x 90 d box, released at 80 d.
    const double d = 442.37e-6;
    auto num = [](double v) {
      char b[32];
      std::snprintf(b, sizeof b, "%.9g", v);
      return std::string(b);
    };
    const std::vector<std::string> sets = {
        "species.particle.diameter=" + num(d), "fluid.density=1000", "fluid.viscosity=1e-3",
        "domain.size=[" + num(30 * d) + "," + num(30 * d) + "," + num(90 * d) + "]",
        "domain.cell_size=" + num(3 * d), "experiment.release_height=" + num(80 * d)};
    return check(what.c_str(), run(sets, out + "/zro2_water"), 0.1537);
  }
  if (what == "sweep") {
    std::ofstream t(out + "/settling_sweep.md");
    t << "| h/d_p | terminal velocity [cm/s] | vs Turton-Clark 8.19 cm/s | reference DEM-CFD (Fig. 4.2) |\n"
         "|---|---|---|---|\n";
    const char* ref[] = {"rising, oscillating", "oscillating", "8.38", "8.17", "8.38"};
    const double h_over_d[] = {1.0, 2.0, 2.5, 3.0, 5.0};
    for (int i = 0; i < 5; ++i) {
      char h[32];
      std::snprintf(h, sizeof h, "%.9g", h_over_d[i] * 250e-6);
      const Run r = run({std::string("domain.cell_size=") + h}, out + "/sweep_" + std::to_string(i));
      std::printf("h/d_p %.1f: %.5f m/s (%+.2f %%), %.1f s\n", h_over_d[i], r.terminal,
                  100.0 * (r.terminal / 0.0819 - 1.0), r.wall);
      char line[256];
      std::snprintf(line, sizeof line, "| %.1f | %.3f%s | %+.1f %% | %s |\n", h_over_d[i],
                    100.0 * r.terminal, r.reached ? "" : " (no plateau)",
                    100.0 * (r.terminal / 0.0819 - 1.0), ref[i]);
      t << line;
    }
    std::printf("table written to %s/settling_sweep.md\n", out.c_str());
    return 0;
  }
  std::fprintf(stderr, "validate_settling: unknown study '%s'\n", what.c_str());
  return 2;
}
