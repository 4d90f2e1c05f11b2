// cakeflow/params.hpp -- plain-old-data parameter blocks handed to kernels (SI units).
//
// The host parses materials and mixes them per species pair (Eqs. 2.40, 2.41, 2.44, 2.47); kernels
// only read these tables. Wall materials occupy the indices after the particle species, so one square
// table `pair[a * n_mat + b]` serves particle-particle and particle-wall contacts alike.
#pragma once

#include "cakeflow/parallel.hpp"

namespace cakeflow {

inline constexpr int kMaxMaterials = 8;
inline constexpr int kMaxWalls = 8;

// One species pair (or species-wall pair) of the contact law.
struct PairLaw {
  double e_star = 0.0;  // effective Young's modulus E*, Eq. 2.40 [Pa]
  double g_star = 0.0;  // effective shear modulus G*, Eq. 2.47 [Pa]
  double beta = 0.0;    // ln(e_n) / sqrt(ln(e_n)^2 + pi^2) <= 0, damping factor of Eqs. 2.43, 2.49
  double mu_s = 0.0;    // sliding friction, Eq. 2.45
  double mu_r = 0.0;    // rolling friction, Eq. 2.51
  double w_adh = 0.0;   // work of adhesion W_a, Eq. 2.54 [J/m^2]
  // Derived once on the host (mix_pair), so the kernel multiplies instead of re-deriving:
  double k_n = 0.0;  // 4/3 E*                           (Eq. 2.39: f = k_n sqrt(R*) delta^3/2)
  double k_t = 0.0;  // 8 G*                             (Eq. 2.46: k = k_t sqrt(R* delta))
  double c_n =
      0.0;  // -2 sqrt(5/6) beta sqrt(2 E*)     (Eq. 2.43: gamma = c_n sqrt(m*) (R* delta)^1/4)
  double c_t = 0.0;    // -2 sqrt(5/6) beta sqrt(8 G*)     (Eq. 2.49, with G*: see laws/contact.hpp)
  double f_adh = 0.0;  // 3/2 pi W_a                       (Eq. 2.54: F_JKR = f_adh R*)
  // The JKR term of the load that limits sliding and sets the rolling torque, load =
  // |f_el + f_adh_load R*|: -f_adh for the seed's net normal force (Eqs. 2.45, 2.53, 2.56), +f_adh
  // for Thornton-Yin's f_el + F_JKR (interaction.adhesive_load; host/materials.cpp).
  double f_adh_load = 0.0;
};

struct ContactTable {
  int n_mat = 0;  // particle species + wall materials
  PairLaw pair[kMaxMaterials * kMaxMaterials];
  const PairLaw& at(int a, int b) const { return pair[a * n_mat + b]; }
  PairLaw& at(int a, int b) { return pair[a * n_mat + b]; }
};

// Infinite planes: points p with (p - origin) . normal >= 0 are inside the domain.
struct WallSet {
  int n = 0;
  double ox[kMaxWalls], oy[kMaxWalls], oz[kMaxWalls];
  double nx[kMaxWalls], ny[kMaxWalls], nz[kMaxWalls];
  int material[kMaxWalls];  // index into ContactTable (>= number of particle species)
};

// Lubrication between surfaces in a liquid (Eqs. 2.34-2.35): LubricationParams, with its law in
// cakeflow/laws/lubrication.hpp.

// Simulation box; periodic axes wrap positions and use the minimum image for pair distances.
struct Box {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
  double len[3] = {0, 0, 0};
  int periodic[3] = {0, 0, 0};
};

}  // namespace cakeflow
