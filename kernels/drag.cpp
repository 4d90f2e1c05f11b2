// kernels/drag.cpp -- fluid forces on the particles (sec. 2.3.2-2.3.4): the drag coefficient of each
// particle is evaluated once per fluid step (at the fluid just computed); the drag force
// beta (u - v) is re-evaluated at every DEM step at the particle's current velocity against the
// frozen fluid (so a particle whose response time, Eq. 2.67, is shorter than the fluid step stays
// stable), plus the pressure-gradient and viscous-stress force sampled after the fluid step.
// One writer per particle.
#include <cmath>

#include "cakeflow/coupling_kernels.hpp"
#include "cakeflow/laws/drag.hpp"
#include "cakeflow/laws/sphere.hpp"

namespace cakeflow::kernels {
namespace {

CAKEFLOW_KERNEL_BEGIN

// k per unit particle volume of the chosen law (cakeflow/laws/drag.hpp) for one particle.
inline double law_k(const DragParams& dp, double eps, double d, double dmean, double slip)
{
  const double e = eps < dp.eps_min ? dp.eps_min : (eps > 1.0 ? 1.0 : eps);
  switch (dp.law) {
    case DragLaw::Beetstra:
      return drag::beetstra(e, d, dmean > 0.0 ? dmean : d, dp.mu, dp.rho, slip,
                            dp.poly == PolyFactor::Seed);
    case DragLaw::Ergun: return drag::ergun(e, d, dp.mu, dp.rho, slip, dp.ergun_a, dp.ergun_b);
    case DragLaw::ErgunFand: {
      double A, B;
      drag::fand_coefficients(drag::reynolds(e, dp.rho, slip, d, dp.mu), A, B);
      return drag::ergun(e, d, dp.mu, dp.rho, slip, A, B);
    }
    case DragLaw::DiFelice: return drag::di_felice(e, d, dp.mu, dp.rho, slip, dp.voidage_exponent);
    default: return drag::gidaspow(e, d, dp.mu, dp.rho, slip);
  }
}

// ... times the wall hindrance of a bounded column (1 when unbounded).
inline double particle_k(const DragParams& dp, double eps, double d, double dmean, double slip)
{
  return drag::wall_factor(d, dp.column_diameter, dp.wall_exponent) *
         law_k(dp, eps, d, dmean, slip);
}

CAKEFLOW_KERNEL_END

}  // namespace

void drag_coefficients(const ParticleView& p, const ParticleFluidView& pf, const DragParams& d)
{
  parallel_for(p.n, [=](Index i) {
    const Id id = p.id[i];
    const double sx = pf.ux[id] - p.vx[i], sy = pf.uy[id] - p.vy[i], sz = pf.uz[id] - p.vz[i];
    const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
    const double r = p.radius[i];
    const double vp = sphere_volume(r);
    pf.beta[id] = vp * particle_k(d, pf.eps[id], 2.0 * r, pf.dmean[id], slip);
  });
}

}  // namespace cakeflow::kernels
