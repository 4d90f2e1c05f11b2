// Validation of hindered settling (issue 4 (f)) through cases/suspension.toml: 50 um glass in water
// (terminal Re 0.1) in a periodic 12 d cube at mean void fractions 0.67, 0.8, 0.9 and 0.95; the
// suspension velocity (zero volume flux frame) must lie within 10 % of Richardson-Zaki
// u_t eps^n with n = 4.65 (the low-Re limit; Re_t = 0.1 < 0.2) and u_t on the standard drag curve.
// 0.67 is the densest random non-overlapping insertion reaches in this box (random sequential
// addition jams near a solid fraction of 0.38). Writes OUT/suspension.md.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

int main(int argc, char** argv)
{
  const std::string out = argc > 1 ? argv[1] : "out";
  std::filesystem::create_directories(out);
  std::ofstream t(out + "/suspension.md");
  t << "| eps | suspension velocity [mm/s] | Richardson-Zaki [mm/s] | error |\n|---|---|---|---|\n";
  int failures = 0;
  for (int count : {1100, 660, 330, 165}) {
    const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/suspension.toml",
                             {"species.particle.count=" + std::to_string(count)});
    RunOptions o;
    o.quiet = true;
    o.out_dir = out + "/suspension_" + std::to_string(count);
    const std::string s = run_case(c, o);
    const double us = cftest::summary_number(s, "suspension_velocity"),
                 rz = cftest::summary_number(s, "richardson_zaki_velocity");
    const double e = cftest::summary_number(s, "void_fraction"), err = us / rz - 1.0;
    const bool ok = std::fabs(err) <= 0.10;
    if (!ok) ++failures;
    std::printf(
        "eps %.3f: suspension velocity %.4e m/s, Richardson-Zaki %.4e m/s (n %.2f): %+.1f %%%s\n",
        e, us, rz, cftest::summary_number(s, "richardson_zaki_exponent"), 100 * err,
        ok ? "" : "  OUT OF BOUNDS");
    char line[160];
    std::snprintf(line, sizeof line, "| %.3f | %.4f | %.4f | %+.1f %% |\n", e, 1e3 * us, 1e3 * rz,
                  100 * err);
    t << line;
  }
  std::printf("table written to %s/suspension.md; %d out of bounds\n", out.c_str(), failures);
  return failures == 0 ? 0 : 1;
}
