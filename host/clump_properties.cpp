// host/clump_properties.cpp -- mass properties of a union of sub-spheres (see the header).
#include "clump_properties.hpp"

#include "cakeflow/laws/lu_wei_wei.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cakeflow {

namespace {

// Volume, first moments S = int x dV and second moments J = int x x^T dV of a solid about the
// reference origin (unit density).
struct Moments {
  double v = 0.0;
  double s[3] = {0, 0, 0};
  double j[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  void add(const Moments& o, double sign)
  {
    v += sign * o.v;
    for (int a = 0; a < 3; ++a) {
      s[a] += sign * o.s[a];
      for (int b = 0; b < 3; ++b) j[a][b] += sign * o.j[a][b];
    }
  }
};

// A solid of revolution about the axis through c along unit e: volume, first and second moment
// along the axis (s1 = int s dV, s2 = int s^2 dV, s from c) and p = int rho^2 dV (rho: distance
// from the axis); its moments in 3D.
Moments revolution_moments(const double c[3], const double e[3], double v, double s1, double s2,
                           double p)
{
  Moments m;
  m.v = v;
  for (int a = 0; a < 3; ++a) {
    m.s[a] = v * c[a] + s1 * e[a];
    for (int b = 0; b < 3; ++b)
      m.j[a][b] = v * c[a] * c[b] + s1 * (c[a] * e[b] + e[a] * c[b]) + s2 * e[a] * e[b] +
                  0.5 * p * ((a == b ? 1.0 : 0.0) - e[a] * e[b]);
  }
  return m;
}

// The slab u0 <= u <= u1 of a sphere of radius r centred at u = 0 (cross-section pi (r^2 - u^2)):
// int dV, int u dV, int u^2 dV, int rho^2 dV, from the antiderivatives.
struct Slab {
  double v, m1, m2, p;
};
Slab sphere_slab(double r, double u0, double u1)
{
  const double r2 = r * r;
  auto fv = [&](double u) { return M_PI * (r2 * u - u * u * u / 3.0); };
  auto f1 = [&](double u) { return M_PI * (0.5 * r2 * u * u - 0.25 * u * u * u * u); };
  auto f2 = [&](double u) { return M_PI * (r2 * u * u * u / 3.0 - std::pow(u, 5) / 5.0); };
  auto fp = [&](double u) {
    return 0.5 * M_PI * (r2 * r2 * u - 2.0 * r2 * u * u * u / 3.0 + std::pow(u, 5) / 5.0);
  };
  return {fv(u1) - fv(u0), f1(u1) - f1(u0), f2(u1) - f2(u0), fp(u1) - fp(u0)};
}

Moments sphere_moments(const SubSphere& s)
{
  const double c[3] = {s.x, s.y, s.z}, e[3] = {0, 0, 1};
  const Slab b = sphere_slab(s.r, -s.r, s.r);
  return revolution_moments(c, e, b.v, b.m1, b.m2, b.p);
}

// The lens (intersection) of two spheres, in closed form: two spherical caps cut by the radical
// plane, or the smaller sphere when one holds the other.
Moments lens_moments(const SubSphere& a, const SubSphere& b)
{
  const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (d >= a.r + b.r) return {};
  if (d <= std::fabs(a.r - b.r)) return sphere_moments(a.r <= b.r ? a : b);
  const double c[3] = {a.x, a.y, a.z}, e[3] = {dx / d, dy / d, dz / d};
  const double h = (d * d + a.r * a.r - b.r * b.r) / (2.0 * d);  // radical plane, from a
  const Slab ca = sphere_slab(a.r, h, a.r);                      // a's cap beyond the plane
  const Slab cb = sphere_slab(b.r, -b.r, h - d);                 // b's cap, s = u + d
  const double v = ca.v + cb.v;
  const double s1 = ca.m1 + cb.m1 + d * cb.v;
  const double s2 = ca.m2 + cb.m2 + 2.0 * d * cb.m1 + d * d * cb.v;
  return revolution_moments(c, e, v, s1, s2, ca.p + cb.p);
}

bool overlap(const SubSphere& a, const SubSphere& b)
{
  const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  const double rr = a.r + b.r;
  return dx * dx + dy * dy + dz * dz < rr * rr;
}

// Whether three sub-spheres overlap one another pairwise (inclusion-exclusion over pairs would
// then miss their triple intersection).
bool has_triangle(const std::vector<SubSphere>& s)
{
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!overlap(s[i], s[j])) continue;
      for (std::size_t k = j + 1; k < n; ++k)
        if (overlap(s[i], s[k]) && overlap(s[j], s[k])) return true;
    }
  return false;
}

Moments exact_moments(const std::vector<SubSphere>& s)
{
  Moments m;
  for (const auto& a : s) m.add(sphere_moments(a), 1.0);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) m.add(lens_moments(s[i], s[j]), -1.0);
  return m;
}

// Rays along z through the centres of an n x n grid over the x-y extent: the union of the chords
// merged exactly per ray, the midpoint rule across the rays.
Moments ray_moments(const std::vector<SubSphere>& s, int n)
{
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& a : s) {
    lo[0] = std::min(lo[0], a.x - a.r), hi[0] = std::max(hi[0], a.x + a.r);
    lo[1] = std::min(lo[1], a.y - a.r), hi[1] = std::max(hi[1], a.y + a.r);
  }
  const double hx = (hi[0] - lo[0]) / n, hy = (hi[1] - lo[1]) / n, da = hx * hy;
  std::vector<std::pair<double, double>> iv(s.size());
  Moments m;
  for (int i = 0; i < n; ++i) {
    const double x = lo[0] + (i + 0.5) * hx;
    for (int j = 0; j < n; ++j) {
      const double y = lo[1] + (j + 0.5) * hy;
      std::size_t k = 0;
      for (const auto& a : s) {
        const double q = a.r * a.r - (x - a.x) * (x - a.x) - (y - a.y) * (y - a.y);
        if (q > 0.0) iv[k++] = {a.z - std::sqrt(q), a.z + std::sqrt(q)};
      }
      if (k == 0) continue;
      std::sort(iv.begin(), iv.begin() + static_cast<long>(k));
      double len = 0.0, z1 = 0.0, z2 = 0.0;
      double a0 = iv[0].first, b0 = iv[0].second;
      for (std::size_t q = 1; q <= k; ++q) {
        if (q < k && iv[q].first <= b0) {
          b0 = std::max(b0, iv[q].second);
          continue;
        }
        len += b0 - a0;
        z1 += 0.5 * (b0 * b0 - a0 * a0);
        z2 += (b0 * b0 * b0 - a0 * a0 * a0) / 3.0;
        if (q < k) a0 = iv[q].first, b0 = iv[q].second;
      }
      m.v += da * len;
      m.s[0] += da * x * len, m.s[1] += da * y * len, m.s[2] += da * z1;
      m.j[0][0] += da * x * x * len, m.j[1][1] += da * y * y * len, m.j[2][2] += da * z2;
      m.j[0][1] += da * x * y * len, m.j[0][2] += da * x * z1, m.j[1][2] += da * y * z1;
    }
  }
  m.j[1][0] = m.j[0][1], m.j[2][0] = m.j[0][2], m.j[2][1] = m.j[1][2];
  return m;
}

// Centre of mass (relative to the reference origin) and the second moments about it.
void central(const Moments& m, double com[3], double jc[3][3])
{
  for (int a = 0; a < 3; ++a) com[a] = m.s[a] / m.v;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) jc[a][b] = m.j[a][b] - m.v * com[a] * com[b];
}

}  // namespace

void symmetric_eigen(const double a_in[3][3], double values[3], double vectors[3][3])
{
  double a[3][3], v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = a_in[i][j];
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-32 * diag) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1.0 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A G (columns p, q)
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- G^T A (rows p, q)
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {  // V <- V G
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int x, int y) { return a[x][x] < a[y][y]; });
  for (int k = 0; k < 3; ++k) {
    values[k] = a[order[k]][order[k]];
    for (int c = 0; c < 3; ++c) vectors[k][c] = v[c][order[k]];
  }
  // Right-handed: e2 = e0 x e1.
  const double* e0 = vectors[0];
  const double* e1 = vectors[1];
  const double cr[3] = {e0[1] * e1[2] - e0[2] * e1[1], e0[2] * e1[0] - e0[0] * e1[2],
                        e0[0] * e1[1] - e0[1] * e1[0]};
  if (cr[0] * vectors[2][0] + cr[1] * vectors[2][1] + cr[2] * vectors[2][2] < 0.0)
    for (int c = 0; c < 3; ++c) vectors[2][c] = -vectors[2][c];
}

int disconnected_sphere(const std::vector<SubSphere>& s)
{
  if (s.empty()) return -1;
  std::vector<char> reached(s.size(), 0);
  std::vector<std::size_t> stack{0};
  reached[0] = 1;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::size_t j = 0; j < s.size(); ++j)
      if (!reached[j] && overlap(s[i], s[j])) {
        reached[j] = 1;
        stack.push_back(j);
      }
  }
  for (std::size_t j = 0; j < s.size(); ++j)
    if (!reached[j]) return static_cast<int>(j);
  return -1;
}

ClumpProperties clump_properties(const std::vector<SubSphere>& spheres, double density,
                                 int resolution)
{
  ClumpProperties out;
  if (spheres.empty()) return out;
  // Moments about the mean of the centres (less cancellation than about a far origin).
  double o[3] = {0, 0, 0};
  for (const auto& a : spheres) o[0] += a.x, o[1] += a.y, o[2] += a.z;
  for (double& c : o) c /= static_cast<double>(spheres.size());
  std::vector<SubSphere> s = spheres;
  for (auto& a : s) a.x -= o[0], a.y -= o[1], a.z -= o[2];

  double com[3], jc[3][3];
  out.exact = !has_triangle(s);
  Moments m;
  if (out.exact) {
    m = exact_moments(s);
    central(m, com, jc);
  } else {
    const Moments coarse = ray_moments(s, resolution);
    m = ray_moments(s, 2 * resolution);
    double com0[3], jc0[3][3];
    central(coarse, com0, jc0);
    central(m, com, jc);
    double rmax = 0.0;
    for (const auto& a : s)
      rmax = std::max(rmax, std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z) + a.r);
    const double tr = jc[0][0] + jc[1][1] + jc[2][2];
    double err = std::fabs(m.v - coarse.v) / m.v;
    for (int a = 0; a < 3; ++a) {
      err = std::max(err, std::fabs(com[a] - com0[a]) / rmax);
      for (int b = 0; b < 3; ++b) err = std::max(err, std::fabs(jc[a][b] - jc0[a][b]) / tr);
    }
    out.error = 2.0 * err;  // the header's safety factor
  }
  out.volume = m.v;
  out.mass = density * m.v;
  out.volume_diameter = std::cbrt(6.0 * m.v / M_PI);
  for (int a = 0; a < 3; ++a) out.com[a] = o[a] + com[a];
  const double tr = jc[0][0] + jc[1][1] + jc[2][2];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) out.inertia[a][b] = density * ((a == b ? tr : 0.0) - jc[a][b]);
  symmetric_eigen(out.inertia, out.moments.data(), out.axes);
  for (const auto& a : s) {
    const double r[3] = {a.x - com[0], a.y - com[1], a.z - com[2]};
    SubSphere b;
    b.x = out.axes[0][0] * r[0] + out.axes[0][1] * r[1] + out.axes[0][2] * r[2];
    b.y = out.axes[1][0] * r[0] + out.axes[1][1] * r[1] + out.axes[1][2] * r[2];
    b.z = out.axes[2][0] * r[0] + out.axes[2][1] * r[1] + out.axes[2][2] * r[2];
    b.r = a.r;
    out.body.push_back(b);
    out.bounding_radius =
        std::max(out.bounding_radius, std::sqrt(b.x * b.x + b.y * b.y + b.z * b.z) + a.r);
  }
  return out;
}

namespace {

// The area of sphere a's surface inside sphere b: a cap 2 pi r_a h (the whole sphere when a lies
// inside b, none when b lies inside a or they are apart).
double cap_area(const SubSphere& a, const SubSphere& b)
{
  const double dx = b.x - a.x, dy = b.y - a.y, dz = b.z - a.z;
  const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (d >= a.r + b.r || d + b.r <= a.r) return 0.0;
  if (d + a.r <= b.r) return 4.0 * M_PI * a.r * a.r;
  const double along = (d * d + a.r * a.r - b.r * b.r) / (2.0 * d);  // the circle's plane
  return 2.0 * M_PI * a.r * (a.r - along);
}

// Equal sub-spheres at one centre would each cover the other; the later one counts as covered.
bool covers(const SubSphere& b, std::size_t jb, const SubSphere& a, std::size_t ja, double px,
            double py, double pz)
{
  const double dx = px - b.x, dy = py - b.y, dz = pz - b.z;
  const double d2 = dx * dx + dy * dy + dz * dz;
  if (d2 < b.r * b.r) return true;
  return d2 == b.r * b.r && b.x == a.x && b.y == a.y && b.z == a.z && b.r == a.r && jb < ja;
}

// The union's surface by n Fibonacci-lattice points per sub-sphere (equal areas 4 pi r^2 / n):
// the share of points that no other sub-sphere covers.
double lattice_surface(const std::vector<SubSphere>& s, int n)
{
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  double area = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    long free = 0;
    for (int k = 0; k < n; ++k) {
      const double z = 1.0 - (2.0 * k + 1.0) / n, rho = std::sqrt(1.0 - z * z);
      const double ph = golden * k;
      const double px = s[i].x + s[i].r * rho * std::cos(ph),
                   py = s[i].y + s[i].r * rho * std::sin(ph), pz = s[i].z + s[i].r * z;
      bool in = false;
      for (std::size_t j = 0; j < s.size() && !in; ++j)
        in = j != i && covers(s[j], j, s[i], i, px, py, pz);
      if (!in) ++free;
    }
    area += 4.0 * M_PI * s[i].r * s[i].r * static_cast<double>(free) / n;
  }
  return area;
}

}  // namespace

ShapeDescriptors shape_descriptors(const std::vector<SubSphere>& s, int points, bool force_lattice)
{
  ShapeDescriptors out;
  if (s.empty()) return out;
  const ClumpProperties cp = clump_properties(s, 1.0);
  out.volume = cp.volume;
  out.volume_diameter = cp.volume_diameter;
  out.volume_error = cp.error;
  out.exact = !has_triangle(s) && !force_lattice;
  if (out.exact) {
    // No point of a sub-sphere's surface lies in two others (that would be a triple overlap):
    // its caps are disjoint, and the union's surface is each sphere minus its caps.
    for (std::size_t i = 0; i < s.size(); ++i) {
      double a = 4.0 * M_PI * s[i].r * s[i].r;
      for (std::size_t j = 0; j < s.size(); ++j)
        if (j != i) a -= cap_area(s[i], s[j]);
      out.surface_area += std::max(a, 0.0);
    }
  } else {
    const double coarse = lattice_surface(s, points);
    out.surface_area = lattice_surface(s, 2 * points);
    out.surface_error = 2.0 * std::fabs(out.surface_area - coarse) / out.surface_area;
  }
  // Eq. 2.23
  out.sphericity = std::cbrt(M_PI) * std::pow(6.0 * out.volume, 2.0 / 3.0) / out.surface_area;
  return out;
}

double projected_area(const std::vector<SubSphere>& s, const double dir[3])
{
  const int n = static_cast<int>(std::min<std::size_t>(s.size(), lww::kMaxDiscs));
  double x[lww::kMaxDiscs], y[lww::kMaxDiscs], z[lww::kMaxDiscs], r[lww::kMaxDiscs];
  for (int k = 0; k < n; ++k) x[k] = s[k].x, y[k] = s[k].y, z[k] = s[k].z, r[k] = s[k].r;
  const double l = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  return lww::projected_area(n, x, y, z, r, dir[0] / l, dir[1] / l, dir[2] / l);
}

double projected_diameter(const std::vector<SubSphere>& s, const double dir[3])
{
  return std::sqrt(4.0 * projected_area(s, dir) / M_PI);
}

double crosswise_sphericity(double volume_diameter, double projected_diameter)
{
  return volume_diameter * volume_diameter / (projected_diameter * projected_diameter);
}

}  // namespace cakeflow
