// The Lu-Wei-Wei drag (cakeflow/laws/lu_wei_wei.hpp, Eqs. 2.17-2.31) against hand evaluations of
// the printed equations, the projected area of clumps (Eqs. 2.21-2.22 generalised) and the shape
// descriptors (Eqs. 2.18, 2.23; host/clump_properties.cpp) against closed forms, the body drag
// kernel (kernels/drag_bodies.cpp) against the law for a clump in a uniform stream, and the
// coupling with clumps (Eq. 2.74's deposited volume, the momentum exchanged).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "body_coupling.hpp"
#include "cakeflow/body_coupling.hpp"
#include "cakeflow/parallel.hpp"
#include "cakeflow/laws/lu_wei_wei.hpp"
#include "clump_properties.hpp"
#include "coupling.hpp"
#include "dem.hpp"
#include "fluid.hpp"
#include "particles.hpp"

using namespace cakeflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The hand values below were evaluated from the printed equations in Python (double precision):
//   K1 = 1 / (d_prj / (3 d_pv) + 2 / (3 sqrt(psi)))                         (Eq. 2.21)
//   K2 = 10^(1.8148 (-log10 psi)^0.5743)                                    (Eq. 2.24)
//   Re = eps rho slip d_pv / mu                                             (Eq. 2.20)
//   C_D = 24/(Re K1) (1 + 0.1118 (Re K1 K2)^0.6567) + 0.4305 Re K1 K2^2 / (Re K1 K2 + 3305)  (2.19)
//   dilute = 3 rho eps C_D eps^exponent slip / (4 d_pv)                     (Eq. 2.17 / V_p)
//   dense = 150 (1-eps) mu / (eps (psi d_pv)^2) + 1.75 slip rho / (psi d_pv) (Eq. 2.31 / V_p)
//   k = (1 - phi) dense + phi dilute, phi = 1/2 + atan(262.5 (eps - 0.8)) / pi
// for rho 1000, mu 1e-3, d_pv 302 um, psi 0.9303, d_prj 320 um, exponent -2.2413. The code and the
// hand evaluation differ only in the order of the same double operations: 1e-12 relative.
lww::Shape shape_d()
{
  lww::Shape s;
  s.d_pv = 302e-6;
  s.psi = 0.9303;
  s.K2 = lww::k2(s.psi);
  s.exponent = -2.2413;
  return s;
}

TEST(LuWeiWei, CorrectionFactorsMatchHandValues)
{
  const lww::Shape s = shape_d();
  EXPECT_NEAR(lww::k1(320e-6, s.d_pv, s.psi), 0.95749622586059846, 1e-14);
  EXPECT_NEAR(s.K2, 1.7723959320355573, 1e-13);
  EXPECT_EQ(lww::k2(1.0), 1.0);  // a sphere: no correction
  EXPECT_NEAR(lww::k1(2e-4, 2e-4, 1.0), 1.0, 1e-15);
}

TEST(LuWeiWei, BranchesAndSwitchMatchHandValues)
{
  const lww::Shape s = shape_d();
  struct Case {
    double eps, slip, dilute, dense, k;
  };
  const Case cases[] = {
      {1.0, 0.04, 374081.93190161628, 249154.12175663622, 373324.58049374557},
      {0.9, 0.04, 459429.70658266346, 460303.02103663853, 459440.2913547252},
      {0.8, 0.04, 578914.89831115969, 724239.14513664145, 651577.02172390057},  // the switch
      {0.5, 0.01, 1176754.1443756756, 1962628.6239591804, 1959452.2662216749},
      {0.95, 0.2, 765564.24693764758, 1345788.5084421299, 770253.80695003376}};
  for (const Case& c : cases) {
    SCOPED_TRACE("eps " + std::to_string(c.eps));
    EXPECT_NEAR(lww::dilute(c.eps, 1000.0, 1e-3, c.slip, 320e-6, s) / c.dilute, 1.0, 1e-12);
    EXPECT_NEAR(lww::dense(c.eps, 1000.0, 1e-3, c.slip, s, 150.0, 1.75) / c.dense, 1.0, 1e-12);
    EXPECT_NEAR(lww::k(c.eps, 1000.0, 1e-3, c.slip, 320e-6, s) / c.k, 1.0, 1e-12);
  }
  // Zero slip: the Stokes limit of the dilute branch, 3/4 rho eps^(1+exponent) 24 mu /
  // (eps rho d_pv K1) / d_pv (hand value), not 0/0.
  EXPECT_NEAR(lww::dilute(0.9, 1000.0, 1e-3, 0.0, 320e-6, s) / 261022.42011303068, 1.0, 1e-12);
  // ... and continuous into it (the next term is O(Re^0.6567) = 1e-4 at slip 1e-8).
  EXPECT_NEAR(lww::dilute(0.9, 1000.0, 1e-3, 1e-8, 320e-6, s) / 261022.42011303068, 1.0, 1e-3);
}

// An isolated sphere (psi = 1, d_prj = d, eps = 1): the dilute branch is k V_p = C_D rho pi d^2 / 8
// slip, the correlation's own drag curve, C_D = 24/Re (1 + 0.1118 Re^0.6567) + 0.4305 /
// (1 + 3305 / Re) (1e-12: round-off). The switch leaves the dense branch a share 1 - phi(1) =
// 1/2 - atan(52.5) / pi = 0.606 % at eps = 1, as in drag::gidaspow: k is dilute + 0.00606 (dense -
// dilute), 1e-12.
TEST(LuWeiWei, IsolatedSphereFeelsItsDragCurve)
{
  lww::Shape s;
  s.d_pv = 500e-6;
  const double share = 0.5 - std::atan(52.5) / kPi;
  EXPECT_NEAR(share, 0.006062, 1e-6);
  for (double slip : {1e-3, 1e-2, 0.1, 1.0}) {
    const double re = 1000.0 * slip * s.d_pv / 1e-3;
    const double cd =
        24.0 / re * (1.0 + 0.1118 * std::pow(re, 0.6567)) + 0.4305 / (1.0 + 3305.0 / re);
    const double vp = kPi / 6.0 * std::pow(s.d_pv, 3);
    const double dil = lww::dilute(1.0, 1000.0, 1e-3, slip, s.d_pv, s);
    EXPECT_NEAR(dil * vp * slip / (cd * 1000.0 * kPi * s.d_pv * s.d_pv / 8.0 * slip * slip), 1.0,
                1e-12)
        << slip;
    const double den = lww::dense(1.0, 1000.0, 1e-3, slip, s, 150.0, 1.75);
    EXPECT_NEAR(lww::k(1.0, 1000.0, 1e-3, slip, s.d_pv, s) / (dil + share * (den - dil)), 1.0,
                1e-12);
  }
}

// Eq. 2.28 at the properties of Table 4.9 gives Table 4.10's 9.02 and 4.14 cm/s (to the printed
// rounding: 9.0208 and 4.1508 computed, 0.3 %); Eq. 2.30's exponents those of Table 4.12 for D and
// E (-2.2413 and -0.582 computed against -2.2463 and -0.593 printed; 0.02 allows the printed
// sphericities' rounding).
TEST(LuWeiWei, TerminalVelocityAndExponentsMatchTheTables)
{
  const double g = 9.81;
  EXPECT_NEAR(lww::terminal_velocity(532e-6, 0.9954, 2500.0, 1000.0, 1e-3, g) / 0.0902, 1.0, 3e-3);
  EXPECT_NEAR(lww::terminal_velocity(302e-6, 0.9303, 2500.0, 1000.0, 1e-3, g) / 0.0414, 1.0, 3e-3);
  EXPECT_NEAR(lww::suspension_exponent(302e-6, 0.9303, 2500.0, 1000.0, 1e-3, g), -2.2463, 0.02);
  EXPECT_NEAR(lww::suspension_exponent(302e-6, 0.8158, 2500.0, 1000.0, 1e-3, g), -0.593, 0.02);
}

// Lens of two discs of radius r whose centres lie d apart.
double lens(double r, double d)
{
  return 2.0 * r * r * std::acos(d / (2.0 * r)) - 0.5 * d * std::sqrt(4.0 * r * r - d * d);
}

// The union of discs against closed forms: two equal (Eq. 2.22), a chain of three with no triple
// overlap (inclusion-exclusion), a disc inside another, two equal discs at one centre. Round-off:
// 1e-12 relative.
TEST(ProjectedArea, UnionOfDiscsMatchesClosedForms)
{
  const double r = 1.0;
  for (double z : {0.0, 0.1, 0.56, 1.0, 1.41, 1.999, 2.0, 3.0}) {
    const double cx[2] = {0.3, 0.3 + z * 0.6}, cy[2] = {-0.2, -0.2 + z * 0.8}, rr[2] = {r, r};
    const double want = z >= 2.0 ? 2.0 * kPi : 2.0 * kPi - lens(r, z);
    EXPECT_NEAR(lww::union_disc_area(2, cx, cy, rr) / want, 1.0, 1e-12) << z;
    EXPECT_NEAR(lww::two_disc_area(r, z) / want, 1.0, 1e-12) << z;
  }
  const double cx[3] = {0.0, 1.5, 3.0}, cy[3] = {0.0, 0.0, 0.0}, rr[3] = {1.0, 1.0, 1.0};
  EXPECT_NEAR(lww::union_disc_area(3, cx, cy, rr) / (3.0 * kPi - 2.0 * lens(1.0, 1.5)), 1.0, 1e-12);
  const double ix[2] = {0.0, 0.2}, iy[2] = {0.0, 0.1}, ir[2] = {1.0, 0.5};
  EXPECT_NEAR(lww::union_disc_area(2, ix, iy, ir) / kPi, 1.0, 1e-12);
  const double ex[2] = {0.5, 0.5}, ey[2] = {0.5, 0.5}, er[2] = {1.0, 1.0};
  EXPECT_NEAR(lww::union_disc_area(2, ex, ey, er) / kPi, 1.0, 1e-12);
  // Unequal radii, crossing: area = pi (r1^2 + r2^2) - lens, the lens from its two segments.
  const double ux[2] = {0.0, 1.2}, uy[2] = {0.0, 0.0}, ur[2] = {1.0, 0.6};
  const double d = 1.2, a1 = std::acos((d * d + 1.0 - 0.36) / (2.0 * d)),
               a2 = std::acos((d * d + 0.36 - 1.0) / (2.0 * d * 0.6));
  const double l = (a1 - 0.5 * std::sin(2.0 * a1)) + 0.36 * (a2 - 0.5 * std::sin(2.0 * a2));
  EXPECT_NEAR(lww::union_disc_area(2, ux, uy, ur) / (kPi * 1.36 - l), 1.0, 1e-12);
}

// A sphere; two equal spheres touching and overlapping, seen along their axis and across it; the
// crosswise sphericity (d_pv / d_prj)^2. Closed forms: touching, psi = 2^(-1/3), d_prj 2r along
// and 2 sqrt(2) r across; overlapping at c, the volume 2 V_s - lens volume, the surface
// 2 (4 pi r^2 - 2 pi r (r - c/2)), across: Eq. 2.22. 1e-12 relative (round-off).
TEST(ShapeDescriptors, SphereAndTwoSpheresMatchClosedForms)
{
  const double r = 250e-6, along[3] = {1, 0, 0}, across[3] = {0, 0, 1}, oblique[3] = {1, 1, 1};
  const ShapeDescriptors one = shape_descriptors({{0, 0, 0, r}});
  EXPECT_NEAR(one.sphericity, 1.0, 1e-12);
  EXPECT_NEAR(one.volume_diameter / (2 * r), 1.0, 1e-12);
  EXPECT_NEAR(projected_diameter({{0, 0, 0, r}}, oblique) / (2 * r), 1.0, 1e-12);

  const std::vector<SubSphere> touch = {{0, 0, 0, r}, {2 * r, 0, 0, r}};
  const ShapeDescriptors t = shape_descriptors(touch);
  EXPECT_TRUE(t.exact);
  EXPECT_NEAR(t.sphericity / std::pow(2.0, -1.0 / 3.0), 1.0, 1e-12);
  EXPECT_NEAR(projected_diameter(touch, along) / (2 * r), 1.0, 1e-12);
  EXPECT_NEAR(projected_diameter(touch, across) / (2 * std::sqrt(2.0) * r), 1.0, 1e-12);

  for (double c : {56e-6, 141e-6, 300e-6}) {  // A's spacing (at r = 250 um), B's, a third
    const std::vector<SubSphere> s = {{-0.5 * c, 0, 0, r}, {0.5 * c, 0, 0, r}};
    const ShapeDescriptors d = shape_descriptors(s);
    const double lens_v = kPi * (4 * r + c) * (2 * r - c) * (2 * r - c) / 12.0;
    const double v = 2.0 * 4.0 / 3.0 * kPi * r * r * r - lens_v;
    const double a = 2.0 * (4.0 * kPi * r * r - 2.0 * kPi * r * (r - 0.5 * c));
    EXPECT_NEAR(d.volume / v, 1.0, 1e-12) << c;
    EXPECT_NEAR(d.surface_area / a, 1.0, 1e-12) << c;
    EXPECT_NEAR(d.sphericity / (std::cbrt(kPi) * std::pow(6 * v, 2.0 / 3.0) / a), 1.0, 1e-12);
    const double d_across = std::sqrt(4.0 / kPi * lww::two_disc_area(r, c));
    EXPECT_NEAR(projected_diameter(s, across) / d_across, 1.0, 1e-12) << c;
    EXPECT_NEAR(projected_diameter(s, along) / (2 * r), 1.0, 1e-12) << c;
    EXPECT_NEAR(crosswise_sphericity(d.volume_diameter, d_across),
                d.volume_diameter * d.volume_diameter / (d_across * d_across), 1e-15);
  }
  // Table 4.9's particle B (250 um sub-spheres 141 um apart): psi 0.9307 against 0.9303 printed.
  const ShapeDescriptors b = shape_descriptors({{0, 0, 0, 125e-6}, {141e-6, 0, 0, 125e-6}});
  EXPECT_NEAR(b.sphericity, 0.9303, 1e-3);
}

// The lattice surface (used when three sub-spheres overlap one another) against the exact caps of
// clumps where both apply: within its stated error, which is itself below 1e-3.
TEST(ShapeDescriptors, LatticeSurfaceIsWithinItsStatedError)
{
  const std::vector<std::vector<SubSphere>> clumps = {
      {{0, 0, 0, 1.0}, {1.2, 0, 0, 1.0}},
      {{0, 0, 0, 1.0}, {1.5, 0, 0, 0.8}, {2.9, 0.3, 0, 0.9}},  // a chain: no triple overlap
  };
  for (const auto& s : clumps) {
    const ShapeDescriptors exact = shape_descriptors(s);
    const ShapeDescriptors lat = shape_descriptors(s, 20000, true);
    ASSERT_TRUE(exact.exact);
    ASSERT_FALSE(lat.exact);
    EXPECT_GT(lat.surface_error, 0.0);
    EXPECT_LT(lat.surface_error, 1e-3);
    EXPECT_LE(std::fabs(lat.surface_area / exact.surface_area - 1.0), lat.surface_error);
  }
  // Three mutually overlapping spheres take the lattice, with a stated error.
  const ShapeDescriptors tri =
      shape_descriptors({{0, 0, 0, 1.0}, {1, 0, 0, 1.0}, {0.5, 0.8, 0, 1.0}});
  EXPECT_FALSE(tri.exact);
  EXPECT_LT(tri.surface_error, 1e-3);
  EXPECT_GT(tri.sphericity, 0.8);
  EXPECT_LT(tri.sphericity, 1.0);
}

// One two-sphere body at rest in a uniform stream u along z, its axis tilted 30 degrees from the
// horizontal: the kernel gives each sub-sphere half of V_p k(eps, |u|, d_prj) with d_prj the
// clump's projected diameter normal to z at that tilt (Eq. 2.22 at zeta = c cos 30), and a lone
// sphere its own law (psi = 1). Same arithmetic as the law: 1e-12 relative.
TEST(BodyDrag, ClumpInAUniformStreamGetsTheLaw)
{
  device::HostScope host;  // the body kernels on host arrays (bodies run on the host only)
  const double r = 125e-6, c = 141e-6, tilt = 30.0 * kPi / 180.0;
  ParticleSoA p;
  BodySoA b;
  Id next = 0;
  const double pos[3] = {0, 0, 0}, q[4] = {std::cos(-0.5 * tilt), 0, std::sin(-0.5 * tilt), 0};
  const double inertia[3] = {1e-12, 2e-12, 2e-12};
  b.add(p, next, 0, pos, q, 1e-7, inertia, {{-0.5 * c, 0, 0, r}, {0.5 * c, 0, 0, r}});
  p.add(next++, 1, 1e-3, 0, 0, 150e-6, 2500.0);
  const int n = 3;
  std::vector<double> ux(n, 0.0), uy(n, 0.0), uz(n, 0.03), eps(n, 0.97), zero(n, 0.0), beta(n, 0.0);
  ParticleFluidView pf;
  pf.ux = ux.data(), pf.uy = uy.data(), pf.uz = uz.data(), pf.eps = eps.data();
  pf.dmean = zero.data(), pf.fx = zero.data(), pf.fy = zero.data(), pf.fz = zero.data();
  pf.beta = beta.data();
  const ShapeDescriptors sd = shape_descriptors({{-0.5 * c, 0, 0, r}, {0.5 * c, 0, 0, r}});
  lww::Shape shapes[2];
  shapes[0].d_pv = sd.volume_diameter, shapes[0].psi = sd.sphericity;
  shapes[0].K2 = lww::k2(sd.sphericity), shapes[0].exponent = -2.24;
  shapes[1].exponent = -2.9;
  const double volume[2] = {sd.volume, 0.0};
  const int body_species[1] = {0};
  const double weight[2] = {0.5, 0.5};
  BodyDragView bd{shapes, volume, body_species, weight};
  DragParams d;
  kernels::body_drag_coefficients(p.view(), b.view(), bd, pf, d);
  const double d_prj = std::sqrt(4.0 / kPi * lww::two_disc_area(r, c * std::cos(tilt)));
  const double want = 0.5 * sd.volume * lww::k(0.97, 1000.0, 1e-3, 0.03, d_prj, shapes[0]);
  EXPECT_NEAR(beta[0] / want, 1.0, 1e-12);
  EXPECT_NEAR(beta[1] / want, 1.0, 1e-12);
  lww::Shape sphere = shapes[1];
  sphere.d_pv = 300e-6;
  const double v = 4.0 / 3.0 * kPi * std::pow(150e-6, 3);
  EXPECT_NEAR(beta[2] / (v * lww::k(0.97, 1000.0, 1e-3, 0.03, 300e-6, sphere)), 1.0, 1e-12);
}

}  // namespace

namespace {

// 40 three-sphere bodies at random orientations and velocities in a random sampled fluid: the
// kernel's coefficients are bitwise the same on 1 and 2 threads (one writer per body, sums in
// member order), and each body's members share its coefficient in the ratio of their weights.
TEST(BodyDrag, SameBitsForAnyThreadCountAndSharedByWeight)
{
  device::HostScope host;  // the body kernels on host arrays (bodies run on the host only)
  ParticleSoA p;
  BodySoA b;
  Id next = 0;
  unsigned s = 12345u;
  auto uni = [&] {
    s = s * 1664525u + 1013904223u;
    return (s >> 8) * (1.0 / 16777216.0);
  };
  const std::vector<std::array<double, 4>> offsets = {
      {-1e-4, 0, 0, 1e-4}, {1e-4, 0, 0, 8e-5}, {0, 1.2e-4, 0, 6e-5}};
  for (int k = 0; k < 40; ++k) {
    double q[4] = {uni() - 0.5, uni() - 0.5, uni() - 0.5, uni() - 0.5};
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= n;
    const double pos[3] = {uni(), uni(), uni()}, inertia[3] = {1e-12, 2e-12, 3e-12};
    b.add(p, next, 0, pos, q, 1e-7, inertia, offsets);
    b.vx.back() = 0.01 * (uni() - 0.5), b.vz.back() = -0.03 * uni();
  }
  const std::size_t n = p.size();
  std::vector<double> ux(n), uy(n), uz(n), eps(n), zero(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    ux[i] = 0.01 * (uni() - 0.5), uy[i] = 0.01 * (uni() - 0.5), uz[i] = 0.01 * uni(),
    eps[i] = 0.5 + 0.5 * uni();
  lww::Shape shape;
  shape.d_pv = 3e-4, shape.psi = 0.9, shape.K2 = lww::k2(0.9), shape.exponent = -2.3;
  const double volume[1] = {1.4e-11};
  std::vector<int> body_species(40, 0);
  const double r3 = 1e-12 + 5.12e-13 + 2.16e-13;
  std::vector<double> weight;
  for (int k = 0; k < 40; ++k)
    for (const auto& o : offsets) weight.push_back(o[3] * o[3] * o[3] / r3);
  BodyDragView bd{&shape, volume, body_species.data(), weight.data()};
  std::vector<double> beta[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    beta[t].assign(n, 0.0);
    ParticleFluidView pf;
    pf.ux = ux.data(), pf.uy = uy.data(), pf.uz = uz.data(), pf.eps = eps.data();
    pf.dmean = zero.data(), pf.fx = zero.data(), pf.fy = zero.data(), pf.fz = zero.data();
    pf.beta = beta[t].data();
    kernels::body_drag_coefficients(p.view(), b.view(), bd, pf, DragParams{});
  }
  omp_set_num_threads(1);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(beta[0][i], beta[1][i]) << i;
  for (int k = 0; k < 40; ++k) {
    const double* bk = &beta[0][3 * k];  // members in insertion order, ids 3k .. 3k + 2
    EXPECT_GT(bk[0], 0.0);
    EXPECT_NEAR(bk[1] / bk[0], weight[1] / weight[0], 1e-14);
    EXPECT_NEAR(bk[2] / bk[0], weight[2] / weight[0], 1e-14);
  }
}

}  // namespace

namespace {

// The coupling with clumps (Coupling + BodyCoupling, drag.model = "lu_wei_wei"): 30 two-sphere
// clumps (B's shape, moving) and 20 lone spheres in a uniform flow. The fluid's cells hold the
// union's volume of every clump once (Eq. 2.74: w_se V_p per sub-sphere; the sum of the
// sub-spheres' spheres would be 14 % more) and lose through their coefficients exactly what the
// particles gain (sum_c beta_c V_c (<V> - u) = -sum_p beta_p (u - v_p)). 1e-12 relative:
// summation orders.
TEST(BodyDrag, CouplingDepositsTheUnionAndExchangesMomentumExactly)
{
  DemSystem dem;
  for (int a = 0; a < 3; ++a) {
    dem.box.lo[a] = 0.0;
    dem.box.len[a] = a < 2 ? 3e-3 : 6e-3;
    dem.box.hi[a] = dem.box.len[a];
    dem.box.periodic[a] = a < 2;
  }
  Case c;
  SpeciesSpec b;
  b.name = "b";
  b.density = 2500.0;
  b.spheres = {{-70.5e-6, 0, 0, 125e-6}, {70.5e-6, 0, 0, 125e-6}};
  SpeciesSpec s;
  s.name = "s";
  s.diameter = 200e-6;
  s.density = 2500.0;
  c.species = {b, s};
  const ShapeDescriptors sd =
      shape_descriptors({{-70.5e-6, 0, 0, 125e-6}, {70.5e-6, 0, 0, 125e-6}});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(2e-4, 2.8e-3), uz(2e-4, 5.8e-3), uq(-1.0, 1.0);
  Id next = 0;
  for (int k = 0; k < 30; ++k) {
    double q[4] = {uq(rng), uq(rng), uq(rng), uq(rng)};
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& e : q) e /= n;
    const double pos[3] = {ux(rng), ux(rng), uz(rng)}, inertia[3] = {1e-13, 3e-13, 3e-13};
    const Index first = dem.particles.size();
    dem.bodies.add(dem.particles, next, 0, pos, q, 2500.0 * sd.volume, inertia,
                   {{-70.5e-6, 0, 0, 125e-6}, {70.5e-6, 0, 0, 125e-6}});
    dem.bodies.vz.back() = -0.02 * (k % 3);
    for (int m = 0; m < 2; ++m) {  // x = X + R b (R's first column: the body x axis)
      const double sgn = m ? 70.5e-6 : -70.5e-6;
      dem.particles.x[first + m] = pos[0] + sgn * (1 - 2 * (q[2] * q[2] + q[3] * q[3]));
      dem.particles.y[first + m] = pos[1] + sgn * 2 * (q[1] * q[2] + q[0] * q[3]);
      dem.particles.z[first + m] = pos[2] + sgn * 2 * (q[1] * q[3] - q[0] * q[2]);
      dem.particles.vz[first + m] = -0.02 * (k % 3);
    }
  }
  for (int k = 0; k < 20; ++k)
    dem.particles.add(next++, 1, ux(rng), ux(rng), uz(rng), 1e-4, 2500.0);
  FluidGrid g;
  g.nx = g.ny = 4;
  g.nz = 8;
  for (double& h : g.h) h = 7.5e-4;
  g.bottom = ZBoundary::Wall;
  g.top = ZBoundary::Outlet;
  FluidProps pr;
  pr.rho = 1000.0;
  pr.mu = 1e-3;
  FluidSolver fluid(g, pr, CgOptions{});
  std::fill(fluid.w.begin(), fluid.w.end(), -0.01);
  std::fill(fluid.u.begin(), fluid.u.end(), 0.004);
  DragParams dp;
  dp.law = DragLaw::LuWeiWei;
  Coupling cp(dem, fluid, dp);
  cp.bodies = std::make_unique<BodyCoupling>(c, dem.particles, dem.bodies, 1000.0, 1e-3, 9.81);
  cp.deposit();
  double solid = 0.0;
  for (double v : cp.solid) solid += v;
  const double want = 30 * sd.volume + 20 * 4.0 / 3.0 * kPi * 1e-12;
  EXPECT_NEAR(solid / want, 1.0, 1e-12);
  double fluid_side[3] = {0, 0, 0}, part[3] = {0, 0, 0};
  const double vc = g.volume();
  for (Index k = 0; k < g.ncell(); ++k) {
    fluid_side[0] += fluid.beta[k] * vc * (fluid.upx[k] - 0.004);
    fluid_side[2] += fluid.beta[k] * vc * (fluid.upz[k] - (-0.01));
  }
  const auto& p = dem.particles;
  for (Index i = 0; i < p.size(); ++i) {
    const Id id = p.id[i];
    EXPECT_GT(cp.beta[id], 0.0);
    part[0] += cp.beta[id] * (cp.ux[id] - p.vx[i]);
    part[2] += cp.beta[id] * (cp.uz[id] - p.vz[i]);
  }
  EXPECT_NEAR(-fluid_side[0] / part[0], 1.0, 1e-12);
  EXPECT_NEAR(-fluid_side[2] / part[2], 1.0, 1e-12);
}

}  // namespace
