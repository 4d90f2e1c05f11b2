// Validation of hindered settling through cases/suspension.toml: 50 um glass in water (terminal
// Re 0.1) in a periodic 12 d cube at mean void fractions 0.67, 0.8, 0.9 and 0.95; 0.67 is the
// densest random non-overlapping insertion reaches in this box (random sequential addition jams
// near a solid fraction of 0.38). Writes OUT/suspension.md and .csv (OUT/suspension_beetstra.md and .csv).
//   validate_suspension OUT            issue 4 (f), Di Felice (the case's law): the suspension
//                                      velocity (zero volume flux frame) within 10 % of
//                                      Richardson-Zaki u_t eps^n, n = 4.65 (the low-Re limit;
//                                      Re_t = 0.1 < 0.2), u_t on the standard drag curve
//   validate_suspension OUT beetstra   issue 21 (6), Beetstra (the default of every cake case):
//                                      within 5 % of Beetstra's own Model-A prediction (below);
//                                      Richardson-Zaki printed alongside, not asserted
//
// Beetstra's Model-A prediction. In the box the mixture weight is held by the mean gradient
// G = rho_mix g (host/experiment_suspension.cpp), so each particle feels gravity rho_p V_p g, the
// mean-gradient force -V_p G (Eqs. 2.8-2.9 with the periodic remainder of the pressure averaging to
// zero) and the drag k V_p (u - v) (Eq. 2.10 per unit particle volume). At steady state
//   k |u - v| = (rho_p - rho_mix) g = eps (rho_p - rho_f) g,     rho_mix = eps rho_f + (1-eps) rho_p.
// In the frame of zero volume flux, eps u + (1 - eps) v = 0, the suspension velocity v_s = v - j
// obeys |u - v| = v_s / eps, and Beetstra's k = 18 mu eps F(eps, Re) / d^2 (Eq. 2.10, one size:
// p(y) = 1, Eq. 2.11) with Re = eps rho_f |u - v| d / mu = rho_f v_s d / mu (Eq. 2.14) gives
//   v_s = eps (rho_p - rho_f) g d^2 / (18 mu F(eps, Re)) = u_Stokes eps / F(eps, Re)     (*)
// (F of Eq. 2.13), solved by fixed point. At eps = 1 (*) is the isolated sphere, u_t = u_Stokes /
// F(1, Re_t), so v_s / u_t = eps F(1, Re_t) / F(eps, Re) ~ eps / F(eps) at this Re (F(1, 0.1) =
// 1.008). The 5 % bound (the issue's) covers what (*) leaves out: the particles sample their own
// local void fraction at their 29 points (sec. 2.6), which fluctuates about the box mean (F is
// convex in eps: more drag), and the liquid their own drag sets moving in their cells (the
// self-induced velocity, +10 % for one sphere at Re 0.1, h/d_p 3 in validate_settling_laws: less
// slip), which grows towards dilute suspensions. Measured (docs/validation.md): -0.1, +0.1, +3.0,
// +3.6 % at eps 0.667, 0.8, 0.9, 0.95.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cakeflow/laws/drag.hpp"
#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

// (*) above: Beetstra's Model-A suspension velocity at mean void fraction eps [m/s].
double beetstra_model_a(const Case& c, double eps)
{
  const SpeciesSpec& sp = c.species.front();
  const double d = sp.diameter, mu = c.fluid.viscosity, rho = c.fluid.density;
  const double stokes = (sp.density - rho) * std::fabs(c.domain.gravity[2]) * d * d / (18.0 * mu);
  double v = eps * stokes;
  for (int it = 0; it < 200; ++it) v = eps * stokes / drag::beetstra_F(eps, rho * v * d / mu);
  return v;
}

}  // namespace

int main(int argc, char** argv)
{
  const std::string out = argc > 1 ? argv[1] : "out";
  const bool beetstra = argc > 2 && std::string(argv[2]) == "beetstra";
  std::filesystem::create_directories(out);
  std::ofstream t(out + (beetstra ? "/suspension_beetstra.md" : "/suspension.md"));
  // the same numbers for docs/plot_settling.py
  std::ofstream csv(out + (beetstra ? "/suspension_beetstra.csv" : "/suspension.csv"));
  csv << "eps,suspension_velocity,model_a,richardson_zaki,terminal_velocity\n";
  if (beetstra)
    t << "| eps | suspension velocity [mm/s] | Beetstra Model A (*) [mm/s] | error | "
         "Richardson-Zaki [mm/s] | vs Richardson-Zaki |\n|---|---|---|---|---|---|\n";
  else
    t << "| eps | suspension velocity [mm/s] | Richardson-Zaki [mm/s] | error |\n|---|---|---|---|\n";
  int failures = 0;
  for (int count : {1100, 660, 330, 165}) {
    std::vector<std::string> sets = {"species.particle.count=" + std::to_string(count)};
    if (beetstra) sets.push_back("drag.model=\"beetstra\"");
    const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/suspension.toml", sets);
    RunOptions o;
    o.quiet = true;
    o.threads = 1;  // bitwise the same on any thread count; one thread does not wait at barriers
    o.out_dir = out + (beetstra ? "/suspension_beetstra_" : "/suspension_") + std::to_string(count);
    const std::string s = run_case(c, o);
    const double us = cftest::summary_number(s, "suspension_velocity"),
                 rz = cftest::summary_number(s, "richardson_zaki_velocity");
    const double e = cftest::summary_number(s, "void_fraction");
    const double ref = beetstra ? beetstra_model_a(c, e) : rz, err = us / ref - 1.0;
    const bool ok = std::fabs(err) <= (beetstra ? 0.05 : 0.10);
    if (!ok) ++failures;
    char label[64], rz_part[96] = "";
    std::snprintf(label, sizeof label, "Richardson-Zaki (n %.2f)",
                  cftest::summary_number(s, "richardson_zaki_exponent"));
    if (beetstra)
      std::snprintf(rz_part, sizeof rz_part, "; %s %.4e m/s: %+.1f %%", label, rz,
                    100 * (us / rz - 1.0));
    std::printf("eps %.3f: suspension velocity %.4e m/s, %s %.4e m/s: %+.1f %%%s%s; %.1f s\n", e,
                us, beetstra ? "Beetstra Model A" : label, ref, 100 * err,
                ok ? "" : "  OUT OF BOUNDS", rz_part, cftest::summary_number(s, "wall_time"));
    std::fflush(stdout);
    char line[200];
    if (beetstra)
      std::snprintf(line, sizeof line, "| %.3f | %.4f | %.4f | %+.1f %% | %.4f | %+.1f %% |\n", e,
                    1e3 * us, 1e3 * ref, 100 * err, 1e3 * rz, 100 * (us / rz - 1.0));
    else
      std::snprintf(line, sizeof line, "| %.3f | %.4f | %.4f | %+.1f %% |\n", e, 1e3 * us, 1e3 * rz,
                    100 * err);
    t << line;
    std::snprintf(line, sizeof line, "%.6g,%.6g,%.6g,%.6g,%.6g\n", e, us, beetstra ? ref : NAN, rz,
                  cftest::summary_number(s, "terminal_velocity"));
    csv << line;
  }
  std::printf("table written to %s; %d out of bounds\n", out.c_str(), failures);
  return failures == 0 ? 0 : 1;
}
