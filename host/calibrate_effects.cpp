// host/calibrate_effects.cpp -- the effect library of `cakeflow calibrate`: every candidate is a real
// model switch of the engine plus at most one free parameter, and the variables it acts through.
// The reference adds two of them by hand: lubrication with amplification and roughness for the
// restitution in liquid (sec. 4.3.2) and JKR adhesion for cakes of small particles (sec. 4.3.4.1).
#include <algorithm>
#include <cmath>

#include "calibrate_types.hpp"

namespace cakeflow::calib {

namespace {

bool taken(const std::vector<std::string>& added, const std::string& g)
{
  return std::find(added.begin(), added.end(), g) != added.end();
}

// Extra columns that can be a column (vessel) diameter: lengths between 1.5 particle diameters and
// 10 m (SI units; the dataset does not say which extra variable matters).
std::vector<std::string> length_columns(const Dataset& d, double dp)
{
  std::vector<std::string> out;
  for (const auto& c : d.extra) {
    const auto& v = d.column(c);
    const bool all =
        std::all_of(v.begin(), v.end(), [&](double x) { return x > 1.5 * dp && x < 10.0; });
    if (all) out.push_back(c);
  }
  return out;
}

// The drag laws other than the model's (sec. 2.3.4): alternatives, no free parameter.
void add_drag_laws(ExperimentKind k, const CaseView& m, std::vector<Effect>& lib)
{
  for (DragLaw law :
       {DragLaw::Beetstra, DragLaw::DiFelice, DragLaw::Gidaspow, DragLaw::ErgunFand}) {
    if (m.drag_model == law) continue;
    if (k == ExperimentKind::Settling && law == DragLaw::ErgunFand) continue;  // a packed-bed law
    Effect e;
    e.name = std::string("drag_") + name_of(law);
    e.description =
        std::string("drag law ") + name_of(law) + " instead of " + name_of(m.drag_model);
    e.group = "drag_law";
    e.sets = {std::string("drag.model=") + name_of(law)};
    e.acts_through = {"Re_p", "eps"};
    e.uniform = true;
    lib.push_back(e);
  }
}

}  // namespace

std::vector<Effect> effect_library(const Dataset& d, const CaseView& m,
                                   const std::vector<std::string>& added)
{
  std::vector<Effect> lib;
  const ExperimentKind k = d.kind;

  // Lubrication (Eqs. 2.34-2.35) for collisions in liquid: classical, or with the amplification
  // factor; the roughness (x R, sec. 2.4.1) is its free parameter. Acts through St (Eq. 3.1).
  if (k == ExperimentKind::Collision && m.fluid && !m.lubrication &&
      m.restitution_model == RestitutionModel::Constant && !taken(added, "lubrication")) {
    for (bool amp : {false, true}) {
      Effect e;
      e.name = amp ? "lubrication_amplified" : "lubrication_classical";
      e.description =
          amp ? "lubrication force of Eqs. 2.34-2.35 with the amplification factor, cut-off 0.001 R, "
                "roughness fitted"
              : "classical lubrication force (Eq. 2.34 without amplification), cut-off 0.001 R, "
                "roughness fitted";
      e.group = "lubrication";
      e.sets = {"lubrication.enabled=true",
                std::string("lubrication.amplification=") + (amp ? "true" : "false")};
      e.params = {{"lubrication.roughness", 1e-4, 0.1, true, "x R"}};
      e.acts_through = {"St", "impact_velocity", "d"};
      lib.push_back(e);
    }
    // The cheaper alternative of sec. 4.3.3.3: a constant equivalent restitution from Eq. 3.7 at the
    // Stokes number of the particle's terminal velocity; no free parameter.
    Effect e;
    e.name = "restitution_stokes";
    e.description =
        "constant equivalent restitution of Eq. 3.7 (interaction.restitution_model = \"stokes\")";
    e.group = "lubrication";
    e.sets = {"interaction.restitution_model=stokes"};
    e.acts_through = {"St", "impact_velocity", "d"};
    e.uniform = true;
    lib.push_back(e);
  }
  // JKR adhesion (Eqs. 2.53-2.56): work of adhesion W_a. Acts through the cohesion number (Eq. 4.4),
  // i.e. through the particle size.
  if ((k == ExperimentKind::Packing || k == ExperimentKind::Consolidation) && !m.adhesion &&
      !taken(added, "adhesion")) {
    Effect e;
    e.name = "jkr_adhesion";
    e.description = "JKR adhesion (Eqs. 2.53-2.56) between all contacts; work of adhesion fitted";
    e.group = "adhesion";
    e.sets = {};
    e.params = {{"interaction.work_of_adhesion", 1e-4, 0.02, true, "J/m^2"}};
    e.acts_through = {"Cn_1mJ", "d"};
    e.uniform = true;  // also shifts a single-size dataset as a whole
    lib.push_back(e);
  }
  // Rolling friction (Eqs. 2.51-2.52): the coefficient mu_r; acts on every cake alike.
  if ((k == ExperimentKind::Packing || k == ExperimentKind::Consolidation) &&
      !taken(added, "rolling_friction")) {
    Effect e;
    e.name = "rolling_friction";
    e.description = "constant-torque rolling resistance (Eqs. 2.51-2.52); coefficient fitted";
    e.group = "rolling_friction";
    e.params = {{"interaction.rolling_friction", 1e-4, 0.3, true, "-"}};
    e.acts_through = {"d"};
    e.uniform = true;
    lib.push_back(e);
  }
  // Drag-law choice (sec. 2.3.4) for the flow-driven experiments: alternatives, no free parameter.
  if ((k == ExperimentKind::Settling || k == ExperimentKind::FixedBed ||
       k == ExperimentKind::Suspension) &&
      !taken(added, "drag_law") && !taken(added, "voidage_exponent") && !taken(added, "inertial"))
    add_drag_laws(k, m, lib);
  // The high-Re (inertial) branch of the packed-bed drag: Ergun's B coefficient (Eq. 2.31).
  if ((k == ExperimentKind::FixedBed || k == ExperimentKind::Consolidation) &&
      !taken(added, "drag_law") && !taken(added, "inertial")) {
    Effect e;
    e.name = "ergun_inertial";
    e.description = "Ergun drag (Eq. 2.31) with its inertial (high-Re) coefficient B fitted";
    e.group = "inertial";
    e.sets = {"drag.model=ergun"};
    e.params = {{"drag.inertial_coefficient", 0.2, 10.0, true, "-"}};
    e.acts_through = {"Re_p"};
    lib.push_back(e);
  }
  // Wall hindrance of a bounded column (drag::wall_factor, Francis 1933): needs an extra column that
  // can be the column diameter D; the exponent is fitted. Acts through d/D.
  if (k == ExperimentKind::Settling && !taken(added, "wall_hindrance")) {
    for (const auto& col : length_columns(d, m.diameter)) {
      Effect e;
      e.name = "wall_hindrance";
      e.description = "wall factor ((1 - 0.475 d/D) / (1 - d/D))^n on the drag, D from column '" +
                      col + "'; exponent n fitted";
      e.group = "wall_hindrance";
      e.length_column = col;
      e.params = {{"drag.wall_exponent", 0.25, 12.0, false, "-"}};
      e.acts_through = {"d/" + col};
      lib.push_back(e);
    }
  }
  // Hindered-settling voidage exponent: Di Felice's eps^-chi with chi fitted (Richardson-Zaki-like).
  if ((k == ExperimentKind::Suspension || k == ExperimentKind::FixedBed) &&
      !taken(added, "voidage_exponent") && !taken(added, "inertial") &&
      (!taken(added, "drag_law") || m.drag_model == DragLaw::DiFelice)) {
    Effect e;
    e.name = "voidage_exponent";
    e.description =
        "Di Felice drag with a fitted voidage exponent chi (eps^-chi) in place of his Re-dependent one";
    e.group = "voidage_exponent";
    e.sets = {"drag.model=di_felice"};
    e.params = {{"drag.voidage_exponent", 1.0, 8.0, false, "-"}};
    e.acts_through = {"eps"};
    lib.push_back(e);
  }
  return lib;
}

}  // namespace cakeflow::calib
