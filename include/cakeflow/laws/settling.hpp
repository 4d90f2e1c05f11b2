// cakeflow/laws/settling.hpp -- single-particle settling closures (sec. 3.2): the terminal velocity
// of a sphere in a quiescent liquid. Stateless; callable from host and device code.
#pragma once

#include <cmath>

#include "cakeflow/parallel.hpp"

namespace cakeflow {

CAKEFLOW_KERNEL_BEGIN

// Eqs. 3.4-3.5, Turton and Clark: terminal velocity of a sphere [m/s] of diameter d and density
// rho_p in a fluid of density rho_f and viscosity mu under gravity g.
inline double turton_clark_velocity(double d, double rho_p, double rho_f, double mu, double g)
{
  const double dstar = d * std::cbrt(g * rho_f * (rho_p - rho_f) / (mu * mu));
  const double a = std::pow(18.0 / (dstar * dstar), 0.824) + std::pow(0.321 / dstar, 0.412);
  return 1.0 / (std::pow(a, 1.214) * std::cbrt(rho_f * rho_f / (g * mu * (rho_p - rho_f))));
}

CAKEFLOW_KERNEL_END

}  // namespace cakeflow
