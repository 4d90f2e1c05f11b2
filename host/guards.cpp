// host/guards.cpp -- the run-time guards (host/guards.hpp). Serial loops over the host copies in
// array order (which depends on the positions only), so the particle or cell named is the same for
// any thread count.
#include "guards.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fluid.hpp"

namespace cakeflow {

std::string blowup_prefix(long step, double t)
{
  char m[96];
  std::snprintf(m, sizeof m, "run stopped at step %ld, t = %.9g s: ", step, t);
  return m;
}

namespace {

// What a user can do about each kind of stop.
const char* const kBlowupHint =
    "; a numerical blow-up: reduce time.dt (or time.fluid_dt), or drop --force if it was given";
const char* const kLeftHint =
    "; close that face with a wall (domain.top_wall, domain.bottom_wall) or make the axis "
    "periodic, or reduce time.dt if it was a blow-up";

[[noreturn]] void stop(long step, double t, const std::string& what, const char* hint = kBlowupHint)
{
  throw NumericalError(blowup_prefix(step, t) + what + hint);
}

bool finite3(double a, double b, double c)
{
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

// The particle's first non-finite vector ("position", ...) or nullptr.
const char* non_finite_field(const ParticleSoA& p, Index i, double v[3])
{
  const struct {
    const char* name;
    const std::vector<double>*x, *y, *z;
  } fields[] = {{"position", &p.x, &p.y, &p.z},
                {"velocity", &p.vx, &p.vy, &p.vz},
                {"angular velocity", &p.wx, &p.wy, &p.wz},
                {"force", &p.fx, &p.fy, &p.fz},
                {"torque", &p.tx, &p.ty, &p.tz}};
  for (const auto& f : fields) {
    v[0] = (*f.x)[i];
    v[1] = (*f.y)[i];
    v[2] = (*f.z)[i];
    if (!finite3(v[0], v[1], v[2])) return f.name;
  }
  return nullptr;
}

// Whether a wall of `walls` lies in the face `side` (0: lo, 1: hi) of axis d with its normal into
// the box.
bool wall_at_face(const Box& box, const WallSet& walls, int d, int side)
{
  for (int w = 0; w < walls.n; ++w) {
    const double n[3] = {walls.nx[w], walls.ny[w], walls.nz[w]};
    const double o[3] = {walls.ox[w], walls.oy[w], walls.oz[w]};
    if (n[d] == (side ? -1.0 : 1.0) && o[d] == (side ? box.hi[d] : box.lo[d])) return true;
  }
  return false;
}

constexpr const char* kAxis = "xyz";

}  // namespace

void check_particles(const ParticleSoA& p, const Box& box, const WallSet& walls, long step,
                     double t)
{
  const Index n = p.size();
  char m[320];
  for (Index i = 0; i < n; ++i) {
    double v[3];
    if (const char* what = non_finite_field(p, i, v)) {
      std::snprintf(m, sizeof m, "particle %lld has a non-finite %s (%g, %g, %g)",
                    static_cast<long long>(p.id[i]), what, v[0], v[1], v[2]);
      stop(step, t, m);
    }
  }
  // Faces without a wall on the non-periodic axes: the centre must stay inside.
  bool open[3][2] = {};
  for (int d = 0; d < 3; ++d)
    for (int side = 0; side < 2; ++side)
      open[d][side] = !box.periodic[d] && !wall_at_face(box, walls, d, side);
  for (Index i = 0; i < n; ++i) {
    const double x[3] = {p.x[i], p.y[i], p.z[i]};
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (x[0] - walls.ox[w]) * walls.nx[w] + (x[1] - walls.oy[w]) * walls.ny[w] +
                          (x[2] - walls.oz[w]) * walls.nz[w];
      if (dist < -p.radius[i]) {
        std::snprintf(m, sizeof m,
                      "particle %lld at (%g, %g, %g) m has passed through wall %d (its centre "
                      "%g m beyond it, radius %g m)",
                      static_cast<long long>(p.id[i]), x[0], x[1], x[2], w, -dist, p.radius[i]);
        stop(step, t, m);
      }
    }
    for (int d = 0; d < 3; ++d)
      for (int side = 0; side < 2; ++side) {
        const bool out = side ? x[d] > box.hi[d] : x[d] < box.lo[d];
        if (open[d][side] && out) {
          std::snprintf(m, sizeof m,
                        "particle %lld at (%g, %g, %g) m has left the box through its open %s %s "
                        "face (%s = %g m, no wall there)",
                        static_cast<long long>(p.id[i]), x[0], x[1], x[2], side ? "upper" : "lower",
                        std::string(1, kAxis[d]).c_str(), std::string(1, kAxis[d]).c_str(),
                        side ? box.hi[d] : box.lo[d]);
          stop(step, t, m, kLeftHint);
        }
      }
  }
}

Overlap largest_overlap(const ParticleSoA& p, const NeighborView& nb, const Box& box,
                        const WallSet& walls)
{
  Overlap o;
  const Index n = p.size();
  auto image = [&](double dx, int d) {
    if (box.periodic[d]) dx -= box.len[d] * std::nearbyint(dx / box.len[d]);
    return dx;
  };
  for (Index i = 0; i < n; ++i) {
    const double ri = p.radius[i];
    if (nb.offset && nb.n == n)
      for (Index k = nb.offset[i]; k < nb.offset[i + 1]; ++k) {
        const Index j = nb.j[k];
        const double dx = image(p.x[i] - p.x[j], 0), dy = image(p.y[i] - p.y[j], 1),
                     dz = image(p.z[i] - p.z[j], 2);
        const double rj = p.radius[j];
        const double delta = ri + rj - std::sqrt(dx * dx + dy * dy + dz * dz);
        const double ratio = delta / (2.0 * std::min(ri, rj));
        if (ratio > o.ratio) o = {ratio, p.id[i], p.id[j]};
      }
    for (int w = 0; w < walls.n; ++w) {
      const double dist = (p.x[i] - walls.ox[w]) * walls.nx[w] +
                          (p.y[i] - walls.oy[w]) * walls.ny[w] +
                          (p.z[i] - walls.oz[w]) * walls.nz[w];
      const double ratio = (ri - dist) / (2.0 * ri);
      if (ratio > o.ratio) o = {ratio, p.id[i], wall_partner_id(w)};
    }
  }
  return o;
}

namespace {

std::string partner_name(Id b)
{
  return b >= 0 ? "particle " + std::to_string(b) : "wall " + std::to_string(-1 - b);
}

}  // namespace

void check_overlap(const Overlap& o, GuardRecord& rec, long step, double t)
{
  if (o.ratio > rec.peak_overlap_ratio) {
    rec.peak_overlap_ratio = o.ratio;
    rec.peak_overlap_time = t;
  }
  char m[320];
  std::snprintf(m, sizeof m, "particle %lld and %s overlap by %.3g %% of the smaller diameter",
                static_cast<long long>(o.a), partner_name(o.b).c_str(), 100.0 * o.ratio);
  if (o.ratio > kOverlapStopRatio)
    stop(step, t,
         std::string(m) + " (the run stops above " +
             std::to_string(static_cast<int>(100 * kOverlapStopRatio)) + " %)");
  if (o.ratio > kOverlapWarnRatio && !rec.overlap_warning) {
    rec.overlap_warning = true;
    std::fprintf(stderr,
                 "cakeflow: warning: at step %ld, t = %.9g s: %s, beyond the %g %% within which "
                 "the Hertz law holds (warned once; summary.json: overlap_warning, "
                 "peak_overlap_ratio); a smaller impact speed or a stiffer material keeps it in "
                 "range\n",
                 step, t, m, 100.0 * kOverlapWarnRatio);
  }
}

void check_spin_damping(const std::vector<double>& rate, const ParticleSoA& p, double dt,
                        GuardRecord& rec, bool force, long step, double t)
{
  if (rate.empty()) return;
  std::size_t worst = 0;
  for (std::size_t i = 1; i < rate.size(); ++i)
    if (rate[i] > rate[worst]) worst = i;
  const double r = rate[worst];
  if (r * dt > rec.peak_spin_damping_dt) {
    rec.peak_spin_damping_dt = r * dt;
    rec.peak_spin_damping_time = t;
    rec.peak_spin_damping_id = p.id[worst];
  }
  if (force || r * dt < kSpinDampingStop) return;
  char m[480];
  std::snprintf(m, sizeof m,
                "particle %lld: its contacts' tangential dashpots (Eq. 2.49) damp its spin at "
                "%.3g 1/s, above the explicit limit %g / time.dt = %.3g 1/s; the spins ring and "
                "the bed compacts numerically. Reduce time.dt below %.3g s (or pass --force)",
                static_cast<long long>(p.id[worst]), r, kSpinDampingStop, kSpinDampingStop / dt,
                kSpinDampingStop / r);
  stop(step, t, m, "");
}

void check_fluid(const FluidSolver& f, double dt_f, long step, double t)
{
  // Device path: per-block flags first; the fields come down only to name a bad cell.
  if (f.on_device() && !f.fields_flagged(dt_f, kFluidCourantStop)) return;
  f.sync_host(FluidSync::Check);
  const FluidGrid& g = f.grid;
  char m[320];
  auto at = [&](const std::vector<double>& a, const char* what, double h) {
    const Index nl = static_cast<Index>(g.nx) * g.ny;
    for (Index c = 0; c < static_cast<Index>(a.size()); ++c) {
      const double x = a[c];
      const bool bad =
          !std::isfinite(x) || (h > 0.0 && std::fabs(x) * dt_f > kFluidCourantStop * h);
      if (!bad) continue;
      const long i = static_cast<long>(c % g.nx), j = static_cast<long>((c / g.nx) % g.ny),
                 k = static_cast<long>(c / nl);
      if (!std::isfinite(x))
        std::snprintf(m, sizeof m, "fluid %s at cell (i, j, k) = (%ld, %ld, %ld) is %g", what, i, j,
                      k, x);
      else
        std::snprintf(m, sizeof m,
                      "fluid %s at cell (i, j, k) = (%ld, %ld, %ld) is %g m/s: it crosses %.3g "
                      "cells per fluid step of %g s (explicit advection needs < %g)",
                      what, i, j, k, x, std::fabs(x) * dt_f / h, dt_f, kFluidCourantStop);
      stop(step, t, m);
    }
  };
  at(f.p, "pressure", 0.0);
  at(f.eps, "void fraction", 0.0);
  at(f.beta, "drag coefficient", 0.0);
  at(f.u, "velocity u (its lower x face)", g.h[0]);
  at(f.v, "velocity v (its lower y face)", g.h[1]);
  at(f.w, "velocity w (its lower z face)", g.h[2]);
}

}  // namespace cakeflow
