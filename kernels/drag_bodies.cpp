// kernels/drag_bodies.cpp -- the Lu-Wei-Wei drag of multisphere bodies and lone spheres
// (cakeflow/body_coupling.hpp; sec. 2.3.4.2, Eqs. 2.17-2.31). One writer per particle in the
// sphere loop, one per body (its own sub-spheres) in the body loop; sums in the members' fixed
// order: the same bits for any thread count.
#include <cmath>

#include "cakeflow/body_coupling.hpp"
#include "cakeflow/laws/sphere.hpp"

namespace cakeflow::kernels {

void body_drag_coefficients(const ParticleView& p, const BodyView& b, const BodyDragView& bd,
                            const ParticleFluidView& pf, const DragParams& d)
{
  const double rho = d.rho, mu = d.mu, eps_min = d.eps_min, A = d.ergun_a, B = d.ergun_b;
  parallel_for(p.n, [=](Index i) {
    if (p.body[i] >= 0) return;
    const Id id = p.id[i];
    const double sx = pf.ux[id] - p.vx[i], sy = pf.uy[id] - p.vy[i], sz = pf.uz[id] - p.vz[i];
    const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
    const double e = pf.eps[id] < eps_min ? eps_min : (pf.eps[id] > 1.0 ? 1.0 : pf.eps[id]);
    lww::Shape s = bd.shape[p.species[i]];
    s.d_pv = 2.0 * p.radius[i];
    s.psi = 1.0;
    s.K2 = 1.0;
    pf.beta[id] = sphere_volume(p.radius[i]) * lww::k(e, rho, mu, slip, s.d_pv, s, A, B);
  });
  parallel_for(b.n, [=](Index i) {
    const Index m0 = b.member_offset[i], m1 = b.member_offset[i + 1];
    double ux = 0.0, uy = 0.0, uz = 0.0, eb = 0.0;
    for (Index m = m0; m < m1; ++m) {
      const Id id = p.id[b.member[m]];
      const double w = bd.weight[m];
      ux += w * pf.ux[id], uy += w * pf.uy[id], uz += w * pf.uz[id], eb += w * pf.eps[id];
    }
    const double sx = ux - b.vx[i], sy = uy - b.vy[i], sz = uz - b.vz[i];
    const double slip = std::sqrt(sx * sx + sy * sy + sz * sz);
    double nx = 0.0, ny = 0.0, nz = 1.0;
    if (slip > 0.0) nx = sx / slip, ny = sy / slip, nz = sz / slip;
    // The members' offsets in space, R b (R of the unit quaternion q0 + q), for the projection.
    const double q0 = b.q0[i], q1 = b.q1[i], q2 = b.q2[i], q3 = b.q3[i];
    const double r00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3), r01 = 2.0 * (q1 * q2 - q0 * q3),
                 r02 = 2.0 * (q1 * q3 + q0 * q2), r10 = 2.0 * (q1 * q2 + q0 * q3),
                 r11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3), r12 = 2.0 * (q2 * q3 - q0 * q1),
                 r20 = 2.0 * (q1 * q3 - q0 * q2), r21 = 2.0 * (q2 * q3 + q0 * q1),
                 r22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2);
    double x[lww::kMaxDiscs], y[lww::kMaxDiscs], z[lww::kMaxDiscs], r[lww::kMaxDiscs];
    const int nm =
        static_cast<int>(m1 - m0) < lww::kMaxDiscs ? static_cast<int>(m1 - m0) : lww::kMaxDiscs;
    for (int k = 0; k < nm; ++k) {
      const Index m = m0 + k;
      x[k] = r00 * b.bx[m] + r01 * b.by[m] + r02 * b.bz[m];
      y[k] = r10 * b.bx[m] + r11 * b.by[m] + r12 * b.bz[m];
      z[k] = r20 * b.bx[m] + r21 * b.by[m] + r22 * b.bz[m];
      r[k] = p.radius[b.member[m]];
    }
    const double area = lww::projected_area(nm, x, y, z, r, nx, ny, nz);
    const double d_prj = std::sqrt(4.0 * area / pi);
    const int sp = bd.body_species[i];
    const double e = eb < eps_min ? eps_min : (eb > 1.0 ? 1.0 : eb);
    const double beta = bd.volume[sp] * lww::k(e, rho, mu, slip, d_prj, bd.shape[sp], A, B);
    for (Index m = m0; m < m1; ++m) pf.beta[p.id[b.member[m]]] = bd.weight[m] * beta;
  });
}

}  // namespace cakeflow::kernels
