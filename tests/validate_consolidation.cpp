// Validation of the consolidation kind (issue 4 item 5; reference sec. 4.3.3.6, Table 4.1
// consolidation boundaries) through cases/consolidation.toml: 2000 glass spheres of 250 um poured
// dry into a 9 d x 9 d periodic column (a bed of 5.6 mm, 7.5 fluid layers of h = 3 d), then the
// glycerin-water of sec. 4.3.3.4 pushed down through the live bed at U = 1e-3 m/s (Re = 0.25, the
// drag on the bed 1.6 x its buoyant weight). Bounds, with their reasons:
//  (1) the interior pressure gradient (layers 3 d above the filter to 3 d below the bed top, least
//      squares) within 4 % of Eq. 4.1 at the bed's void_fraction_bulk: Beetstra against Eq. 4.1 in a
//      uniform bed at this Re is -0.5 % (tests/test_fixed_bed.cpp), and the cells of one layer are
//      not equally dense (parallel paths through looser cells lower the resistance; -2 % measured);
//  (2) the reference's measure, dP(H)/H with H the top-particle centre, within 8 % of Eq. 4.1 at
//      void_fraction_top: the linear 29-point deposition (needed for moving particles, docs/physics.md)
//      spreads the bed top and the filter layer over neighbouring cells, which lowers the drag there
//      (-6.0 % on the 6-layer frozen bed of docs/validation.md; -5.7 % measured here);
//  (3) the fluid force on the particles (drag + pressure-gradient force - buoyancy) equals dP A
//      within 1 % (issue 4 (e));
//  (4) the bed compresses or stays: void_fraction_top after <= before + 0.002 (0.002 is the top
//      particle rising by 0.04 d), and it reached a steady state;
//  (5) dP/H after within 2.5 % of the frozen bed's before: Eq. 4.1 changes by 10.5 x the change of
//      eps (d ln(dP)/d eps = -2/(1-eps) - 3/eps), so 0.002 in eps allows 2.1 %.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

int main(int argc, char** argv)
{
  const std::string out = argc > 1 ? argv[1] : "out";
  std::filesystem::create_directories(out);
  const Case c = load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/consolidation.toml",
                           {"fluid.inlet_velocity=1e-3", "domain.size=[2.25e-3,2.25e-3,12e-3]",
                            "insertion.region_max=[2.25e-3,2.25e-3,11.9e-3]"});
  RunOptions o;
  o.quiet = true;
  o.threads = 1;  // 2000 spheres: one thread is as fast as two on a shared 2-core machine
  o.out_dir = out + "/consolidation";
  const std::string s = run_case(c, o);
  auto key = [&](const char* k) { return cftest::summary_number(s, k); };
  const double dp = key("pressure_drop_per_height"), ergun = key("pressure_drop_per_height_ergun");
  const double dpi = key("pressure_drop_per_height_interior"),
               ergun_b = key("pressure_drop_per_height_ergun_bulk");
  const double f = key("fluid_force_on_particles"), fp = key("pressure_force");
  const double et0 = key("void_fraction_top_before"), et1 = key("void_fraction_top");
  const double dp0 = key("pressure_drop_per_height_before");
  const bool steady = s.find("\"steady\": true") != std::string::npos;
  const double e1 = dpi / ergun_b - 1, e2 = dp / ergun - 1, e3 = f / fp - 1, e5 = dp / dp0 - 1;
  int fail = 0;
  auto row = [&](bool ok, const char* fmt_line, auto... a) {
    std::printf(fmt_line, a...);
    std::printf(" %s\n", ok ? "ok" : "OUT OF BOUNDS");
    if (!ok) ++fail;
  };
  row(std::fabs(e1) <= 0.04,
      "(1) interior dP/dz %.1f Pa/m (%ld layers, cells eps %.4f), Eq. 4.1 at eps_bulk %.4f: %.1f Pa/m, %+.2f %% (bound 4 %%)",
      dpi, static_cast<long>(key("interior_layers")), key("void_fraction_interior_cells"),
      key("void_fraction_bulk"), ergun_b, 100 * e1);
  row(std::fabs(e2) <= 0.08,
      "(2) dP(H)/H %.1f Pa/m, Eq. 4.1 at eps_top %.4f: %.1f Pa/m, %+.2f %% (bound 8 %%)", dp, et1,
      ergun, 100 * e2);
  row(std::fabs(e3) <= 0.01,
      "(3) fluid force on the particles %.5e N, dP A %.5e N: %+.3f %% (bound 1 %%)", f, fp,
      100 * e3);
  row(steady && et1 <= et0 + 0.002,
      "(4) eps_top %.5f -> %.5f, eps_bulk %.5f -> %.5f, H %.4e -> %.4e m, steady %s (bound +0.002)",
      et0, et1, key("void_fraction_bulk_before"), key("void_fraction_bulk"),
      key("bed_height_before"), key("bed_height"), steady ? "yes" : "no");
  row(std::fabs(e5) <= 0.025,
      "(5) dP/H live %.1f Pa/m, frozen bed before %.1f Pa/m: %+.3f %% (bound 2.5 %%)", dp, dp0,
      100 * e5);
  std::printf("    pour %.3f s + flow %.3f s simulated, wall time %.1f s\n", key("pour_time"),
              key("flow_time"), key("wall_time"));
  return fail == 0 ? 0 : 1;
}
