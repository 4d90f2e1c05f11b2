// host/materials.cpp -- pair mixing (Eqs. 2.40-2.47) and time-step criteria (Eqs. 2.68-2.70).
#include "materials.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cakeflow/laws/lubrication.hpp"
#include "cakeflow/laws/settling.hpp"

namespace cakeflow {

PairLaw mix_pair(double e1, double nu1, double e2, double nu2, const InteractionSpec& s)
{
  PairLaw p;
  p.e_star = 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2);  // Eq. 2.40
  p.g_star = 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 +
                    2.0 * (2.0 - nu2) * (1.0 + nu2) / e2);  // Eq. 2.47
  const double le = std::log(s.restitution);
  p.beta = le / std::sqrt(le * le + M_PI * M_PI);  // Eqs. 2.43, 2.49
  p.mu_s = s.sliding_friction;
  p.mu_r = s.rolling_friction;
  p.w_adh = s.work_of_adhesion;
  p.k_n = 4.0 / 3.0 * p.e_star;
  p.k_t = 8.0 * p.g_star;
  p.c_n = -2.0 * std::sqrt(5.0 / 6.0) * p.beta * std::sqrt(2.0 * p.e_star);
  p.c_t = -2.0 * std::sqrt(5.0 / 6.0) * p.beta * std::sqrt(8.0 * p.g_star);
  p.f_adh = 1.5 * M_PI * p.w_adh;
  // The JKR term of the sliding/rolling load: -F_JKR in the seed's net force (Eqs. 2.45, 2.53,
  // 2.56), +F_JKR in Thornton-Yin's.
  p.f_adh_load = s.adhesive_load == AdhesiveLoad::Net ? -p.f_adh : p.f_adh;
  return p;
}

const InteractionSpec& pair_spec(const Case& c, int a, int b)
{
  auto it = c.pair_interaction.find({std::min(a, b), std::max(a, b)});
  return it == c.pair_interaction.end() ? c.interaction : it->second;
}

StokesRestitution stokes_equivalent(const Case& c, int a, int b)
{
  const InteractionSpec& s = pair_spec(c, a, b);
  const int ns = static_cast<int>(c.species.size());
  if (!c.fluid.enabled)  // host/case.cpp refuses it at load time; kept for hand-built cases
    throw CaseError(c.file, "interaction.restitution_model",
                    "'stokes' (Eq. 3.7) needs fluid.enabled = true; use 'constant' in dry runs");
  const double g = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] +
                             c.domain.gravity[1] * c.domain.gravity[1] +
                             c.domain.gravity[2] * c.domain.gravity[2]);
  StokesRestitution best;
  best.stokes_number = 1e300;
  for (int m : {a, b}) {
    if (m >= ns) continue;  // the wall (a wall-wall pair, which never touches, keeps e_dry)
    const SpeciesSpec& sp = c.species[m];
    double v = s.stokes_impact_velocity;
    if (!(v > 0.0)) {
      if (!(sp.density > c.fluid.density && g > 0.0))
        throw CaseError(c.file, "interaction.stokes_impact_velocity",
                        "needed: species '" + sp.name + "' has no terminal velocity in the liquid");
      v = turton_clark_velocity(sp.diameter, sp.density, c.fluid.density, c.fluid.viscosity,
                                g);  // Eq. 3.4
    }
    const double st =
        lubrication::stokes_number(sp.density, sp.diameter, v, c.fluid.viscosity);  // Eq. 3.1
    if (st < best.stokes_number) {
      best.stokes_number = st;
      best.impact_velocity = v;
    }
  }
  best.restitution =
      std::max(lubrication::stokes_restitution(s.restitution, best.stokes_number),  // Eq. 3.7
               std::numeric_limits<double>::min());
  return best;
}

ContactTable build_contact_table(const Case& c)
{
  const int ns = static_cast<int>(c.species.size());
  ContactTable t;
  t.n_mat = ns + 1;
  auto props = [&](int m, double& e, double& nu) {
    if (m < ns) {
      e = c.species[m].youngs_modulus;
      nu = c.species[m].poisson_ratio;
    } else {
      e = c.wall.youngs_modulus;
      nu = c.wall.poisson_ratio;
    }
  };
  for (int a = 0; a <= ns; ++a)
    for (int b = 0; b <= ns; ++b) {
      InteractionSpec s = pair_spec(c, a, b);
      if (s.restitution_model == RestitutionModel::Stokes)
        s.restitution = stokes_equivalent(c, a, b).restitution;
      double ea, na, eb, nb;
      props(a, ea, na);
      props(b, eb, nb);
      t.at(a, b) = mix_pair(ea, na, eb, nb, s);
    }
  return t;
}

double rayleigh_time(double radius, double density, double youngs, double poisson)
{
  const double g = youngs / (2.0 * (1.0 + poisson));
  return M_PI * radius * std::sqrt(density / g) / (0.1631 * poisson + 0.8766);
}

double hertz_time(double m_eff, double r_eff, double e_star, double v)
{
  return 2.868 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2);
}

StepLimits step_limits(const Case& c, double v_max)
{
  StepLimits s;
  s.v_max = v_max;
  s.t_rayleigh = 1e300;
  s.t_hertz = 1e300;
  const ContactTable t = build_contact_table(c);
  const int ns = static_cast<int>(c.species.size());
  for (int a = 0; a < ns; ++a) {
    const auto& sa = c.species[a];
    const double ra = 0.5 * sa.diameter;
    const double ma = sa.density * M_PI / 6.0 * std::pow(sa.diameter, 3);
    s.t_rayleigh =
        std::min(s.t_rayleigh, rayleigh_time(ra, sa.density, sa.youngs_modulus, sa.poisson_ratio));
    // Particle-particle pairs and the wall (R* = R, m* = m).
    for (int b = 0; b <= ns; ++b) {
      double r_eff = ra, m_eff = ma;
      if (b < ns) {
        const auto& sb = c.species[b];
        const double rb = 0.5 * sb.diameter;
        const double mb = sb.density * M_PI / 6.0 * std::pow(sb.diameter, 3);
        r_eff = ra * rb / (ra + rb);
        m_eff = ma * mb / (ma + mb);
      }
      if (v_max > 0.0)
        s.t_hertz = std::min(s.t_hertz, hertz_time(m_eff, r_eff, t.at(a, b).e_star, v_max));
    }
  }
  return s;
}

}  // namespace cakeflow
