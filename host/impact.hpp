// host/impact.hpp -- one impact in liquid, as the collision experiment measures it (sec. 4.3.2,
// Eq. 4.2; host/experiment_collision_liquid.cpp has the reasons for each speed): the pair's gap and
// normal velocity, the phases of the impact and its approach and rebound speeds.
#pragma once

#include <algorithm>
#include <cmath>

#include "case.hpp"
#include "particles.hpp"

namespace cakeflow {

// Surface gap and normal relative velocity (positive: separating) of the colliding pair.
struct Approach {
  double gap, vn;
};

// The phases of one impact and the speeds of Eq. 4.2 (see the file comment).
struct ImpactTrack {
  double range;   // lubrication region: gap < range [m]
  int phase = 0;  // 0 approaching, 1 inside the region, 2 touched, 3 parted after the contact
  double u_entry = 0.0, u_in = 0.0, u_out = 0.0, rebound = 0.0, min_gap = 1e300;

  // One DEM step's state; true once the pair is done (approaching again after the rebound, or at
  // rest in contact).
  bool see(const Approach& a)
  {
    min_gap = std::min(min_gap, a.gap);
    if (phase == 0 && a.gap <= range) {
      phase = 1;
      u_entry = std::fabs(a.vn);
    }
    if (phase == 1) u_in = std::max(u_in, -a.vn);
    if (phase == 1 && a.gap < 0.0) phase = 2;
    if (phase == 2 && a.gap > 0.0) phase = 3;
    if (phase == 3) {
      u_out = std::max(u_out, a.vn);
      rebound = std::max(rebound, a.gap);
    }
    if (phase == 3 && a.vn < 0.0) return true;
    return phase == 2 && std::fabs(a.vn) < 1e-6 * std::max(u_in, 1e-9) && a.gap < 0.0;
  }
};

// The sphere above the wall (launched down at experiment.impact_velocity, or at rest), or the two
// spheres of a sphere-sphere impact on the x axis at mid height approaching each other with that
// relative speed and zero total momentum; `gap0` is the initial surface gap. Throws CaseError
// (domain.size) when the column or the box is too small.
void place_impact(const Case& c, bool wall, double gap0, ParticleSoA& p);
// The gap and normal velocity of the placed pair (wall: particle 0 and the bottom wall).
Approach approach_of(const ParticleSoA& p, bool wall);

}  // namespace cakeflow
