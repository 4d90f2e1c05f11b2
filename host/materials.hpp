// host/materials.hpp -- mixing of material properties per pair and the DEM time-step criteria.
#pragma once

#include "case.hpp"
#include "cakeflow/params.hpp"

namespace cakeflow {

// Effective pair properties (Eqs. 2.40, 2.47) and the damping factor of Eqs. 2.43/2.49.
PairLaw mix_pair(double e1, double nu1, double e2, double nu2, const InteractionSpec& s);
// Rigid wall limit of Eqs. 2.40/2.47 uses the wall's own E and nu (a wall is a material too).
// A pair with restitution_model = "stokes" gets the constant equivalent restitution below.
ContactTable build_contact_table(const Case& c);

// restitution_model = "stokes" (sec. 4.3.3.3): instead of the lubrication force, the constant
// equivalent restitution of Eq. 3.7, e = e_dry exp(-34.8 / St), with e_dry = the pair's
// interaction.restitution and St of Eq. 3.1 (St = rho_p d V / (9 mu)) at the impact speed V:
// the pair's stokes_impact_velocity if given, else the species' terminal velocity in the case's
// liquid (Turton-Clark, Eq. 3.4) -- the speed a particle settling onto the cake arrives with.
// A pair of two species takes the smaller of their two Stokes numbers (the more damped one; the
// reference defines St for one sphere only); a particle-wall pair that of the particle. e is kept
// >= DBL_MIN so that ln(e) in Eq. 2.43 stays finite (beta -> -1, the critically damped limit).
struct StokesRestitution {
  double impact_velocity = 0.0;  // V of Eq. 3.1 [m/s] (of the species with the smaller St)
  double stokes_number = 0.0;    // Eq. 3.1
  double restitution = 0.0;      // Eq. 3.7
};
// a, b: material indices (species, or species.size() for the wall). Throws CaseError.
StokesRestitution stokes_equivalent(const Case& c, int a, int b);
// The pair's interaction (the [interaction.A-B] table, else the defaults).
const InteractionSpec& pair_spec(const Case& c, int a, int b);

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
