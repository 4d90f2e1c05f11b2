// host/clump_properties.hpp -- mass, centre of mass and inertia of a multisphere clump: a union of
// overlapping sub-spheres of one density (sec. 2.4.3.1, Eqs. 2.57-2.61 with the overlaps counted
// once), implemented in host/clump_properties.cpp.
//
// Two ways, both on the union, never on the sum of the spheres:
//  - exact: inclusion-exclusion over the pairwise lenses, sum of the spheres minus the lens of
//    every overlapping pair, with the lens integrals in closed form (spherical caps). Exact when
//    no three sub-spheres overlap one another (no triangle in the overlap graph), so every
//    point of the union lies in at most two sub-spheres: always for one or two spheres and for
//    chains.
//  - numerical, otherwise: rays along z through an n x n grid of cell centres over the clump's
//    x-y extent; on each ray the union of the spheres' chords is merged and its moments
//    integrated exactly, the x-y integral is the midpoint rule. Done at n and 2n; the 2n result
//    is returned with `error`: twice the largest difference between the two resolutions,
//    relative to the quantity's scale (volume, bounding radius for the centre of mass, trace of
//    the inertia tensor). With an error O(h^p), |Q_2n - exact| = |Q_2n - Q_n| / (2^p - 1), below
//    the stated error for any p >= 0.6; the silhouette's edges give p of about 1.2 (measured:
//    2.4e-6 actual against 6.1e-6 stated, n = 384, tests/test_clump.cpp checks it).
#pragma once

#include <array>
#include <vector>

namespace cakeflow {

struct SubSphere {
  double x = 0.0, y = 0.0, z = 0.0, r = 0.0;  // centre and radius [m]
};

struct ClumpProperties {
  double volume = 0.0;              // of the union [m^3]
  double mass = 0.0;                // density x volume (Eq. 2.57) [kg]
  std::array<double, 3> com{};      // centre of mass in the input frame (Eq. 2.58) [m]
  double inertia[3][3] = {};        // inertia tensor about the centre of mass, input frame
  std::array<double, 3> moments{};  // principal moments, ascending (Eqs. 2.59-2.61) [kg m^2]
  // Principal axes: axes[k] is the unit axis of moments[k] in the input frame; the rows form a
  // right-handed rotation (body -> input frame: columns of the transpose).
  double axes[3][3] = {};
  bool exact = false;  // closed-form inclusion-exclusion (else the numerical integration)
  double error = 0.0;  // stated relative error bound (0 when exact, up to round-off)
  // The sub-spheres in the principal body frame: centre relative to the centre of mass, along
  // the principal axes.
  std::vector<SubSphere> body;
  // Radius of the smallest sphere about the centre of mass that holds the clump [m].
  double bounding_radius = 0.0;
  // Diameter of the sphere of the same volume [m].
  double volume_diameter = 0.0;
};

// Properties of the union of `spheres` (all r > 0) of `density`; `resolution` is n of the
// numerical integration (rays per axis at the coarse level).
ClumpProperties clump_properties(const std::vector<SubSphere>& spheres, double density,
                                 int resolution = 384);

// Index of the first sub-sphere that no chain of overlapping sub-spheres (centre distance below
// the sum of radii) joins to sub-sphere 0; -1 when the clump is connected.
int disconnected_sphere(const std::vector<SubSphere>& spheres);

// Eigen-decomposition of a symmetric 3 x 3 matrix (cyclic Jacobi): values ascending, vectors[k]
// the unit eigenvector of values[k], rows forming a right-handed frame.
void symmetric_eigen(const double a[3][3], double values[3], double vectors[3][3]);

// Shape descriptors of a clump (sec. 2.3.4.2): the volume-equivalent diameter (Eq. 2.18) and the
// sphericity (Eq. 2.23) from the union's volume and surface. The surface is exact (each sub-sphere
// minus the caps the others cut from it) when no three sub-spheres overlap one another, as for the
// volume; otherwise n Fibonacci-lattice points per sub-sphere count the share of its surface no
// other covers, at n and 2n, with `surface_error` twice their relative difference.
struct ShapeDescriptors {
  double volume = 0.0;           // of the union [m^3]
  double volume_diameter = 0.0;  // d_pv [m]
  double surface_area = 0.0;     // of the union [m^2]
  double sphericity = 1.0;       // psi = pi^(1/3) (6 V)^(2/3) / A
  bool exact = false;
  double volume_error = 0.0;   // ClumpProperties::error
  double surface_error = 0.0;  // stated relative error of the surface (and of psi)
};
ShapeDescriptors shape_descriptors(const std::vector<SubSphere>& spheres, int points = 20000,
                                   bool force_lattice = false);

// The area of the clump's projection along `dir` (any length): the union of its sub-spheres' discs
// on the plane normal to dir, exact (cakeflow/laws/lu_wei_wei.hpp, up to lww::kMaxDiscs
// sub-spheres) [m^2]; the projected-area diameter d_prj = sqrt(4 A / pi) of Eq. 2.21 [m].
double projected_area(const std::vector<SubSphere>& spheres, const double dir[3]);
double projected_diameter(const std::vector<SubSphere>& spheres, const double dir[3]);
// The crosswise sphericity: the cross-section of the volume-equivalent sphere over the projected
// area normal to the motion, (d_pv / d_prj)^2.
double crosswise_sphericity(double volume_diameter, double projected_diameter);

}  // namespace cakeflow
