// host/preflight.hpp -- what a run checks before it allocates or writes anything: the output
// folder (--out) and the memory the case will need. Both throw CaseError (exit code 2).
#pragma once

#include <string>

#include "case.hpp"

namespace cakeflow {

// The bytes a run of `c` needs, roughly (an upper estimate of the measured peak), and the key that
// drives most of it (species.NAME.count / .mass / .mass_fraction, or the fluid grid's cell size).
struct MemoryEstimate {
  double bytes = 0.0;
  double particles = 0.0;  // number of particles the case inserts
  double particle_bytes = 0.0;
  double fluid_cells = 0.0;
  double fluid_bytes = 0.0;
  std::string key;  // the key to change
};
MemoryEstimate estimate_memory(const Case& c);

// Bytes of memory available now (/proc/meminfo MemAvailable, else free physical pages); 0 when
// unknown (then nothing is refused).
double available_memory();

// Refuses (CaseError naming the key) a case whose estimate exceeds `available` bytes.
void check_memory(const Case& c, double available);

// Refuses (CaseError "--out DIR: problem") an output folder that cannot be made or written, or
// that holds a folder where a result file goes (result.h5, summary.json, ...). Creates DIR.
void check_out_dir(const std::string& dir);

}  // namespace cakeflow
