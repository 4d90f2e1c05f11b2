// host/packing_metrics.hpp -- measurements of a packed bed and of the flow through it (sec. 4.3.1.2, 4.3.3).
#pragma once

#include <vector>

#include "cakeflow/params.hpp"
#include "fluid.hpp"
#include "particles.hpp"

namespace cakeflow {

struct BedMetrics {
  double bed_height = 0.0;          // z of the topmost particle centre [m]
  double void_fraction_top = 0.0;   // 1 - V_p / (A H), H = bed_height (reference, sec. 4.3.1.2)
  double void_fraction_bulk = 0.0;  // of the slab [slab_lo, slab_hi], exact sphere-slab volumes
  double slab_lo = 0.0, slab_hi = 0.0;
  double coordination_mean = 0.0;       // particle-particle contacts per particle, all particles
  double coordination_mean_bulk = 0.0;  // the same for centres inside the slab
  std::vector<long> coordination_histogram;  // [k] = number of particles with k contacts
  double max_overlap_ratio = 0.0;
};

// Volume of a sphere (centre z, radius r) between the planes z = a and z = b.
double sphere_slab_volume(double z, double r, double a, double b);

// `margin`: thickness excluded at the bottom and below the top for the bulk slab (3 d).
BedMetrics bed_metrics(const ParticleSoA& p, const Box& box, const std::vector<int>& coordination,
                       const std::vector<double>& overlap_ratio, double margin);

// Modified pressure P = p - rho g.x at height z of a through-flow (sec. 4.3.1.2): layer means,
// linear between layer centres (extrapolated above the top centre); P = 0 at the outlet face z = 0
// (Table 4.1). The reference's cake pressure drop is P at the inlet over the bed height.
double modified_pressure_at(const FluidSolver& fs, double z);

// Inside the bed, away from the filter and the bed top: the least-squares slope dpdz of the
// layer-mean modified pressure over the fluid layers whose centres lie in [lo, hi], and the mean
// void fraction of those layers. Returns the number of layers (the slope needs 2).
int interior_gradient(const FluidSolver& fs, double lo, double hi, double& dpdz, double& eps_mean);

}  // namespace cakeflow
