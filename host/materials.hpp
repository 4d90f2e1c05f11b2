// host/materials.hpp -- mixing of material properties per pair and the DEM time-step criteria.
#pragma once

#include "case.hpp"
#include "cakeflow/params.hpp"

namespace cakeflow {

// Effective pair properties (Eqs. 2.40, 2.47) and the damping factor of Eqs. 2.43/2.49.
PairLaw mix_pair(double e1, double nu1, double e2, double nu2, const InteractionSpec& s);
// Rigid wall limit of Eqs. 2.40/2.47 uses the wall's own E and nu (a wall is a material too).
ContactTable build_contact_table(const Case& c);

// Eq. 2.69 with the corrected coefficient (DESIGN errata): pi R sqrt(rho/G) / (0.1631 nu + 0.8766).
double rayleigh_time(double radius, double density, double youngs, double poisson);
// Eq. 2.70: 2.868 (m*^2 / (R* E*^2 v))^(1/5) (duration of an elastic Hertz impact at speed v).
double hertz_time(double m_eff, double r_eff, double e_star, double v);

struct StepLimits {
  double t_rayleigh = 0.0;
  double t_hertz = 0.0;
  double v_max = 0.0;
  double allowed() const { return 0.4 * (t_rayleigh < t_hertz ? t_rayleigh : t_hertz); }
};
// The most restrictive pair of the case at the expected largest normal velocity v_max.
StepLimits step_limits(const Case& c, double v_max);

}  // namespace cakeflow
