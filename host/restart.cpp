// host/restart.cpp -- the case identity of a checkpoint and the earlier result of a resumed run.
// See restart.hpp.
#include "restart.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>

#include "insertion.hpp"

namespace cakeflow {

namespace {

namespace fs = std::filesystem;

// The shortest text that reads back as the same double ("0.00025", not "0.00025000000000000001").
std::string num(double v)
{
  char buf[40];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string vec3(const std::array<double, 3>& a)
{
  return "[" + num(a[0]) + ", " + num(a[1]) + ", " + num(a[2]) + "]";
}

std::string bools3(const std::array<bool, 3>& a)
{
  auto b = [](bool x) { return x ? "true" : "false"; };
  return std::string("[") + b(a[0]) + ", " + b(a[1]) + ", " + b(a[2]) + "]";
}

void interaction_lines(std::ostringstream& s, const std::string& prefix, const InteractionSpec& i)
{
  s << prefix << ".restitution = " << num(i.restitution) << "\n"
    << prefix << ".sliding_friction = " << num(i.sliding_friction) << "\n"
    << prefix << ".rolling_friction = " << num(i.rolling_friction) << "\n"
    << prefix << ".work_of_adhesion = " << num(i.work_of_adhesion) << "\n"
    << prefix << ".adhesive_load = " << name_of(i.adhesive_load) << "\n";
}

// "key = value" lines -> key -> value, in order of the keys.
std::map<std::string, std::string> parse_identity(const std::string& text)
{
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    const auto eq = l.find(" = ");
    if (eq != std::string::npos) out[l.substr(0, eq)] = l.substr(eq + 3);
  }
  return out;
}

}  // namespace

std::string restart_identity(const Case& c)
{
  std::ostringstream s;
  s << "experiment.kind = " << name_of(c.kind) << "\n"
    << "random.seed = " << c.seed << "\n";
  std::string names;
  for (const auto& sp : c.species) names += (names.empty() ? "" : ", ") + sp.name;
  s << "species = [" << names << "]\n";
  for (std::size_t k = 0; k < c.species.size(); ++k) {
    const SpeciesSpec& sp = c.species[k];
    const std::string key = "species." + sp.name;
    s << key << ".count = " << species_count(c, static_cast<int>(k)) << "\n"
      << key << ".diameter = " << num(sp.diameter) << "\n"
      << key << ".density = " << num(sp.density) << "\n"
      << key << ".youngs_modulus = " << num(sp.youngs_modulus) << "\n"
      << key << ".poisson_ratio = " << num(sp.poisson_ratio) << "\n";
  }
  s << "particles.contact_capacity = " << c.particles.contact_capacity << "\n"
    << "domain.size = " << vec3(c.domain.size) << "\n"
    << "domain.periodic = " << bools3(c.domain.periodic) << "\n"
    << "domain.gravity = " << vec3(c.domain.gravity) << "\n"
    << "domain.bottom_wall = " << (c.domain.bottom_wall ? "true" : "false") << "\n"
    << "domain.top_wall = " << (c.domain.top_wall ? "true" : "false") << "\n"
    << "wall.youngs_modulus = " << num(c.wall.youngs_modulus) << "\n"
    << "wall.poisson_ratio = " << num(c.wall.poisson_ratio) << "\n";
  interaction_lines(s, "interaction", c.interaction);
  for (const auto& kv : c.pair_interaction) {
    const auto nm = [&](int i) {
      return i < static_cast<int>(c.species.size()) ? c.species[i].name : std::string("wall");
    };
    interaction_lines(s, "interaction." + nm(kv.first.first) + "-" + nm(kv.first.second),
                      kv.second);
  }
  return s.str();
}

void check_restart_identity(const Case& c, const std::string& checkpoint, const std::string& stored)
{
  if (stored.empty())
    throw CaseError(checkpoint, "--restart",
                    "the checkpoint records no case (written by an older cakeflow), so it cannot "
                    "be checked against " +
                        c.file + "; run the case again from the start");
  const auto have = parse_identity(stored), want = parse_identity(restart_identity(c));
  // In the order the case lists them (species first): the first difference is reported.
  std::istringstream in(restart_identity(c));
  for (std::string l; std::getline(in, l);) {
    const std::string key = l.substr(0, l.find(" = "));
    const auto h = have.find(key);
    const std::string hv = h == have.end() ? "no such key" : h->second;
    if (hv != want.at(key))
      throw CaseError(
          c.file, key,
          "the checkpoint " + checkpoint + " has " + hv + ", the case has " + want.at(key) +
              "; a restart keeps this key (docs/cases.md lists the ones it may change)");
  }
  for (const auto& kv : have)
    if (!want.count(kv.first))
      throw CaseError(c.file, kv.first,
                      "the checkpoint " + checkpoint + " has " + kv.second +
                          ", the case has none; a restart keeps this key");
}

std::string new_run_id()
{
  std::random_device rd;
  const unsigned long long v = (static_cast<unsigned long long>(rd()) << 32) ^ rd();
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", v);
  return buf;
}

std::string earlier_result(const std::string& checkpoint, const std::string& run_id,
                           const std::string& out_dir)
{
  const fs::path dir = fs::path(checkpoint).parent_path();
  std::string best;
  std::size_t most = 0;
  for (const char* name : {"result.h5.part", "result.h5.prev", "result.h5"}) {
    const fs::path f = dir / name;
    std::error_code ec;
    if (!fs::exists(f, ec)) continue;
    try {
      if (io::read_root_string(f.string(), "run_id") != run_id) continue;
      const std::size_t k = io::snapshot_count(f.string());
      if (k > most) {
        most = k;
        best = f.string();
      }
    } catch (const std::runtime_error&) {
      continue;  // unreadable (cut short by a kill): not a source
    }
  }
  std::error_code ec;
  const bool same_dir = fs::equivalent(dir.empty() ? "." : dir, out_dir, ec);
  if (!best.empty() && same_dir && fs::path(best).filename() == "result.h5.part") {
    const fs::path prev = dir / "result.h5.prev";
    fs::rename(best, prev);
    best = prev.string();
  }
  return best;
}

void write_final_checkpoint(const RunOptions& opt, double time, long step, const ParticleSoA& p,
                            const io::CheckpointMeta& meta, const BodySoA* bodies)
{
  const std::string path = (fs::path(opt.out_dir) / "checkpoint.h5").string();
  if (!opt.files) {
    io::write_checkpoint(path, time, step, p, &meta, bodies);
    return;
  }
  const std::string staged = io::FileSet::staged_name(path);
  io::write_checkpoint(staged, time, step, p, &meta, bodies);
  opt.files->add(staged, path);
}

}  // namespace cakeflow
