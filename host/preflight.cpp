// host/preflight.cpp -- checks before a run: the output folder and the memory estimate.
#include "preflight.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace cakeflow {

namespace {

// Peak bytes per particle: the SoA fields, hot record, contact-history slots, and the half
// neighbour list with its halo and near copies (measured: 1.7 kB per particle in a loose pour of
// 30,000 250 um spheres; a settled bed has about twice the neighbours).
constexpr double kParticleBytes = 3072.0;
constexpr double kHistorySlotBytes = 32.0;  // partner id + tangential displacement, per slot
// Peak bytes per fluid cell: the MAC fields, predictor and projection work arrays, the multigrid
// hierarchy and the CG vectors (measured: about 460 B per cell).
constexpr double kFluidCellBytes = 640.0;

std::string gb(double bytes)
{
  char b[32];
  std::snprintf(b, sizeof b, "%.3g GB", bytes / 1e9);
  return b;
}

}  // namespace

MemoryEstimate estimate_memory(const Case& c)
{
  MemoryEstimate m;
  double most = -1.0;
  for (const auto& s : c.species) {
    // As species_count (host/insertion.cpp), in double: a huge count must not overflow here.
    double n = static_cast<double>(s.count);
    if (s.count < 0) {
      const double mp = s.density * M_PI / 6.0 * s.diameter * s.diameter * s.diameter;
      n = (s.mass > 0.0 ? s.mass : s.mass_fraction * c.particles.total_mass) / mp;
    }
    if (c.kind == ExperimentKind::FixedBed && c.bed.source == BedSource::Prescribed) n = 0.0;
    m.particles += n;
    if (n > most) {
      most = n;
      m.key = "species." + s.name +
              (s.count >= 0   ? ".count"
               : s.mass > 0.0 ? ".mass"
                              : ".mass_fraction");
    }
  }
  m.particle_bytes =
      m.particles * (kParticleBytes + kHistorySlotBytes * c.particles.contact_capacity);
  if (c.fluid.enabled) {
    m.fluid_cells = 1.0 * c.fluid.cells[0] * c.fluid.cells[1] * c.fluid.cells[2];
    m.fluid_bytes = m.fluid_cells * kFluidCellBytes;
    if (m.fluid_bytes > m.particle_bytes)
      m.key = c.domain.cell_size > 0.0 ? "domain.cell_size" : "domain.size";
  }
  m.bytes = m.particle_bytes + m.fluid_bytes;
  return m;
}

double available_memory()
{
  std::ifstream in("/proc/meminfo");
  std::string name;
  double kb = 0.0;
  std::string unit;
  while (in >> name >> kb >> unit)
    if (name == "MemAvailable:") return kb * 1024.0;
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * page : 0.0;
}

void check_memory(const Case& c, double available)
{
  const MemoryEstimate m = estimate_memory(c);
  if (!(available > 0.0) || m.bytes <= available) return;
  std::ostringstream s;
  s << "the run needs about " << gb(m.bytes) << " (" << m.particles
    << " particles: " << gb(m.particle_bytes);
  if (c.fluid.enabled)
    s << "; fluid grid " << c.fluid.cells[0] << " x " << c.fluid.cells[1] << " x "
      << c.fluid.cells[2] << " cells: " << gb(m.fluid_bytes);
  s << "), more than the " << gb(available) << " of memory available; reduce it";
  const bool set = std::find(c.overrides.begin(), c.overrides.end(), m.key) != c.overrides.end();
  throw CaseError(c.file, (set ? "--set " : "") + m.key, s.str());
}

void check_out_dir(const std::string& dir)
{
  namespace fs = std::filesystem;
  const std::string who = "--out " + dir;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw CaseError(who, "", "exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw CaseError(who, "", "cannot create the folder (" + ec.message() + ")");
  // The files a run writes (or replaces): a folder in their place would fail only at the end.
  for (const char* f : {"summary.json", "result.h5", "result.h5.part", "result.xdmf", "fluid.h5",
                        "fluid.xdmf", "checkpoint.h5", "cg_residual_history.txt"})
    if (fs::is_directory(fs::path(dir) / f, ec))
      throw CaseError(who, "",
                      (fs::path(dir) / f).string() +
                          " is a folder where the run writes a file; "
                          "remove it or choose another --out");
  const fs::path bed = fs::path(dir) / "bed";  // the dry pour of fixed_bed and consolidation
  if (fs::exists(bed, ec) && !fs::is_directory(bed, ec))
    throw CaseError(who, "",
                    bed.string() +
                        " is a file where a poured bed's folder goes; remove it or "
                        "choose another --out");
  const fs::path probe = fs::path(dir) / ".cakeflow_write_test";
  {
    std::ofstream o(probe);
    if (!(o << "x") || !o.flush())
      throw CaseError(who, "", "cannot write in the folder (permission denied?)");
  }
  fs::remove(probe, ec);
}

}  // namespace cakeflow
