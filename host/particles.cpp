// host/particles.cpp -- ParticleSoA storage management (host only: allocation lives here).
#include "particles.hpp"

#include "cakeflow/kernels.hpp"

#include <cmath>
#include <utility>

namespace cakeflow {

void ParticleSoA::reserve(Index n)
{
  const auto un = static_cast<std::size_t>(n);
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius,
                  &mass, &inv_mass, &inv_inertia})
    v->reserve(un);
  id.reserve(un);
  species.reserve(un);
  body.reserve(un);
}

void ParticleSoA::clear()
{
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius,
                  &mass, &inv_mass, &inv_inertia})
    v->clear();
  id.clear();
  species.clear();
  body.clear();
  for (int b = 0; b < 2; ++b) {
    hist_n[b].clear();
    hist_id[b].clear();
    hist_sx[b].clear();
    hist_sy[b].clear();
    hist_sz[b].clear();
  }
  hist_overflow.clear();
}

void ParticleSoA::add(Id pid, int sp, double px, double py, double pz, double r, double density)
{
  id.push_back(pid);
  species.push_back(sp);
  body.push_back(-1);
  x.push_back(px);
  y.push_back(py);
  z.push_back(pz);
  for (auto* v : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz}) v->push_back(0.0);
  const double m = density * (4.0 / 3.0) * M_PI * r * r * r;
  radius.push_back(r);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.4 * m * r * r));
  for (int b = 0; b < 2; ++b) {
    hist_n[b].push_back(0);
    hist_id[b].insert(hist_id[b].end(), hist_cap_, Id(-1));
    hist_sx[b].insert(hist_sx[b].end(), hist_cap_, 0.0);
    hist_sy[b].insert(hist_sy[b].end(), hist_cap_, 0.0);
    hist_sz[b].insert(hist_sz[b].end(), hist_cap_, 0.0);
  }
  hist_overflow.push_back(0);
}

void ParticleSoA::device_enter()
{
  if (!device::present() || !mapped_.empty()) return;
  for_each_array([this](auto* p, Index n) {
    device::enter(p, n);
    if (n > 0)
      mapped_.push_back({reinterpret_cast<unsigned char*>(p), n * static_cast<Index>(sizeof(*p))});
  });
  if (mapped_.empty()) return;
  device::alloc(scratch_d_.data(), static_cast<Index>(scratch_d_.size()));
  device::alloc(scratch_id_.data(), static_cast<Index>(scratch_id_.size()));
  device::alloc(scratch_i_.data(), static_cast<Index>(scratch_i_.size()));
}

void ParticleSoA::device_exit()
{
  if (mapped_.empty()) return;
  for (const Mapped& m : mapped_) device::exit(m.at, m.bytes);
  mapped_.clear();
  device::exit(scratch_d_.data(), static_cast<Index>(scratch_d_.size()));
  device::exit(scratch_id_.data(), static_cast<Index>(scratch_id_.size()));
  device::exit(scratch_i_.data(), static_cast<Index>(scratch_i_.size()));
}

template <class T>
void ParticleSoA::fit_scratch(std::vector<T>& v, Index n)
{
  if (static_cast<Index>(v.size()) == n) return;
  const bool on = !mapped_.empty();
  if (on) device::exit(v.data(), static_cast<Index>(v.size()));
  v.resize(static_cast<std::size_t>(n));
  if (on) device::alloc(v.data(), n);
}

void ParticleSoA::permute_resident(const Index* order)
{
  using device::device_ptr;
  const Index n = size();
  const int cap = hist_cap_;
  fit_scratch(scratch_d_, n * cap);
  fit_scratch(scratch_id_, n * cap);
  fit_scratch(scratch_i_, n);
  double* sd = device_ptr(scratch_d_.data());
  Id* sid = device_ptr(scratch_id_.data());
  int* si = device_ptr(scratch_i_.data());
  for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius,
                  &mass, &inv_mass, &inv_inertia})
    kernels::permute_in_place(device_ptr(v->data()), order, n, 1, sd);
  kernels::permute_in_place(device_ptr(id.data()), order, n, 1, sid);
  for (auto* v : {&species, &body, &hist_overflow})
    kernels::permute_in_place(device_ptr(v->data()), order, n, 1, si);
  // Only the current history buffer carries state between steps.
  const int c = hist_cur;
  kernels::permute_in_place(device_ptr(hist_n[c].data()), order, n, 1, si);
  kernels::permute_in_place(device_ptr(hist_id[c].data()), order, n, cap, sid);
  for (auto* v : {&hist_sx[c], &hist_sy[c], &hist_sz[c]})
    kernels::permute_in_place(device_ptr(v->data()), order, n, cap, sd);
}

ParticleView ParticleSoA::view()
{
  using device::device_ptr;
  ParticleView v;
  v.n = size();
  v.id = device_ptr(id.data());
  v.species = device_ptr(species.data());
  v.body = device_ptr(body.data());
  v.x = device_ptr(x.data());
  v.y = device_ptr(y.data());
  v.z = device_ptr(z.data());
  v.vx = device_ptr(vx.data());
  v.vy = device_ptr(vy.data());
  v.vz = device_ptr(vz.data());
  v.wx = device_ptr(wx.data());
  v.wy = device_ptr(wy.data());
  v.wz = device_ptr(wz.data());
  v.fx = device_ptr(fx.data());
  v.fy = device_ptr(fy.data());
  v.fz = device_ptr(fz.data());
  v.tx = device_ptr(tx.data());
  v.ty = device_ptr(ty.data());
  v.tz = device_ptr(tz.data());
  v.radius = device_ptr(radius.data());
  v.mass = device_ptr(mass.data());
  v.inv_mass = device_ptr(inv_mass.data());
  v.inv_inertia = device_ptr(inv_inertia.data());
  return v;
}

SlotView ParticleSoA::slot_view()
{
  using device::device_ptr;
  const int c = hist_cur;
  SlotView h;
  h.cap = hist_cap_;
  h.n = device_ptr(hist_n[c].data());
  h.id = device_ptr(hist_id[c].data());
  h.sx = device_ptr(hist_sx[c].data());
  h.sy = device_ptr(hist_sy[c].data());
  h.sz = device_ptr(hist_sz[c].data());
  h.overflow = device_ptr(hist_overflow.data());
  return h;
}

void BodySoA::add(ParticleSoA& p, Id& next_id, int sp, const double pos[3], const double q[4],
                  double m, const double i[3], const std::vector<std::array<double, 4>>& offsets)
{
  const int b = static_cast<int>(size());
  x.push_back(pos[0]);
  y.push_back(pos[1]);
  z.push_back(pos[2]);
  q0.push_back(q[0]);
  q1.push_back(q[1]);
  q2.push_back(q[2]);
  q3.push_back(q[3]);
  for (auto* v : {&vx, &vy, &vz, &lx, &ly, &lz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz})
    v->push_back(0.0);
  inv_mass.push_back(1.0 / m);
  i1.push_back(i[0]);
  i2.push_back(i[1]);
  i3.push_back(i[2]);
  species.push_back(sp);
  for (const auto& o : offsets) {
    member.push_back(p.size());
    bx.push_back(o[0]);
    by.push_back(o[1]);
    bz.push_back(o[2]);
    // Placed at the centre of mass for now; body_place puts it where the orientation says.
    p.add(next_id++, sp, pos[0], pos[1], pos[2], o[3], 1.0);
    p.body.back() = b;
    p.mass.back() = m;
    p.inv_mass.back() = 0.0;
    p.inv_inertia.back() = 0.0;
  }
  member_offset.push_back(static_cast<Index>(member.size()));
}

void BodySoA::renumber(const std::vector<Index>& perm)
{
  if (member.empty()) return;
  std::vector<Index> now(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    now[static_cast<std::size_t>(perm[k])] = static_cast<Index>(k);
  for (Index& m : member) m = now[static_cast<std::size_t>(m)];
}

void BodySoA::clear()
{
  for (auto* v : {&x,  &y,  &z,  &vx, &vy, &vz, &q0, &q1,       &q2, &q3, &lx, &ly, &lz, &wx, &wy,
                  &wz, &fx, &fy, &fz, &tx, &ty, &tz, &inv_mass, &i1, &i2, &i3, &bx, &by, &bz})
    v->clear();
  species.clear();
  member.clear();
  member_offset.assign(1, 0);
}

BodyView BodySoA::view()
{
  BodyView v;
  v.n = size();
  v.x = x.data(), v.y = y.data(), v.z = z.data();
  v.vx = vx.data(), v.vy = vy.data(), v.vz = vz.data();
  v.q0 = q0.data(), v.q1 = q1.data(), v.q2 = q2.data(), v.q3 = q3.data();
  v.lx = lx.data(), v.ly = ly.data(), v.lz = lz.data();
  v.wx = wx.data(), v.wy = wy.data(), v.wz = wz.data();
  v.fx = fx.data(), v.fy = fy.data(), v.fz = fz.data();
  v.tx = tx.data(), v.ty = ty.data(), v.tz = tz.data();
  v.inv_mass = inv_mass.data();
  v.i1 = i1.data(), v.i2 = i2.data(), v.i3 = i3.data();
  v.member_offset = member_offset.data();
  v.member = member.data();
  v.bx = bx.data(), v.by = by.data(), v.bz = bz.data();
  return v;
}

}  // namespace cakeflow
