// host/packing_metrics.hpp -- measurements of a packed bed and of the flow through it (sec. 4.3.1.2, 4.3.3).
#pragma once

#include <array>
#include <vector>

#include "cakeflow/params.hpp"
#include "fluid.hpp"
#include "json.hpp"
#include "output.hpp"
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

// Volume of the lens in which two spheres of radii r1, r2 with centres d apart overlap (the
// smaller sphere when one holds the other, 0 when they do not touch).
double lens_volume(double r1, double r2, double d);
// The part of that lens between the planes z = a and z = b; (dx, dy, dz) the centre of sphere 2
// relative to sphere 1, z1 sphere 1's height. The whole lens in closed form (lens_volume), a cut
// one as the integral over z of the area of the two discs' intersection (composite 4-point
// Gauss-Legendre, 64 panels over the cut extent: relative error below 1e-6 of the lens, checked
// against the closed form in tests/test_packing_metrics.cpp).
double lens_slab_volume(double z1, double r1, double dx, double dy, double dz, double r2, double a,
                        double b);

// The solid of multisphere bodies for the measures below: the sum of the sub-spheres' volumes
// counts every lens where two sub-spheres of one body overlap twice, so those lenses are
// subtracted (exact inclusion-exclusion when no three sub-spheres of a body overlap one another,
// as host/clump_properties.hpp). A body with such a triple overlap gets no lenses: each of its
// sub-sphere volumes is weighted by V_union / (sum of its sub-sphere volumes) instead (exact for
// the whole body, proportional for a cut one).
struct BodyOverlaps {
  std::vector<std::array<Index, 2>> lenses;  // particle indices of the overlapping pairs
  std::vector<double> weight;                // per particle; empty: all 1
};
// From the bodies' members and body-frame offsets (the measures take the current positions, with
// the minimum image across periodic faces); empty without bodies.
BodyOverlaps body_overlaps(const ParticleSoA& p, const BodySoA& bodies);

// `margin`: thickness excluded at the bottom and below the top for the bulk slab (3 d). With
// `overlaps` (multisphere bodies) the solid is the union of each body's sub-spheres.
BedMetrics bed_metrics(const ParticleSoA& p, const Box& box, const std::vector<int>& coordination,
                       const std::vector<double>& overlap_ratio, double margin,
                       const BodyOverlaps* overlaps = nullptr);

// Modified pressure P = p - rho g.x at height z of a through-flow (sec. 4.3.1.2): layer means,
// linear between layer centres (extrapolated above the top centre); P = 0 at the outlet face z = 0
// (Table 4.1). The reference's cake pressure drop is P at the inlet over the bed height.
double modified_pressure_at(const FluidSolver& fs, double z);

// Inside the bed, away from the filter and the bed top: the least-squares slope dpdz of the
// layer-mean modified pressure over the fluid layers whose centres lie in [lo, hi], and the mean
// void fraction of those layers. Returns the number of layers (the slope needs 2).
int interior_gradient(const FluidSolver& fs, double lo, double hi, double& dpdz, double& eps_mean);

// A void fraction profile over height: eps[k] is the void fraction of the horizontal slab
// [z_lo + k bin, z_lo + (k + 1) bin] [-]; z in m.
struct VoidProfile {
  double z_lo = 0.0, bin = 0.0;
  std::vector<double> eps;
};

// Sec. 4.3.1.2's measure per slab: 1 - (sum of the exact sphere-slab volumes) / (A bin) in `nbins`
// slabs of height `bin` from the box bottom up (A = the box's cross-section).
VoidProfile particle_void_profile(const ParticleSoA& p, const Box& box, double bin, int nbins,
                                  const BodyOverlaps* overlaps = nullptr);

// The layer means of the fluid cells' void fraction as the coupling deposited it (Eqs. 2.71-2.73).
VoidProfile cell_void_profile(const FluidSolver& fs);

// The void fraction of the cells inside the cake: the mean over the layers lying wholly in
// [z_lo, z_lo + height] (height: the cake height H of sec. 4.3.1.2, the top particle centre);
// every cell of a layer counts equally. Returns the number of layers (eps_mean = 0 when none).
int cake_cell_void_fraction(const VoidProfile& layers, double height, double& eps_mean);

// Darcy's law, U = k (dP/dz) / mu: k = mu U / (dP/dz) [m^2] (U superficial [m/s], mu [Pa s],
// dP/dz the modified-pressure gradient [Pa/m]).
double darcy_permeability(double mu, double u, double dpdz);

// Ruth's cake filtration law, dP = alpha mu U w (w the dry cake mass per filter area [kg/m^2]),
// applied to a section of height dz of solid density rho_s and void fraction eps, whose
// w = rho_s (1 - eps) dz: alpha = (dP/dz) / (mu U rho_s (1 - eps)) [m/kg].
double ruth_specific_resistance(double dpdz, double mu, double u, double rho_s, double eps);

// Kozeny-Carman for spheres of diameter d: k = eps^3 d^2 / (180 (1 - eps)^2) [m^2] (Eq. 4.1's
// viscous term with the Carman constant 180 in place of 182).
double kozeny_carman_permeability(double eps, double d);

// Kozeny-Carman in Ruth's form: alpha = 1 / (k rho_s (1 - eps)) = 180 (1 - eps) / (rho_s d^2 eps^3)
// [m/kg].
double kozeny_carman_specific_resistance(double eps, double d, double rho_s);

// Eq. 4.1 (Ergun with Fand's coefficients 182, 1.92): the pressure drop per height [Pa/m].
double ergun_41_gradient(double eps, double d, double mu, double rho, double u);

// What a through-flow run knows of its cake, for cake_flow_keys.
struct CakeFlowInput {
  double mu = 0.0, rho = 0.0;  // liquid viscosity [Pa s], density [kg/m^3]
  double u = 0.0;              // superficial velocity [m/s]
  double d = 0.0;              // particle diameter (Eq. 2.15's mean for a mixture) [m]
  double rho_s = 0.0;          // solid density (total mass / total volume) [kg/m^3]
  double dpdz = 0.0;           // interior modified-pressure gradient [Pa/m]
  double eps = 0.0;            // void fraction of the cells the gradient was fitted over [-]
  double pressure_drop = 0.0;  // modified-pressure drop across the whole cake [Pa]
  double mass_per_area = 0.0;  // dry cake mass per filter area [kg/m^2]
};

// The cake's permeability and specific resistance into a summary: measured (Darcy, Ruth: from the
// interior gradient and the void fraction of its cells; Ruth's also over the whole cake, dP / (mu U
// w)) and as Kozeny-Carman and Eq. 4.1 predict them at that void fraction. Nothing is set (no
// number that is not finite) when the gradient is not positive or eps is outside (0, 1).
void cake_flow_keys(JsonObject& summary, const CakeFlowInput& in);

// A bed's void fraction over height and in its cells: the particle profile (bins of d_max / 4 from
// the bottom to the top of the highest sphere and one empty bin above, exact sphere volumes), the cell profile (the fluid's layer
// means in a run with liquid; in a dry run the exact volume fractions of the layers of height
// `dry_layer` that the fluid grid would have) and the mean over the cells inside the cake
// (cake_cell_void_fraction, H = the top particle centre above the bottom).
struct CakeVoid {
  VoidProfile particles, cells;
  bool cells_from_fluid = false;
  double bed_height = 0.0, eps_cells = 0.0;
  int layers = 0;
};
CakeVoid cake_void(const ParticleSoA& p, const Box& box, double dmax, const FluidSolver* fs,
                   double dry_layer, const BodyOverlaps* overlaps = nullptr);
// /profiles/void_fraction_particles and /profiles/void_fraction_cells of result.h5.
void write_void_profiles(io::ResultWriter& out, const CakeVoid& v);
// void_fraction_cake_cells, cake_cell_layers, void_fraction_profile_bin into a summary.
void cake_void_keys(JsonObject& summary, const CakeVoid& v);

}  // namespace cakeflow
