// kernels/rigid_body.cpp -- multisphere rigid bodies (sec. 2.4.3): Verlet for the centre of mass,
// the NO_SQUISH splitting of the free rotor for the orientation (Eq. 2.33 with its gyroscopic
// term in the body frame), the sub-spheres placed from their body and their forces summed per
// body (Eqs. 2.62-2.64). See cakeflow/kernels.hpp for the scheme and its references.
//
// One writer per body: body b writes its own state and its own sub-spheres' x, v, w; every sum
// runs over the body's members in their fixed order. No atomics; the same bits for any thread
// count and any particle order.
#include <cmath>

#include "cakeflow/kernels.hpp"
#include "geometry.hpp"

namespace cakeflow::kernels {

CAKEFLOW_KERNEL_BEGIN
namespace {

struct Quat {
  double w, x, y, z;
};

// Rotation matrix of a unit quaternion (body -> space).
struct Rot {
  double m[3][3];
  explicit Rot(const Quat& q)
  {
    const double xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    const double xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    const double wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    m[0][0] = 1.0 - 2.0 * (yy + zz), m[0][1] = 2.0 * (xy - wz), m[0][2] = 2.0 * (xz + wy);
    m[1][0] = 2.0 * (xy + wz), m[1][1] = 1.0 - 2.0 * (xx + zz), m[1][2] = 2.0 * (yz - wx);
    m[2][0] = 2.0 * (xz - wy), m[2][1] = 2.0 * (yz + wx), m[2][2] = 1.0 - 2.0 * (xx + yy);
  }
  void apply(const double* v, double* out) const  // R v
  {
    for (int a = 0; a < 3; ++a) out[a] = m[a][0] * v[0] + m[a][1] * v[1] + m[a][2] * v[2];
  }
  void apply_t(const double* v, double* out) const  // R^T v
  {
    for (int a = 0; a < 3; ++a) out[a] = m[0][a] * v[0] + m[1][a] * v[1] + m[2][a] * v[2];
  }
};

// The point (x, y, z), wrapped into the box along its periodic axes, stored at index i.
inline void store_wrapped(const Box& bx, double x, double y, double z, double* px, double* py,
                          double* pz, Index i)
{
  if (bx.periodic[0]) x = wrap_position(x, bx.lo[0], bx.len[0]);
  if (bx.periodic[1]) y = wrap_position(y, bx.lo[1], bx.len[1]);
  if (bx.periodic[2]) z = wrap_position(z, bx.lo[2], bx.len[2]);
  px[i] = x;
  py[i] = y;
  pz[i] = z;
}

inline Quat load_q(const BodyView& b, Index i) { return {b.q0[i], b.q1[i], b.q2[i], b.q3[i]}; }

// One sub-flow of the splitting: the rotation about body axis k for time h at the rate
// L_b,k / I_k, with L (space frame) fixed: q <- q (cos phi/2, sin phi/2 e_k).
inline Quat rotate_about(const Quat& q, const double* l, const double* inv_i, int k, double h)
{
  double lb[3];
  Rot(q).apply_t(l, lb);
  const double phi = h * lb[k] * inv_i[k];
  const double c = std::cos(0.5 * phi), s = std::sin(0.5 * phi);
  // q (c, s e_k): scalar c q.w - s q_k; vector c q_vec + s q.w e_k + s q_vec x e_k.
  const double v[3] = {q.x, q.y, q.z};
  double e[3] = {0.0, 0.0, 0.0};
  e[k] = 1.0;
  const double cr[3] = {v[1] * e[2] - v[2] * e[1], v[2] * e[0] - v[0] * e[2],
                        v[0] * e[1] - v[1] * e[0]};
  return {c * q.w - s * v[k], c * v[0] + s * q.w * e[0] + s * cr[0],
          c * v[1] + s * q.w * e[1] + s * cr[1], c * v[2] + s * q.w * e[2] + s * cr[2]};
}

// The space-frame angular velocity R I^-1 R^T L.
inline void angular_velocity(const Rot& r, const double* l, const double* inv_i, double* w)
{
  double lb[3];
  r.apply_t(l, lb);
  for (int a = 0; a < 3; ++a) lb[a] *= inv_i[a];
  r.apply(lb, w);
}

inline void kick_body(const BodyView& b, Index i, double dt_k, double gx, double gy, double gz)
{
  const double im = b.inv_mass[i];
  b.vx[i] += dt_k * (b.fx[i] * im + gx);
  b.vy[i] += dt_k * (b.fy[i] * im + gy);
  b.vz[i] += dt_k * (b.fz[i] * im + gz);
  b.lx[i] += dt_k * b.tx[i];
  b.ly[i] += dt_k * b.ty[i];
  b.lz[i] += dt_k * b.tz[i];
}

inline void store_w(const BodyView& b, Index i, const Rot& r)
{
  const double l[3] = {b.lx[i], b.ly[i], b.lz[i]};
  const double inv_i[3] = {1.0 / b.i1[i], 1.0 / b.i2[i], 1.0 / b.i3[i]};
  double w[3];
  angular_velocity(r, l, inv_i, w);
  b.wx[i] = w[0];
  b.wy[i] = w[1];
  b.wz[i] = w[2];
}

}  // namespace
CAKEFLOW_KERNEL_END

void body_open(const BodyView& b, const Box& box, double dt_k, double dt, double gx, double gy,
               double gz)
{
  const Index n = b.n;
  const Box bx = box;
  parallel_for(n, [=](Index i) {
    kick_body(b, i, dt_k, gx, gy, gz);
    const double l[3] = {b.lx[i], b.ly[i], b.lz[i]};
    const double inv_i[3] = {1.0 / b.i1[i], 1.0 / b.i2[i], 1.0 / b.i3[i]};
    Quat q = load_q(b, i);
    q = rotate_about(q, l, inv_i, 0, 0.5 * dt);
    q = rotate_about(q, l, inv_i, 1, 0.5 * dt);
    q = rotate_about(q, l, inv_i, 2, dt);
    q = rotate_about(q, l, inv_i, 1, 0.5 * dt);
    q = rotate_about(q, l, inv_i, 0, 0.5 * dt);
    const double norm = 1.0 / std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    b.q0[i] = q.w * norm;
    b.q1[i] = q.x * norm;
    b.q2[i] = q.y * norm;
    b.q3[i] = q.z * norm;
    store_wrapped(bx, b.x[i] + dt * b.vx[i], b.y[i] + dt * b.vy[i], b.z[i] + dt * b.vz[i], b.x, b.y,
                  b.z, i);
    store_w(b, i, Rot(load_q(b, i)));
  });
}

void body_close(const BodyView& b, double dt_k, double gx, double gy, double gz)
{
  const Index n = b.n;
  parallel_for(n, [=](Index i) {
    kick_body(b, i, dt_k, gx, gy, gz);
    store_w(b, i, Rot(load_q(b, i)));
  });
}

void body_place(const BodyView& b, const ParticleView& p, const Box& box)
{
  const Index n = b.n;
  const Box bx = box;
  parallel_for(n, [=](Index i) {
    const Rot r(load_q(b, i));
    const double wx = b.wx[i], wy = b.wy[i], wz = b.wz[i];
    for (Index m = b.member_offset[i]; m < b.member_offset[i + 1]; ++m) {
      const Index k = b.member[m];
      const double o[3] = {b.bx[m], b.by[m], b.bz[m]};
      double d[3];
      r.apply(o, d);
      store_wrapped(bx, b.x[i] + d[0], b.y[i] + d[1], b.z[i] + d[2], p.x, p.y, p.z, k);
      p.vx[k] = b.vx[i] + (wy * d[2] - wz * d[1]);
      p.vy[k] = b.vy[i] + (wz * d[0] - wx * d[2]);
      p.vz[k] = b.vz[i] + (wx * d[1] - wy * d[0]);
      p.wx[k] = wx;
      p.wy[k] = wy;
      p.wz[k] = wz;
    }
  });
}

void body_gather(const BodyView& b, const ParticleView& p)
{
  const Index n = b.n;
  parallel_for(n, [=](Index i) {
    const Rot r(load_q(b, i));
    double f[3] = {0.0, 0.0, 0.0}, t[3] = {0.0, 0.0, 0.0};
    for (Index m = b.member_offset[i]; m < b.member_offset[i + 1]; ++m) {
      const Index k = b.member[m];
      const double o[3] = {b.bx[m], b.by[m], b.bz[m]};
      double d[3];
      r.apply(o, d);
      const double fk[3] = {p.fx[k], p.fy[k], p.fz[k]};
      f[0] += fk[0], f[1] += fk[1], f[2] += fk[2];
      t[0] += (d[1] * fk[2] - d[2] * fk[1]) + p.tx[k];
      t[1] += (d[2] * fk[0] - d[0] * fk[2]) + p.ty[k];
      t[2] += (d[0] * fk[1] - d[1] * fk[0]) + p.tz[k];
    }
    b.fx[i] = f[0], b.fy[i] = f[1], b.fz[i] = f[2];
    b.tx[i] = t[0], b.ty[i] = t[1], b.tz[i] = t[2];
  });
}

void body_energy(const BodyView& b, double* trans, double* rot)
{
  const Index n = b.n;
  parallel_for(n, [=](Index i) {
    const double m = 1.0 / b.inv_mass[i];
    trans[i] = 0.5 * m * (b.vx[i] * b.vx[i] + b.vy[i] * b.vy[i] + b.vz[i] * b.vz[i]);
    rot[i] = 0.5 * (b.lx[i] * b.wx[i] + b.ly[i] * b.wy[i] + b.lz[i] * b.wz[i]);
  });
}

}  // namespace cakeflow::kernels
