// Validation of lubrication + contact in a liquid (issue 4 (d); reference sec. 4.3.2, Fig. 4.3):
// ZrO2 spheres (200-800 um, dry e_n 0.846, roughness 0.01 R) hitting the wall in ethanol and water,
// released from rest or launched, through cases/collision_liquid.toml. The effective restitution must
// lie within +-0.1 of Eq. 3.7 for 10 <= St <= 1000 and below 0.05 for St < 7 (the bounds;
// Eq. 3.7 is a fit through measured data with about that scatter, Fig. 4.3). Writes OUT/restitution.md
// and OUT/restitution.png (e against St with Eq. 3.7 and the +-0.1 band, compare Fig. 4.3).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "plot.hpp"
#include "run.hpp"
#include "validate_support.hpp"

using namespace cakeflow;

namespace {

struct Run {
  const char* liquid;
  double d, v;  // v = 0: released from rest 5 mm (or 10 h) above the wall
};

// St 2-1000 (Eq. 3.1 at the approach speed): every size of the reference's 200-800 um range in
// ethanol and water, released from rest (so the approach speed is what gravity and the liquid give)
// and launched at speeds that fill St 7-1000 with about four runs per decade for each liquid.
const Run kRuns[] = {{"ethanol", 120e-6, 0.0}, {"ethanol", 200e-6, 0.0}, {"ethanol", 300e-6, 0.0},
                     {"ethanol", 330e-6, 0.0}, {"ethanol", 400e-6, 0.0}, {"ethanol", 500e-6, 0.0},
                     {"ethanol", 650e-6, 0.0}, {"ethanol", 800e-6, 0.0}, {"ethanol", 200e-6, 0.06},
                     {"ethanol", 200e-6, 0.1}, {"ethanol", 200e-6, 0.2}, {"ethanol", 300e-6, 0.1},
                     {"ethanol", 300e-6, 0.3}, {"ethanol", 300e-6, 0.6}, {"ethanol", 400e-6, 0.15},
                     {"ethanol", 400e-6, 0.5}, {"ethanol", 500e-6, 0.2}, {"ethanol", 500e-6, 0.3},
                     {"ethanol", 500e-6, 1.0}, {"ethanol", 650e-6, 0.5}, {"ethanol", 650e-6, 1.5},
                     {"ethanol", 800e-6, 0.2}, {"ethanol", 800e-6, 1.0}, {"ethanol", 800e-6, 2.0},
                     {"water", 200e-6, 0.0},   {"water", 330e-6, 0.0},   {"water", 500e-6, 0.0},
                     {"water", 800e-6, 0.0},   {"water", 200e-6, 0.07},  {"water", 330e-6, 0.1},
                     {"water", 330e-6, 0.4},   {"water", 500e-6, 0.5},   {"water", 800e-6, 1.0},
                     {"water", 800e-6, 1.8}};

// The case overrides of one run: h = 3 d on a 4 x 4 x 14 column.
std::vector<std::string> run_sets(const Run& r)
{
  char b[64];
  std::vector<std::string> sets;
  std::snprintf(b, sizeof b, "species.particle.diameter=%.9g", r.d);
  sets.push_back(b);
  if (std::string(r.liquid) == "water") {
    sets.push_back("fluid.density=1000");
    sets.push_back("fluid.viscosity=1e-3");
  }
  const double h = 3.0 * r.d;
  std::snprintf(b, sizeof b, "domain.cell_size=%.9g", h);
  sets.push_back(b);
  std::snprintf(b, sizeof b, "domain.size=[%.9g,%.9g,%.9g]", 4 * h, 4 * h, 14 * h);
  sets.push_back(b);
  if (r.v == 0.0) {
    std::snprintf(b, sizeof b, "experiment.release_height=%.9g", std::min(5e-3, 10.0 * h));
    sets.push_back(b);
  } else {
    std::snprintf(b, sizeof b, "experiment.impact_velocity=%.9g", r.v);
    sets.push_back(b);
    sets.push_back("experiment.release_height=0");
  }
  return sets;
}

}  // namespace

int main(int argc, char** argv)
{
  const std::string out = argc > 1 ? argv[1] : "out";
  std::filesystem::create_directories(out);
  std::ofstream t(out + "/restitution.md");
  t << "| liquid | d [um] | start | entry [m/s] | approach [m/s] | St (Eq. 3.1) | e (cakeflow) | e "
       "(Eq. 3.7) | difference |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  int failures = 0;
  int k = 0;
  plot::Series eth, wat;
  eth.label = "cakeflow, ethanol";
  eth.rgb = 0x1f77b4;
  wat.label = "cakeflow, water";
  wat.rgb = 0xd62728;
  for (const Run& r : kRuns) {
    const std::string s = cftest::run_shipped_case("collision_liquid", run_sets(r),
                                                   out + "/restitution_" + std::to_string(k++));
    const double e = cftest::summary_number(s, "restitution"),
                 st = cftest::summary_number(s, "stokes_number"),
                 e37 = cftest::summary_number(s, "stokes_restitution"),
                 u_in = cftest::summary_number(s, "impact_velocity"),
                 u_entry = cftest::summary_number(s, "entry_velocity");
    // The bounds: below St 7 no rebound (e < 0.05); from St 7 to 1000 within 0.1 of Eq. 3.7, the
    // scatter of the measurements it was fitted to (Fig. 4.3).
    const bool ok = st < 7.0 ? e < 0.05 : (st > 1000.0 || std::fabs(e - e37) <= 0.1);
    if (!ok) ++failures;
    plot::Series& pts = std::string(r.liquid) == "water" ? wat : eth;
    pts.x.push_back(st);
    pts.y.push_back(e);
    const char* start = r.v == 0.0 ? "released" : "launched";
    std::printf("%-7s d %3.0f um %s, approach %.3f m/s: St %7.1f, e %.3f, Eq. 3.7 %.3f %s\n",
                r.liquid, r.d * 1e6, start, u_in, st, e, e37, ok ? "" : " OUT OF BOUNDS");
    char line[256];
    std::snprintf(line, sizeof line,
                  "| %s | %.0f | %s | %.3f | %.3f | %.1f | %.3f | %.3f | %+.3f |\n", r.liquid,
                  r.d * 1e6, start, u_entry, u_in, st, e, e37, e - e37);
    t << line;
  }
  // Eq. 3.7, e = e_dry exp(-34.8 / St) with the case's dry e_n 0.846, and the +-0.1 band.
  plot::Figure fig;
  fig.title = "Effective restitution in liquid (compare Fig. 4.3)";
  fig.xlabel = "Stokes number St (Eq. 3.1)";
  fig.ylabel = "restitution e";
  fig.logx = true;
  plot::Series eq, lo, hi;
  for (double st = 1.0; st <= 1000.0 * 1.0001; st *= 1.05) {
    const double e = 0.846 * std::exp(-34.8 / st);
    eq.x.push_back(st);
    eq.y.push_back(e);
    lo.x.push_back(st);
    lo.y.push_back(e - 0.1);
    hi.x.push_back(st);
    hi.y.push_back(e + 0.1);
  }
  eq.label = "Eq. 3.7";
  eq.rgb = 0x000000;
  lo.label = "Eq. 3.7 +- 0.1";
  lo.rgb = hi.rgb = 0x999999;
  eq.line = lo.line = hi.line = true;
  fig.series = {eq, lo, hi, eth, wat};
  plot::write_png(fig, out + "/restitution.png");
  std::printf(
      "table written to %s/restitution.md, figure to %s/restitution.png; %d out of bounds\n",
      out.c_str(), out.c_str(), failures);
  return failures == 0 ? 0 : 1;
}
