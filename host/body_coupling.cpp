// host/body_coupling.cpp -- see host/body_coupling.hpp.
#include "body_coupling.hpp"

#include <algorithm>
#include <cmath>

#include "cakeflow/laws/sphere.hpp"
#include "clump_properties.hpp"

namespace cakeflow {

BodyCoupling::BodyCoupling(const Case& c, const ParticleSoA& p, const BodySoA& b, double rho,
                           double mu, double g)
{
  for (const auto& sp : c.species) {
    lww::Shape s;
    if (sp.clump()) {
      std::vector<SubSphere> sub;
      for (const auto& e : sp.spheres) sub.push_back({e[0], e[1], e[2], e[3]});
      const ShapeDescriptors d = shape_descriptors(sub);
      s.d_pv = d.volume_diameter;
      s.psi = d.sphericity;
      volume.push_back(d.volume);
    } else {
      s.d_pv = sp.diameter;
      volume.push_back(sphere_volume(0.5 * sp.diameter));
    }
    s.K2 = lww::k2(s.psi);
    s.exponent = lww::suspension_exponent(s.d_pv, s.psi, sp.density, rho, mu, g);
    shape.push_back(s);
  }
  body_species = b.species;
  weight.assign(b.member.size(), 0.0);
  Id max_id = -1;
  for (Id id : p.id) max_id = std::max(max_id, id);
  id_volume.assign(static_cast<std::size_t>(max_id + 1), 0.0);
  id_mass.assign(static_cast<std::size_t>(max_id + 1), 0.0);
  for (Index i = 0; i < p.size(); ++i) {  // lone spheres: their own
    id_volume[p.id[i]] = sphere_volume(p.radius[i]);
    id_mass[p.id[i]] = p.mass[i];
  }
  for (Index k = 0; k < b.size(); ++k) {  // w_se = r^3 / sum r^3 (Eq. 2.74)
    double sum = 0.0;
    for (Index m = b.member_offset[k]; m < b.member_offset[k + 1]; ++m)
      sum += std::pow(p.radius[b.member[m]], 3);
    for (Index m = b.member_offset[k]; m < b.member_offset[k + 1]; ++m) {
      const Index i = b.member[m];
      weight[m] = std::pow(p.radius[i], 3) / sum;
      id_volume[p.id[i]] = weight[m] * volume[b.species[k]];
      id_mass[p.id[i]] = weight[m] / b.inv_mass[k];
    }
  }
}

void BodyCoupling::coefficients(ParticleSoA& p, BodySoA& b, const ParticleFluidView& pf,
                                const DragParams& d)
{
  BodyDragView v;
  v.shape = shape.data();
  v.volume = volume.data();
  v.body_species = body_species.data();
  v.weight = weight.data();
  kernels::body_drag_coefficients(p.view(), b.view(), v, pf, d);
}

std::vector<ShapeDescriptors> species_shapes(const Case& c)
{
  std::vector<ShapeDescriptors> out;
  for (const auto& sp : c.species) {
    std::vector<SubSphere> sub;
    for (const auto& e : sp.spheres) sub.push_back({e[0], e[1], e[2], e[3]});
    if (sub.empty()) sub.push_back({0.0, 0.0, 0.0, 0.5 * sp.diameter});
    out.push_back(shape_descriptors(sub));
  }
  return out;
}

io::ResultWriter::Bodies body_records(const std::vector<ShapeDescriptors>& shapes,
                                      const ParticleSoA& p, const BodySoA& b)
{
  io::ResultWriter::Bodies r;
  for (Index k = 0; k < b.size(); ++k) {
    const double q0 = b.q0[k], q1 = b.q1[k], q2 = b.q2[k], q3 = b.q3[k];
    const double R[3][3] = {
        {1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)},
        {2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)},
        {2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)}};
    std::vector<SubSphere> s;
    for (Index m = b.member_offset[k]; m < b.member_offset[k + 1]; ++m) {
      const double o[3] = {b.bx[m], b.by[m], b.bz[m]};
      s.push_back({R[0][0] * o[0] + R[0][1] * o[1] + R[0][2] * o[2],
                   R[1][0] * o[0] + R[1][1] * o[1] + R[1][2] * o[2],
                   R[2][0] * o[0] + R[2][1] * o[1] + R[2][2] * o[2], p.radius[b.member[m]]});
    }
    double dir[3] = {b.vx[k], b.vy[k], b.vz[k]};
    if (dir[0] == 0.0 && dir[1] == 0.0 && dir[2] == 0.0) dir[2] = 1.0;
    const ShapeDescriptors& sd = shapes[b.species[k]];
    const double d_prj = projected_diameter(s, dir);
    r.position.insert(r.position.end(), {b.x[k], b.y[k], b.z[k]});
    r.velocity.insert(r.velocity.end(), {b.vx[k], b.vy[k], b.vz[k]});
    r.main_axis.insert(r.main_axis.end(), {R[0][0], R[1][0], R[2][0]});
    r.quaternion.insert(r.quaternion.end(), {q0, q1, q2, q3});
    r.species.push_back(b.species[k]);
    r.volume_diameter.push_back(sd.volume_diameter);
    r.sphericity.push_back(sd.sphericity);
    r.projected_diameter.push_back(d_prj);
    r.crosswise_sphericity.push_back(crosswise_sphericity(sd.volume_diameter, d_prj));
  }
  return r;
}

}  // namespace cakeflow
