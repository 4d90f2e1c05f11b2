// host/body_coupling.hpp -- the Lu-Wei-Wei drag (drag.model = "lu_wei_wei", sec. 2.3.4.2) of a
// coupled run, implemented in host/body_coupling.cpp: the law's constants per species, each body
// member's share w_se of its body (Eq. 2.74), and per particle id the volume and mass it deposits
// into the fluid cells (w_se V_p and w_se m for a sub-sphere, its own for a lone sphere) and
// feels the pressure gradient on. The Coupling calls it in place of the sphere drag kernel.
#pragma once

#include <vector>

#include "cakeflow/body_coupling.hpp"
#include "case.hpp"
#include "clump_properties.hpp"
#include "output.hpp"
#include "particles.hpp"

namespace cakeflow {

class BodyCoupling {
 public:
  // From the case's species (their shapes) and the particles and bodies as inserted; fluid
  // density rho, viscosity mu and gravity |g| for Eq. 2.28's terminal velocity (Eqs. 2.25-2.30).
  BodyCoupling(const Case& c, const ParticleSoA& p, const BodySoA& b, double rho, double mu,
               double g);
  // pf.beta of every particle (kernels::body_drag_coefficients).
  void coefficients(ParticleSoA& p, BodySoA& b, const ParticleFluidView& pf, const DragParams& d);
  std::vector<lww::Shape> shape;  // per species
  std::vector<double> volume;     // per species: V_p of one particle (the union for a clump)
  std::vector<double> weight;     // per body member
  std::vector<int> body_species;  // per body
  // By particle id: the volume and the mass its 29 points deposit (Eq. 2.74).
  std::vector<double> id_volume, id_mass;
};

// The shape descriptors of every species (a sphere's: psi = 1), for body_records.
std::vector<ShapeDescriptors> species_shapes(const Case& c);
// The bodies as result.h5 records them (io::ResultWriter::bodies): centre of mass, velocity,
// the main axis R e_1 (the principal axis of the smallest moment: a two-sphere clump's line of
// centres), the quaternion, the species' d_pv and psi, and the projected-area diameter and
// crosswise sphericity normal to the body's velocity for its current orientation (z at rest).
io::ResultWriter::Bodies body_records(const std::vector<ShapeDescriptors>& shapes,
                                      const ParticleSoA& p, const BodySoA& b);

}  // namespace cakeflow
