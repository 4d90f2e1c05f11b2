// host/insertion.hpp -- seeded random insertion without overlaps (sec. 4.2.2).
#pragma once

#include "case.hpp"
#include "particles.hpp"
#include "cakeflow/params.hpp"

namespace cakeflow {

// Number of particles of species s: `count`, or its mass (direct or as a fraction of the total)
// divided by the particle mass, rounded to the nearest integer.
long species_count(const Case& c, int s);

// Inserts every species, largest first, at uniformly random non-overlapping positions in the
// insertion region (default: the whole domain, centres at least R from non-periodic faces), at rest.
// The Park-Miller generator (std::minstd_rand) seeded with random.seed makes it reproducible.
// Throws CaseError when the particles do not fit.
// A multisphere species (shape) is inserted as bodies of `bodies` (required then): centres of mass
// uniformly random in the region shrunk by the clump's bounding radius (not along a periodic axis
// that the region spans: the sub-spheres wrap), orientations uniformly
// random (Shoemake's unit quaternion from three uniforms of the same generator), no sub-sphere
// overlapping an earlier particle; the sub-spheres are placed from their body.
void insert_particles(const Case& c, const Box& box, ParticleSoA& p, BodySoA* bodies = nullptr);

}  // namespace cakeflow
