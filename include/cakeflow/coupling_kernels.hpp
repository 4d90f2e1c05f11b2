// cakeflow/coupling_kernels.hpp -- kernel entry points of the particle-fluid coupling:
// void-fraction and drag deposition by the divided 29-point method and the sampling of the fluid
// at the particles (kernels/voidfraction.cpp, sec. 2.6, Eqs. 2.71-2.73) and the fluid forces on the particles (kernels/drag.cpp, Eqs. 2.8-2.16,
// 2.31). Deposition is a scatter over coloured blocks of cells: each particle adds its 29 points'
// weights to the cells they fall in; blocks of one colour cannot write the same cell, so a colour
// runs in parallel with no atomics, and every cell sums in a fixed order (colour, block, cell,
// particle in cell order, point) for any number of threads.
#pragma once

#include "cakeflow/fluid_kernels.hpp"
#include "cakeflow/grid.hpp"
#include "cakeflow/particles.hpp"

namespace cakeflow {

// The 29 sub-regions of the divided method (sec. 2.6.1-2.6.2): the centre, 14 points at 0.62761 R
// and 14 at 0.90853 R along the 6 axis and 8 body-diagonal directions; equal volumes (1/29 each).
inline constexpr int kDividedPoints = 29;

// Particles sorted by the fluid cell of their centre: the particles of cell c are
// order[cell_start[c] .. cell_start[c+1]).
struct CellParticles {
  const Index* __restrict cell_start = nullptr;
  const Index* __restrict order = nullptr;
  // The largest particle radius (sets the colour blocks); 0: found from the radii, which must then
  // be host addresses (a host run).
  double r_max = 0.0;
};

// Per-particle coupling state, indexed by the particle's persistent id (so it survives the DEM's
// re-sorts): the fluid seen by the particle, frozen over one fluid step, and its drag coefficient.
struct ParticleFluidView {
  double* __restrict ux = nullptr;  // fluid velocity at the particle (29-point mean) [m/s]
  double* __restrict uy = nullptr;
  double* __restrict uz = nullptr;
  double* __restrict eps = nullptr;    // void fraction at the particle
  double* __restrict dmean = nullptr;  // mass-weighted mean diameter <d> at the particle (Eq. 2.15)
  double* __restrict fx = nullptr;  // pressure-gradient + viscous-stress force (Eqs. 2.8, 2.9) [N]
  double* __restrict fy = nullptr;
  double* __restrict fz = nullptr;
  double* __restrict beta = nullptr;  // drag coefficient: f_d = beta (u - v) [kg/s]
  // The volume a particle deposits and feels the pressure gradient on [m^3], by id; nullptr: its
  // sphere's. A multisphere sub-sphere's is w_se V_p (Eq. 2.74; host/body_coupling.hpp).
  const double* __restrict volume = nullptr;
};

CAKEFLOW_KERNEL_BEGIN
struct FluidForce {
  double x, y, z;
};
// The fluid force on a particle of id `id` at velocity v against the frozen fluid (sec. 2.3.2-2.3.4):
// drag beta (u - v) with the coefficient of the last fluid step (Eqs. 2.10-2.16 / 2.31), plus the
// sampled pressure-gradient and viscous-stress force (Eqs. 2.8, 2.9). The contact pass that ends a
// DEM step adds it to the contact force (kernels::contact_halo, contact_halo_step) at the half-step
// velocity, before the closing half-kick.
inline FluidForce fluid_force(const ParticleFluidView& pf, Id id, double vx, double vy, double vz)
{
  const double b = pf.beta[id];
  return {b * (pf.ux[id] - vx) + pf.fx[id], b * (pf.uy[id] - vy) + pf.fy[id],
          b * (pf.uz[id] - vz) + pf.fz[id]};
}
CAKEFLOW_KERNEL_END

// Drag closure and fluid properties for the particle forces.
// LuWeiWei: multisphere bodies (and lone spheres) by kernels::body_drag_coefficients
// (cakeflow/body_coupling.hpp), not by drag_coefficients.
enum class DragLaw : int {
  Beetstra = 0,
  Ergun = 1,
  ErgunFand = 2,
  DiFelice = 3,
  Gidaspow = 4,
  LuWeiWei = 5
};
// Beetstra's poly-disperse factor (cakeflow/laws/drag.hpp): the Model A reading of the erratum
// (p = y, the default) or the seed's Eq. 2.11 as printed (drag.polydisperse).
enum class PolyFactor : int { ModelA = 0, Seed = 1 };
struct DragParams {
  DragLaw law = DragLaw::Beetstra;
  PolyFactor poly = PolyFactor::ModelA;
  double rho = 1000.0, mu = 1e-3;
  double ergun_a = 150.0, ergun_b = 1.75;
  double eps_min = 0.1;  // floor of the void fraction seen by a drag law
  // Wall hindrance of a sphere settling in a bounded column (drag.column_diameter > 0): the drag
  // coefficient is multiplied by drag::wall_factor (cakeflow/laws/drag.hpp, Francis 1933).
  double column_diameter = 0.0;  // m; 0: unbounded
  double wall_exponent = 4.0;    // Francis (1933) Stokes-regime exponent
  // Voidage exponent chi of Di Felice's eps^-chi (drag.voidage_exponent > 0 replaces his
  // Re-dependent chi): the hindered-settling exponent of a suspension.
  double voidage_exponent = 0.0;
  // Self-induced velocity correction of the sampled liquid (drag.self_induced, docs/physics.md):
  // the liquid a particle's own drag sets moving in its cells is removed from the velocity it
  // samples, and its own volume from the void fraction its law sees, in the dilute limit only
  // (kernels::correct_self_induced).
  bool self_induced = false;
};

// The self-induced velocity of a particle's own point force F in the fluid it samples (Balachandar,
// Liu and Lakhote 2019, J. Comput. Phys. 376), for the 29-point trilinear deposition and sampling on
// the MAC grid, measured in this solver in Stokes flow (tests/test_self_induced.cpp): component a
// is U_a F_a / (mu h), h = (h_x h_y h_z)^(1/3), U_a = kSelfInducedTransverse O_b O_c +
// kSelfInducedAxial O_a + kSelfInducedBase with O_d the particle's self-overlap along axis d (1 at a
// cell centre, 1/2 on a face: it samples its own force 1.7 x as strongly at a cell centre as at a
// cell edge), reduced at finite Reynolds number by 1 / (1 + Re_sigma / 2), the form of the
// Gaussian-regularised Oseenlet's factor, Re_sigma = rho |u - v| sigma / mu, sigma = 1.3 h
// (kernels/voidfraction.cpp, fitted; docs/physics.md). Applied with the weight
// 1 - phi_other / kSelfInducedDilute (0 beyond): phi_other is the solid fraction the particle
// samples besides its own volume.
inline constexpr double kSelfInducedTransverse = 0.0802;
inline constexpr double kSelfInducedAxial = 0.0137;
inline constexpr double kSelfInducedBase = 0.0280;
inline constexpr double kSelfInducedDilute = 0.01;

namespace kernels {

// Eq. 2.71-2.73: solid volume per cell (all species; the volume of the biggest species alone,
// Eq. 2.72, is not formed: nothing reads it), the particle mass and mass / d per cell (for <d>,
// Eqs. 2.15-2.16). Points outside the grid in z are counted in
// the boundary cell (volume is conserved exactly); x and y wrap periodically.
// linear = false: each of the 29 points goes to the cell it lies in (the reference's method);
// linear = true: each point is shared between the 8 nearest cell centres with trilinear weights, so
// eps changes continuously as particles move (no jumps of V_p / 29 when a point crosses a face,
// which would demand a spurious fluid displacement through d eps/dt).
// The fluid cell of each particle's centre (clamped into the grid), the key of the cell sort
// (counting_sort -> CellParticles).
void particle_cells(const ParticleView& p, const FluidGrid& g, int* cell_of);
// Per cell, from deposit_volume's sums: eps = max(1 - solid / V_cell, eps_min), with its previous
// value into eps_old (first: the new value, no d eps/dt at the first step), and <d> = mass /
// mass_over_d (0 in an empty cell).
void void_fraction_cells(const FluidGrid& g, double eps_min, bool first, const double* solid,
                         const double* mass, const double* mass_over_d, double* eps,
                         double* eps_old, double* dmean);
// Per cell, from deposit_drag's sums: Eq. 2.75's coefficient beta_sum / V_cell and the mean
// particle velocity beta_v / beta_sum (0 in a cell without drag).
void cell_drag_fields(const FluidGrid& g, const double* beta_sum, const double* beta_vx,
                      const double* beta_vy, const double* beta_vz, double* beta, double* upx,
                      double* upy, double* upz);
// volume, pmass (by id, or nullptr: the sphere's volume and p.mass): what each particle deposits
// (a multisphere sub-sphere: w_se V_p and w_se m of its body, Eq. 2.74).
void deposit_volume(const ParticleView& p, const FluidGrid& g, CellParticles s, bool linear,
                    double* solid, double* mass, double* mass_over_d,
                    const double* volume = nullptr, const double* pmass = nullptr);
// Eq. 2.75 hooks: sum over points of beta_p / 29 and beta_p v_p / 29 per cell [kg/s, kg m/s^2].
// du*: the self-induced velocity correction by id (correct_self_induced) or nullptr: the fluid
// exchanges beta_p (v_p - du_p - u), the reaction to what the particle takes.
void deposit_drag(const ParticleView& p, const ParticleFluidView& pf, const FluidGrid& g,
                  CellParticles s, bool linear, double* beta, double* beta_vx, double* beta_vy,
                  double* beta_vz, const double* dux = nullptr, const double* duy = nullptr,
                  const double* duz = nullptr);
// The mean over a particle's 29 points of cell-centred fields (the adjoint of the deposition): the
// fluid velocity, void fraction and <d> into pf, and the force -V_p (grad p - div tau) into pf.f*.
// cu*: cell-centred velocity; gp*: cell-centred grad p - div tau [Pa/m].
void sample_fluid(const ParticleView& p, const FluidGrid& g, bool linear, const double* cux,
                  const double* cuy, const double* cuz, const double* eps, const double* dmean,
                  const double* gpx, const double* gpy, const double* gpz,
                  const ParticleFluidView& pf);
// The self-induced velocity correction (DragParams::self_induced; see kSelfInduced*): run after
// sample_fluid, with pf.beta the coefficient of the last interval (the drag the particle exerts is
// beta (u - v)); adds the estimate of the particle's own disturbance, delta, to pf.u* (the
// undisturbed liquid the closure is evaluated at) and writes delta to du* by id (the fluid takes
// beta (v - delta - u) in exchange, deposit_drag). A particle without drag yet (beta = 0) gets none.
// With the same weight it removes the particle's own volume from the void fraction its law sees:
// pf.eps += w phi_own (capped at 1), the shift written to deps by id (if not nullptr); the cells'
// eps, which the fluid's continuity uses, is unchanged.
void correct_self_induced(const ParticleView& p, const FluidGrid& g, bool linear,
                          const DragParams& d, const ParticleFluidView& pf, double* dux,
                          double* duy, double* duz, double* deps = nullptr);
// Cell-centred fields for the particle coupling (kernels/voidfraction.cpp, beside the sampling
// they feed): velocity (mean of the two faces) and grad p - mu lap(u) (the pressure gradient minus
// the viscous stress divergence, Eqs. 2.8-2.9), from face gradients: an outlet face sees p = 0 half
// a cell away; a wall or inlet face takes the gradient of the adjacent interior face.
void cell_fields(const FluidView& f, const FluidProps& pr, double* cux, double* cuy, double* cuz,
                 double* gpx, double* gpy, double* gpz);

// --- drag.cpp ---------------------------------------------------------------------------------
// The drag coefficient of every particle against the frozen fluid at its current velocity
// (Eqs. 2.10-2.16 Beetstra with the poly-disperse factor of Eq. 2.11; Eq. 2.31 Ergun; Di Felice;
// Gidaspow); writes pf.beta[id].
void drag_coefficients(const ParticleView& p, const ParticleFluidView& pf, const DragParams& d);

}  // namespace kernels
}  // namespace cakeflow
