// cakeflow/body_coupling.hpp -- kernel entry points of the multisphere bodies' coupling to the
// fluid (kernels/drag_bodies.cpp): the Lu-Wei-Wei drag coefficient of each body (sec. 2.3.4.2,
// Eqs. 2.17-2.31, cakeflow/laws/lu_wei_wei.hpp) shared out to its sub-spheres, whose deposition
// (Eq. 2.74) and fluid forces then run through the sphere kernels of coupling_kernels.hpp.
#pragma once

#include "cakeflow/coupling_kernels.hpp"
#include "cakeflow/laws/lu_wei_wei.hpp"
#include "cakeflow/particles.hpp"

namespace cakeflow {

// What the Lu-Wei-Wei law needs beyond the particles and bodies: the law's constants per species
// (a lone sphere's species too: d_pv its diameter, psi = 1), the union's volume per species, and
// each body member's share w_se of its body (Eq. 2.74: r_se^3 / sum r^3, 1/2 for two equal
// sub-spheres), in the members' order of BodyView::member.
struct BodyDragView {
  const lww::Shape* __restrict shape = nullptr;  // per species
  const double* __restrict volume = nullptr;     // per species: the body's volume V_p [m^3]
  const int* __restrict body_species = nullptr;  // per body
  const double* __restrict weight = nullptr;     // per member: w_se
};

namespace kernels {

// pf.beta of every particle by the Lu-Wei-Wei law against the sampled fluid (run after
// sample_fluid). A lone sphere: its own slip, eps and diameter (d_prj = d_pv, psi = 1). A body: the
// slip of its centre of mass against the w_se-weighted mean of the fluid its sub-spheres sampled,
// the same mean of their void fraction, and d_prj the projected-area diameter of the whole clump
// normal to that slip for its current orientation (the z axis at zero slip); each sub-sphere then
// gets w_se V_p k, so the body feels k V_p (u - V) in a uniform stream at rest, and the fluid
// force of each sub-sphere, beta_se (u_se - v_se), at its own velocity V + w x r, gives the body a
// torque (rotational drag, and the lever arms of the fluid it samples). The fluid takes the same
// beta_se at the sub-spheres' points (deposit_drag), so the momentum exchanged is exactly equal
// and opposite. One writer per particle, one per body.
void body_drag_coefficients(const ParticleView& p, const BodyView& b, const BodyDragView& bd,
                            const ParticleFluidView& pf, const DragParams& d);

}  // namespace kernels
}  // namespace cakeflow
