// Validation of the coupled solver on a DEM-made bed (issue 4 (c), (e); reference sec. 4.3.1.2,
// Table 4.3), through cases/fixed_bed_dem.toml:
//   validate_fixed_bed dem OUT     3000 ZrO2 spheres poured dry, ethanol at 1e-3 m/s, h/d_p = 3:
//     (c) pressure_drop_per_height within 2 % of Eq. 4.1 at the bed's own void_fraction_top;
//     (e) the fluid force on the particles (drag + pressure, less buoyancy) equals dP A within 1 %.
//   validate_fixed_bed sweep OUT   the h/d_p = 2, 2.5, 3, 5 table (compare Table 4.3) on one bed of
//     18,750 spheres in a 30 d x 30 d x 60 d box (poured once, then reused with --restart);
//     writes OUT/fixed_bed_sweep.md; no bound.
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

double key(const std::string& json, const std::string& k)
{
  return cftest::summary_number(json, k);
}

std::string run(const std::vector<std::string>& sets, const std::string& out,
                const std::string& restart = "")
{
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/fixed_bed_dem.toml", sets);
  RunOptions o;
  o.quiet = true;
  o.out_dir = out;
  o.restart = restart;
  return run_case(c, o);
}

}  // namespace

int main(int argc, char** argv)
{
  if (argc < 3) {
    std::fprintf(stderr, "usage: validate_fixed_bed dem|sweep OUTDIR\n");
    return 2;
  }
  const std::string what = argv[1], out = argv[2];
  std::filesystem::create_directories(out);
  if (what == "dem") {
    const std::string s = run({}, out + "/fixed_bed_dem");
    const double dp = key(s, "pressure_drop_per_height"),
                 ergun = key(s, "ergun_pressure_drop_per_height");
    const double f = key(s, "fluid_force_on_particles"), fp = key(s, "pressure_force");
    const double ec = dp / ergun - 1.0, ee = f / fp - 1.0;
    std::printf("(c) dp/H %.1f Pa/m, Eq. 4.1 at eps_top %.4f: %.1f Pa/m, %+.2f %% (bound 2 %%)\n",
                dp, key(s, "void_fraction_top"), ergun, 100 * ec);
    std::printf("(e) fluid force on the particles %.4e N, dP A %.4e N: %+.3f %% (bound 1 %%)\n", f,
                fp, 100 * ee);
    std::printf("    void_fraction_bulk %.4f, bed height %.3e m, steady %s, wall time %.1f s\n",
                key(s, "void_fraction_bulk"), key(s, "bed_height"),
                s.find("\"steady\": true") != std::string::npos ? "yes" : "no",
                key(s, "wall_time"));
    return (std::fabs(ec) <= 0.02 && std::fabs(ee) <= 0.01) ? 0 : 1;
  }
  if (what == "sweep") {
    const double d = 250e-6;
    const std::vector<std::string> box = {"domain.size=[7.5e-3,7.5e-3,15e-3]",
                                          "species.particle.count=18750",
                                          "insertion.region_max=[7.5e-3,7.5e-3,14.9e-3]"};
    std::ofstream t(out + "/fixed_bed_sweep.md");
    t << "| h/d_p | dp/H [Pa/m] | Eq. 4.1 at eps_top [Pa/m] | error | reference DEM-CFD (Table 4.3) |\n"
         "|---|---|---|---|---|\n";
    const double ratios[] = {2.0, 2.5, 3.0, 5.0};
    const char* ref[] = {"16526.22 (5.23 %)", "16945.18 (2.82 %)", "17398.92 (0.22 %)",
                         "17405.09 (0.18 %)"};
    std::string bed;
    for (int i = 0; i < 4; ++i) {
      std::vector<std::string> sets = box;
      char h[64];
      std::snprintf(h, sizeof h, "domain.cell_size=%.9g", ratios[i] * d);
      sets.push_back(h);
      const std::string dir = out + "/fixed_bed_sweep_" + std::to_string(i);
      const std::string s = run(sets, dir, bed);
      if (bed.empty()) bed = dir + "/bed/checkpoint.h5";
      const double dp = key(s, "pressure_drop_per_height"),
                   ergun = key(s, "ergun_pressure_drop_per_height");
      std::printf("h/d_p %.1f: dp/H %.1f Pa/m, Eq. 4.1 %.1f Pa/m (%+.2f %%)\n", ratios[i], dp,
                  ergun, 100 * (dp / ergun - 1));
      char line[256];
      std::snprintf(line, sizeof line, "| %.1f | %.1f | %.1f | %+.2f %% | %s |\n", ratios[i], dp,
                    ergun, 100 * (dp / ergun - 1), ref[i]);
      t << line;
    }
    std::printf("table written to %s/fixed_bed_sweep.md\n", out.c_str());
    return 0;
  }
  std::fprintf(stderr, "validate_fixed_bed: unknown study '%s'\n", what.c_str());
  return 2;
}
