// host/peer_dump.cpp -- reads a LIGGGHTS text dump and measures the bed exactly as a packing run
// does, so side-by-side comparisons use one definition of every void fraction (docs/validation.md).
#include <algorithm>
#include <fstream>
#include <sstream>

#include "packing_metrics.hpp"
#include "run.hpp"
#include "simulation.hpp"

namespace cakeflow {

JsonObject measure_liggghts_dump(const Case& c, const std::string& dump_file)
{
  std::ifstream in(dump_file);
  if (!in) throw CaseError(dump_file, "", "cannot read the dump file");
  DemSystem dem;
  setup_dem(c, dem);
  std::string line;
  std::vector<std::string> cols;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: ATOMS", 0) == 0) {
      std::istringstream h(line.substr(11));
      for (std::string w; h >> w;) cols.push_back(w);
      break;
    }
  }
  auto col = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    if (it == cols.end()) throw CaseError(dump_file, name, "column missing in 'ITEM: ATOMS'");
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t ci = col("id"), cx = col("x"), cy = col("y"), cz = col("z"), cr = col("radius");
  while (std::getline(in, line)) {
    if (line.rfind("ITEM:", 0) == 0) break;  // only the first snapshot
    std::istringstream r(line);
    std::vector<double> v;
    for (double x; r >> x;) v.push_back(x);
    if (v.size() < cols.size()) continue;
    dem.particles.add(static_cast<Id>(v[ci]), 0, v[cx], v[cy], v[cz], v[cr], c.species[0].density);
  }
  if (dem.particles.size() == 0) throw CaseError(dump_file, "", "no particles found");
  dem.finalize();
  std::vector<int> coord;
  std::vector<double> ovl;
  dem.contact_stats(coord, ovl);
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  const BedMetrics m = bed_metrics(dem.particles, dem.box, coord, ovl, 3.0 * dmax);
  JsonObject j;
  j.set("dump", dump_file)
      .set("n_particles", static_cast<long>(dem.particles.size()))
      .set("bed_height", m.bed_height)
      .set("void_fraction_top", m.void_fraction_top)
      .set("void_fraction_bulk", m.void_fraction_bulk)
      .set("coordination_mean", m.coordination_mean)
      .set("max_overlap_ratio", m.max_overlap_ratio);
  return j;
}

}  // namespace cakeflow
