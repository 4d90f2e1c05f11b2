// host/case.cpp -- strict TOML case loading (DESIGN sec. 5). See case.hpp for the rules.
#include "case.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <toml.hpp>

#include "cakeflow/laws/lu_wei_wei.hpp"   // kMaxDiscs
#include "cakeflow/laws/lubrication.hpp"  // kDefaultRange (the DEM skin)
#include "clump_properties.hpp"
#include "utf8.hpp"

namespace cakeflow {

namespace {

// The one name-to-enum table of each case choice: parsing (Reader::choice) and naming (name_of).
template <class E>
struct Named {
  E value;
  const char* name;
};
constexpr Named<ExperimentKind> kKinds[] = {{ExperimentKind::Collision, "collision"},
                                            {ExperimentKind::Settling, "settling"},
                                            {ExperimentKind::Packing, "packing"},
                                            {ExperimentKind::FixedBed, "fixed_bed"},
                                            {ExperimentKind::Consolidation, "consolidation"},
                                            {ExperimentKind::Suspension, "suspension"}};
constexpr Named<RestitutionModel> kRestitutionModels[] = {{RestitutionModel::Constant, "constant"},
                                                          {RestitutionModel::Stokes, "stokes"}};
constexpr Named<AdhesiveLoad> kAdhesiveLoads[] = {{AdhesiveLoad::Net, "net"},
                                                  {AdhesiveLoad::ThorntonYin, "thornton_yin"}};
constexpr Named<FluidBoundary> kFluidBoundaries[] = {
    {FluidBoundary::Sedimentation, "sedimentation"},
    {FluidBoundary::Consolidation, "consolidation"},
    {FluidBoundary::Periodic, "periodic"}};
constexpr Named<VoidFractionMethod> kVoidFractionMethods[] = {
    {VoidFractionMethod::Divided, "divided"},
    {VoidFractionMethod::DividedLinear, "divided_linear"}};
constexpr Named<CollisionTarget> kTargets[] = {{CollisionTarget::Wall, "wall"},
                                               {CollisionTarget::Particle, "particle"}};
constexpr Named<BedSource> kBedSources[] = {{BedSource::Prescribed, "prescribed"},
                                            {BedSource::Packing, "packing"}};
constexpr Named<DragLaw> kDragLaws[] = {
    {DragLaw::Beetstra, "beetstra"},    {DragLaw::Ergun, "ergun"},
    {DragLaw::ErgunFand, "ergun_fand"}, {DragLaw::DiFelice, "di_felice"},
    {DragLaw::Gidaspow, "gidaspow"},    {DragLaw::LuWeiWei, "lu_wei_wei"}};
constexpr Named<PolyFactor> kPolyFactors[] = {{PolyFactor::ModelA, "model_a"},
                                              {PolyFactor::Seed, "seed"}};
constexpr Named<Preconditioner> kPreconditioners[] = {{Preconditioner::Multigrid, "multigrid"},
                                                      {Preconditioner::Jacobi, "jacobi"}};

template <class E, std::size_t N>
const char* lookup_name(const Named<E> (&table)[N], E value)
{
  for (const auto& e : table)
    if (e.value == value) return e.name;
  throw std::logic_error("case enum value without a name");  // a table above misses an entry
}

std::string type_name(const toml::value& v)
{
  if (v.is_floating() || v.is_integer()) return "a number";
  if (v.is_boolean()) return "a boolean";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_table()) return "a table";
  return "a date/time";
}

std::string fmt(double x)
{
  std::ostringstream s;
  s << x;
  return s.str();
}

class Reader {
 public:
  Reader(std::string file, toml::value root, std::set<std::string> overrides)
      : file_(std::move(file)), root_(std::move(root)), overrides_(std::move(overrides))
  {
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const
  {
    if (overrides_.count(key)) throw CaseError(file_, "--set " + key, problem);
    throw CaseError(file_, key, problem);
  }

  const toml::value* find(const std::string& path)
  {
    const toml::value* v = &root_;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = path.find('.', start);
      const std::string part = path.substr(start, dot == std::string::npos ? dot : dot - start);
      if (!v->is_table()) return nullptr;
      const auto& t = v->as_table();
      auto it = t.find(part);
      if (it == t.end()) return nullptr;
      v = &it->second;
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    used_.insert(path);
    return v;
  }

  bool is_table(const std::string& path)
  {
    const bool was_used = used_.count(path) > 0;
    const toml::value* v = find(path);
    if (!was_used) used_.erase(path);
    return v && v->is_table();
  }

  // Presence test that does not count as reading the key.
  bool has(const std::string& path)
  {
    const bool was_used = used_.count(path) > 0;
    const bool h = find(path) != nullptr;
    if (!was_used) used_.erase(path);
    return h;
  }

  double number(const std::string& path, double def)
  {
    const toml::value* v = find(path);
    if (!v) return def;
    if (v->is_integer()) return static_cast<double>(v->as_integer());
    if (!v->is_floating()) fail(path, "expected a number, got " + type_name(*v));
    // TOML allows nan and inf; no key takes them (a NaN would reach the outputs).
    if (!std::isfinite(v->as_floating()))
      fail(path, "must be a finite number (got " + fmt(v->as_floating()) + ")");
    return v->as_floating();
  }
  double positive(const std::string& path, double def)
  {
    const double x = number(path, def);
    if (!(x > 0.0) || !std::isfinite(x))
      fail(path, "must be a positive number (got " + fmt(x) + ")");
    return x;
  }
  double nonnegative(const std::string& path, double def)
  {
    const double x = number(path, def);
    if (!(x >= 0.0) || !std::isfinite(x)) fail(path, "must be >= 0 (got " + fmt(x) + ")");
    return x;
  }
  double in_range(const std::string& path, double def, double lo, double hi, bool lo_open)
  {
    const double x = number(path, def);
    const bool ok = (lo_open ? x > lo : x >= lo) && x <= hi;
    if (!ok)
      fail(path, "must lie in " + std::string(lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) +
                     "] (got " + fmt(x) + ")");
    return x;
  }
  long integer(const std::string& path, long def)
  {
    const toml::value* v = find(path);
    if (!v) return def;
    if (v->is_integer()) return static_cast<long>(v->as_integer());
    if (v->is_floating() && !std::isfinite(v->as_floating()))
      fail(path, "must be a finite whole number (got " + fmt(v->as_floating()) + ")");
    if (v->is_floating() && std::floor(v->as_floating()) == v->as_floating() &&
        std::fabs(v->as_floating()) < 9.007199254740992e15)  // 2^53: exact, and fits a long
      return static_cast<long>(v->as_floating());
    fail(path, "expected an integer, got " + type_name(*v));
  }
  bool boolean(const std::string& path, bool def)
  {
    const toml::value* v = find(path);
    if (!v) return def;
    if (v->is_boolean()) return v->as_boolean();
    fail(path, "expected true or false, got " + type_name(*v));
  }
  std::string string(const std::string& path, const std::string& def,
                     const std::vector<std::string>& allowed = {})
  {
    const toml::value* v = find(path);
    if (!v) return def;
    if (!v->is_string()) fail(path, "expected a string, got " + type_name(*v));
    const std::string s = v->as_string().str;
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(path, "'" + s + "' is not one of: " + list);
    }
    return s;
  }
  // One of the first `count` names of `table` (all by default), listed in its order when it is not.
  template <class E, std::size_t N>
  E choice(const std::string& path, E def, const Named<E> (&table)[N], std::size_t count = N)
  {
    std::vector<std::string> names;
    for (std::size_t k = 0; k < count; ++k) names.push_back(table[k].name);
    const std::string s = string(path, lookup_name(table, def), names);
    for (const auto& e : table)
      if (s == e.name) return e.value;
    fail(path, "'" + s + "' has no value");  // unreachable: string() checked the name
  }
  template <class T, class Conv>
  std::array<T, 3> triple(const std::string& path, std::array<T, 3> def, Conv conv)
  {
    const toml::value* v = find(path);
    if (!v) return def;
    if (!v->is_array() || v->as_array().size() != 3)
      fail(path, "expected an array of 3 values, got " + type_name(*v));
    std::array<T, 3> out{};
    for (int k = 0; k < 3; ++k) out[k] = conv(v->as_array()[k], path);
    return out;
  }
  std::array<double, 3> vec3(const std::string& path, std::array<double, 3> def)
  {
    const std::array<double, 3> out =
        triple<double>(path, def, [this](const toml::value& e, const std::string& p) {
          if (e.is_floating()) return e.as_floating();
          if (e.is_integer()) return static_cast<double>(e.as_integer());
          fail(p, "array elements must be numbers, got " + type_name(e));
        });
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(out[k]))
        fail(path, "component " + std::to_string(k) + " must be a finite number (got " +
                       fmt(out[k]) + ")");
    return out;
  }
  std::array<bool, 3> bool3(const std::string& path, std::array<bool, 3> def)
  {
    return triple<bool>(path, def, [this](const toml::value& e, const std::string& p) {
      if (e.is_boolean()) return e.as_boolean();
      fail(p, "array elements must be true or false, got " + type_name(e));
    });
  }
  std::vector<std::string> table_keys(const std::string& path)
  {
    std::vector<std::string> keys;
    const bool was_used = used_.count(path) > 0;
    const toml::value* v = find(path);
    if (!was_used) used_.erase(path);
    if (!v) return keys;
    if (!v->is_table()) fail(path, "expected a table, got " + type_name(*v));
    for (const auto& kv : v->as_table()) keys.push_back(kv.first);
    std::sort(keys.begin(), keys.end());
    return keys;
  }

  // The value at `path` without marking it read (nullptr when absent).
  const toml::value* peek(const std::string& path)
  {
    const bool was_used = used_.count(path) > 0;
    const toml::value* v = find(path);
    if (!was_used) used_.erase(path);
    return v;
  }

  // Every leaf of the file (tables expanded, arrays are leaves), sorted.
  std::vector<std::string> leaves()
  {
    std::vector<std::string> out;
    collect_all(root_, "", out);
    std::sort(out.begin(), out.end());
    return out;
  }

  // Every leaf that nobody read is an error: misspelt or unsupported keys never pass silently.
  void check_unused()
  {
    std::vector<std::string> unused;
    collect(root_, "", unused);
    std::sort(unused.begin(), unused.end());
    if (!unused.empty())
      fail(unused.front(), "unknown key (check the spelling; see docs/cases.md)");
  }

 private:
  static void collect_all(const toml::value& v, const std::string& prefix,
                          std::vector<std::string>& out)
  {
    if (v.is_table()) {
      for (const auto& kv : v.as_table())
        collect_all(kv.second, prefix.empty() ? kv.first : prefix + "." + kv.first, out);
      return;
    }
    out.push_back(prefix);
  }

  void collect(const toml::value& v, const std::string& prefix, std::vector<std::string>& out)
  {
    if (v.is_table() && !used_.count(prefix)) {
      for (const auto& kv : v.as_table())
        collect(kv.second, prefix.empty() ? kv.first : prefix + "." + kv.first, out);
      return;
    }
    if (!used_.count(prefix)) out.push_back(prefix);
  }

  std::string file_;
  toml::value root_;
  std::set<std::string> overrides_;
  std::set<std::string> used_;
};

// Applies one --set key.path=value: the value is a TOML literal, or else a bare string.
void apply_override(toml::value& root, const std::string& file, const std::string& assignment,
                    std::set<std::string>& keys)
{
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw CaseError(file, "--set " + assignment, "expected key.path=value");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (const std::size_t at = invalid_utf8_at(assignment); at != std::string::npos)
    throw CaseError(file, "--set " + key,
                    "character " + std::to_string(at + 1) + " of '" + key +
                        "=...' is not valid UTF-8 (an override is UTF-8 text)");
  toml::value value;
  try {
    std::istringstream in("v = " + text);
    value = toml::parse(in, "--set").as_table().at("v");
  } catch (const std::exception&) {
    value = toml::value(text);
  }
  toml::value* t = &root;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) throw CaseError(file, "--set " + key, "empty key component");
    if (!t->is_table()) throw CaseError(file, "--set " + key, "parent is not a table");
    auto& tab = t->as_table();
    if (dot == std::string::npos) {
      tab[part] = value;
      break;
    }
    if (!tab.count(part)) tab[part] = toml::table{};
    t = &tab[part];
    start = dot + 1;
  }
  keys.insert(key);
}

// Which experiment kinds use which keys: one table, checked before anything else is read, so that a
// key of another kind is refused with the kinds that use it (never ignored, never "unknown"). A
// key is looked up exactly, else by its block (`bed` covers `bed.*`); keys in no entry (species,
// interaction, particles, wall, output, random, the rest of domain and time) are used by every
// kind. `liquid`: used only with fluid.enabled = true (collision and packing may also be dry; the
// other kinds need the liquid, which check_media demands).
constexpr unsigned kind_bit(ExperimentKind k) { return 1u << static_cast<unsigned>(k); }
constexpr unsigned kCollision = kind_bit(ExperimentKind::Collision);
constexpr unsigned kSettling = kind_bit(ExperimentKind::Settling);
constexpr unsigned kPacking = kind_bit(ExperimentKind::Packing);
constexpr unsigned kFixedBed = kind_bit(ExperimentKind::FixedBed);
constexpr unsigned kConsolidation = kind_bit(ExperimentKind::Consolidation);
constexpr unsigned kSuspension = kind_bit(ExperimentKind::Suspension);
constexpr unsigned kAllKinds =
    kCollision | kSettling | kPacking | kFixedBed | kConsolidation | kSuspension;
constexpr unsigned kPours =
    kPacking | kFixedBed | kConsolidation;  // a dry pour (fixed_bed: packing)
struct KeyUse {
  const char* key;  // a key, or a block
  unsigned kinds;
  bool liquid;
};
constexpr KeyUse kKeyUses[] = {
    {"experiment.kind", kAllKinds, false},
    {"experiment.target", kCollision, false},
    {"experiment.impact_velocity", kCollision, false},
    {"experiment.impact_angle", kCollision, false},
    {"experiment.initial_gap", kCollision, false},
    {"experiment.release_height", kCollision | kSettling, false},
    {"experiment.tilt", kSettling, false},
    {"experiment.settle_velocity", kPours, false},
    {"experiment.settle_rotation", kPours, false},
    {"experiment.check_interval", kPours, false},
    {"experiment.min_time", kPours, false},
    {"experiment.min_flow_time", kConsolidation, false},
    {"experiment.flow_ramp_time", kConsolidation, false},
    {"experiment.steady_tolerance", kFixedBed | kConsolidation, false},
    {"bed", kFixedBed, false},
    {"insertion", kPours | kSuspension, false},
    {"fluid.enabled", kAllKinds, false},
    {"fluid", kAllKinds, true},
    {"drag", kAllKinds, true},
    {"lubrication.enabled", kAllKinds, false},  // true in a dry run: check_media says why not
    {"lubrication", kAllKinds, true},
    {"time.fluid_dt", kAllKinds, true},
    {"domain.cell_size", kAllKinds, true},
};

const KeyUse* key_use(const std::string& key)
{
  for (const auto& u : kKeyUses)
    if (key == u.key) return &u;
  const KeyUse* best = nullptr;
  for (const auto& u : kKeyUses) {
    const std::string block = std::string(u.key) + ".";
    if (key.compare(0, block.size(), block) == 0 &&
        (!best || std::string(best->key).size() < std::string(u.key).size()))
      best = &u;
  }
  return best;
}

std::string kind_list(unsigned kinds)
{
  std::string s;
  for (const auto& k : kKinds)
    if (kinds & kind_bit(k.value)) s += (s.empty() ? "" : ", ") + std::string(k.name);
  return s;
}

// Refuses every key of the file that the case's kind (or its dry medium) does not use.
void check_key_kinds(Reader& r, ExperimentKind kind)
{
  const toml::value* f = r.peek("fluid.enabled");
  const bool liquid = f && f->is_boolean() && f->as_boolean();
  const bool may_be_dry = kind == ExperimentKind::Collision || kind == ExperimentKind::Packing;
  for (const auto& key : r.leaves()) {
    const KeyUse* u = key_use(key);
    if (!u) continue;
    if (!(u->kinds & kind_bit(kind))) {
      const bool one = (u->kinds & (u->kinds - 1)) == 0;
      r.fail(key, "is used by experiment kind" + std::string(one ? " " : "s ") +
                      kind_list(u->kinds) + ", not by " + name_of(kind) +
                      " (docs/cases.md); remove it");
    }
    if (u->liquid && !liquid && may_be_dry && (!f || f->is_boolean()))  // else: its type error
      r.fail(key,
             "is used only in a liquid (fluid.enabled = true: collision and packing in a "
             "liquid, settling, fixed_bed, consolidation, suspension), not by a dry " +
                 std::string(name_of(kind)) + " case; remove it or set fluid.enabled = true");
  }
}

InteractionSpec read_interaction(Reader& r, const std::string& prefix, const InteractionSpec& def)
{
  InteractionSpec s;
  s.restitution = r.in_range(prefix + ".restitution", def.restitution, 0.0, 1.0, true);
  s.sliding_friction = r.nonnegative(prefix + ".sliding_friction", def.sliding_friction);
  s.rolling_friction = r.nonnegative(prefix + ".rolling_friction", def.rolling_friction);
  s.work_of_adhesion = r.nonnegative(prefix + ".work_of_adhesion", def.work_of_adhesion);
  s.adhesive_load = r.choice(prefix + ".adhesive_load", def.adhesive_load, kAdhesiveLoads);
  s.restitution_model =
      r.choice(prefix + ".restitution_model", def.restitution_model, kRestitutionModels);
  // The impact speed of Eq. 3.1 for the constant equivalent restitution of Eq. 3.7 (sec. 4.3.3.3);
  // 0: the particle's terminal velocity in the case's liquid (Turton-Clark, Eq. 3.4).
  s.stokes_impact_velocity =
      r.nonnegative(prefix + ".stokes_impact_velocity", def.stokes_impact_velocity);
  if (r.has(prefix + ".stokes_impact_velocity") && s.restitution_model != RestitutionModel::Stokes)
    r.fail(prefix + ".stokes_impact_velocity",
           "only used by restitution_model = \"stokes\" (model is \"" +
               std::string(name_of(s.restitution_model)) + "\")");
  return s;
}

}  // namespace

const char* name_of(ExperimentKind k) { return lookup_name(kKinds, k); }
const char* name_of(RestitutionModel m) { return lookup_name(kRestitutionModels, m); }
const char* name_of(AdhesiveLoad a) { return lookup_name(kAdhesiveLoads, a); }
const char* name_of(FluidBoundary b) { return lookup_name(kFluidBoundaries, b); }
const char* name_of(VoidFractionMethod m) { return lookup_name(kVoidFractionMethods, m); }
const char* name_of(CollisionTarget t) { return lookup_name(kTargets, t); }
const char* name_of(BedSource s) { return lookup_name(kBedSources, s); }
const char* name_of(DragLaw d) { return lookup_name(kDragLaws, d); }
const char* name_of(Preconditioner p) { return lookup_name(kPreconditioners, p); }

std::optional<ExperimentKind> experiment_kind(const std::string& name)
{
  for (const auto& e : kKinds)
    if (name == e.name) return e.value;
  return std::nullopt;
}

int species_index(const Case& c, const std::string& name)
{
  for (std::size_t i = 0; i < c.species.size(); ++i)
    if (c.species[i].name == name) return static_cast<int>(i);
  return -1;
}

// Boundary settings and the fluid grid (Table 4.1; issue 3 bad input). Throws CaseError.
void check_fluid(Case& c, const std::string& file)
{
  if (!c.domain.periodic[0] || !c.domain.periodic[1])
    throw CaseError(file, "domain.periodic",
                    "the fluid phase needs periodic x and y (Table 4.1, vertical sides)");
  const bool suspension = c.kind == ExperimentKind::Suspension;
  if (c.domain.periodic[2] != suspension)
    throw CaseError(
        file, "domain.periodic",
        suspension
            ? "a suspension is periodic in x, y and z: set [true, true, true]"
            : "z must not be periodic with the fluid phase (Table 4.1: top and bottom boundaries)");
  if (suspension) {
    c.fluid.boundary = FluidBoundary::Periodic;
    if (c.fluid.inlet_velocity != 0.0)
      throw CaseError(file, "fluid.inlet_velocity",
                      "a periodic suspension has no inlet; set it to 0");
  }
  if (c.fluid.boundary == FluidBoundary::Sedimentation && c.fluid.inlet_velocity != 0.0)
    throw CaseError(file, "fluid.inlet_velocity",
                    "is " + fmt(c.fluid.inlet_velocity) +
                        " m/s but fluid.boundary = \"sedimentation\" has "
                        "no inlet (top outlet, bottom wall); use \"consolidation\" or set it to 0");
  if (c.fluid.boundary == FluidBoundary::Consolidation && !(c.fluid.inlet_velocity > 0.0))
    throw CaseError(file, "fluid.inlet_velocity",
                    "must be > 0 with fluid.boundary = \"consolidation\" (the superficial velocity "
                    "entering at the top, m/s)");
  if ((c.kind == ExperimentKind::FixedBed || c.kind == ExperimentKind::Consolidation) &&
      c.fluid.boundary != FluidBoundary::Consolidation)
    throw CaseError(file, "fluid.boundary",
                    "a " + std::string(name_of(c.kind)) +
                        " case pushes fluid through the bed: it needs \"consolidation\"");
  // Grid: domain.cell_size must divide every extent; default about 3 d_p (sec. 4.3.1).
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  for (int d = 0; d < 3; ++d) {
    int n;
    if (c.domain.cell_size > 0.0) {
      const double ratio = c.domain.size[d] / c.domain.cell_size;
      n = static_cast<int>(std::lround(ratio));
      if (n < 1 || std::fabs(ratio - n) > 1e-6 * ratio)
        throw CaseError(file, "domain.cell_size",
                        fmt(c.domain.cell_size) + " m does not divide domain.size[" +
                            std::to_string(d) + "] = " + fmt(c.domain.size[d]) + " m (ratio " +
                            fmt(ratio) + ")");
    } else {
      n = std::max(1, static_cast<int>(std::lround(c.domain.size[d] / (3.0 * dmax))));
    }
    c.fluid.cells[d] = n;
    c.fluid.h[d] = c.domain.size[d] / n;
  }
  if (c.fluid.cells[2] < 2)
    throw CaseError(file, "domain.cell_size", "the fluid grid needs at least 2 cells along z");
  const long long cells = 1LL * c.fluid.cells[0] * c.fluid.cells[1] * c.fluid.cells[2];
  if (cells > 400000000LL)
    throw CaseError(file, "domain.cell_size",
                    "gives " + std::to_string(cells) + " fluid cells (limit 4e8)");
}

namespace {

// [domain]. Returns whether lengths are given in diameters (domain.units).
bool read_domain(Reader& r, Case& c)
{
  bool return_in_diameters = false;
  // [domain]
  c.domain.size = r.vec3("domain.size", c.domain.size);
  for (int d = 0; d < 3; ++d)
    if (!(c.domain.size[d] > 0.0)) r.fail("domain.size", "every extent must be > 0");
  c.domain.periodic = r.bool3("domain.periodic", c.domain.periodic);
  c.domain.cell_size = r.nonnegative("domain.cell_size", 0.0);
  // domain.units = "diameters": domain.size, domain.cell_size and the insertion region are given in
  // multiples of the largest particle diameter, so that one case scales with the particle size (a
  // calibration dataset whose rows change the diameter).
  return_in_diameters = r.string("domain.units", "m", {"m", "diameters"}) == "diameters";
  c.domain.gravity = r.vec3("domain.gravity", c.domain.gravity);
  c.domain.bottom_wall = r.boolean("domain.bottom_wall", !c.domain.periodic[2]);
  c.domain.top_wall = r.boolean("domain.top_wall", !c.domain.periodic[2]);
  if (c.domain.periodic[2] && (c.domain.bottom_wall || c.domain.top_wall))
    r.fail("domain.periodic", "z is periodic but a bottom/top wall is enabled");

  return return_in_diameters;
}

// [time] and [fluid].
void read_time_and_fluid(Reader& r, Case& c)
{
  // [time]
  c.time.dt = r.positive("time.dt", c.time.dt);
  c.time.end = r.positive("time.end", c.time.end);
  c.time.fluid_dt = r.nonnegative("time.fluid_dt", 0.0);
  c.time.max_velocity = r.nonnegative("time.max_velocity", 0.0);

  // [fluid]
  c.fluid.enabled = r.boolean("fluid.enabled", false);
  c.fluid.density = r.positive("fluid.density", c.fluid.density);
  c.fluid.viscosity = r.positive("fluid.viscosity", c.fluid.viscosity);
  c.fluid.inlet_velocity = r.number("fluid.inlet_velocity", 0.0);
  const bool fixed_bed = c.kind == ExperimentKind::FixedBed;
  const bool through_flow = fixed_bed || c.kind == ExperimentKind::Consolidation;
  // "periodic" is not a choice: a suspension gets it (check_fluid).
  c.fluid.boundary = r.choice(
      "fluid.boundary", through_flow ? FluidBoundary::Consolidation : FluidBoundary::Sedimentation,
      kFluidBoundaries, 2);
  c.fluid.preconditioner =
      r.choice("fluid.preconditioner", c.fluid.preconditioner, kPreconditioners);
  c.fluid.cg_tolerance = r.in_range("fluid.cg_tolerance", c.fluid.cg_tolerance, 0.0, 1.0, true);
  c.fluid.cg_max_iterations = r.integer("fluid.cg_max_iterations", c.fluid.cg_max_iterations);
  if (c.fluid.cg_max_iterations < 1) r.fail("fluid.cg_max_iterations", "must be >= 1");
  c.fluid.upwind = r.in_range("fluid.upwind", c.fluid.upwind, 0.0, 1.0, false);
  c.fluid.courant = r.in_range("fluid.courant", c.fluid.courant, 0.0, 1.0, true);
  // A frozen bed keeps the reference's nearest-cell points (more accurate bed averages, Table 4.3);
  // moving particles need the linear points (no d eps/dt jumps; docs/physics.md).
  c.fluid.void_fraction =
      r.choice("fluid.void_fraction",
               fixed_bed ? VoidFractionMethod::Divided : VoidFractionMethod::DividedLinear,
               kVoidFractionMethods);
}

// [species.NAME] shape = { spheres = [[x, y, z, r], ...] } or { sub_diameter, center_distance }
// (two equal sub-spheres on the x axis): a multisphere clump (sec. 2.4.3). Every sub-sphere has a
// positive radius and the clump is one connected body; its volume-equivalent diameter becomes
// the species' diameter.
void read_shape(Reader& r, const std::string& p, SpeciesSpec& s)
{
  const std::string sk = p + ".shape";
  if (!r.is_table(sk))
    r.fail(sk,
           "expected a table: { spheres = [[x, y, z, r], ...] } or "
           "{ sub_diameter = D, center_distance = L }");
  if (r.has(p + ".diameter"))
    r.fail(p + ".diameter",
           "not used with a shape: the volume-equivalent diameter is computed "
           "from the sub-spheres; remove it");
  const bool listed = r.has(sk + ".spheres");
  const bool short_form = r.has(sk + ".sub_diameter") || r.has(sk + ".center_distance");
  if (listed == short_form)
    r.fail(sk, "give either spheres = [[x, y, z, r], ...] or sub_diameter and center_distance");
  if (short_form) {
    if (!r.has(sk + ".sub_diameter")) r.fail(sk + ".sub_diameter", "missing");
    if (!r.has(sk + ".center_distance")) r.fail(sk + ".center_distance", "missing");
    const double d = r.positive(sk + ".sub_diameter", 0.0);
    const double l = r.nonnegative(sk + ".center_distance", 0.0);
    if (!(l < d))
      r.fail(sk + ".center_distance", "must be below sub_diameter (got " + fmt(l) + " >= " +
                                          fmt(d) + "): the two sub-spheres would not touch");
    s.spheres = {{-0.5 * l, 0.0, 0.0, 0.5 * d}, {0.5 * l, 0.0, 0.0, 0.5 * d}};
  } else {
    const std::string key = sk + ".spheres";
    const toml::value* v = r.find(key);
    if (!v->is_array() || v->as_array().empty())
      r.fail(key, "expected a non-empty array of [x, y, z, r] (m)");
    const auto& a = v->as_array();
    for (std::size_t k = 0; k < a.size(); ++k) {
      const std::string at = "sub-sphere " + std::to_string(k + 1);
      if (!a[k].is_array() || a[k].as_array().size() != 4)
        r.fail(key, at + ": expected [x, y, z, r] (4 numbers)");
      std::array<double, 4> e{};
      for (int q = 0; q < 4; ++q) {
        const toml::value& x = a[k].as_array()[q];
        if (!(x.is_floating() || x.is_integer()))
          r.fail(key, at + ": expected numbers, got " + type_name(x));
        e[q] = x.is_integer() ? static_cast<double>(x.as_integer()) : x.as_floating();
        if (!std::isfinite(e[q])) r.fail(key, at + ": must be finite numbers");
      }
      if (!(e[3] > 0.0)) r.fail(key, at + ": the radius must be positive (got " + fmt(e[3]) + ")");
      s.spheres.push_back(e);
    }
  }
  std::vector<SubSphere> sub;
  for (const auto& e : s.spheres) sub.push_back({e[0], e[1], e[2], e[3]});
  if (const int k = disconnected_sphere(sub); k >= 0)
    r.fail(sk + ".spheres",
           "sub-sphere " + std::to_string(k + 1) +
               " is disconnected: no chain of overlapping sub-spheres joins it to sub-sphere 1 "
               "(a clump is one rigid body)");
  s.diameter = clump_properties(sub, s.density).volume_diameter;
}

// Multisphere species in a liquid need drag.model = "lu_wei_wei" (Eqs. 2.17-2.31, with the body's
// orientation): every other law here (Beetstra and the others) is a law for spheres, and so are
// the options named below. (Which experiments insert clumps: host/run.cpp.)
void check_clumps(Reader& r, const Case& c)
{
  const bool lww = c.drag.model == DragLaw::LuWeiWei;
  if (lww && c.kind == ExperimentKind::FixedBed)
    r.fail("drag.model",
           "lu_wei_wei (the particles' drag) is not a fixed_bed closure in this build "
           "(its cells take beetstra, ergun, ergun_fand, di_felice or gidaspow)");
  for (const auto& sp : c.species) {
    if (!sp.clump() || !c.fluid.enabled) continue;
    const std::string key = "species." + sp.name + ".shape";
    if (!lww)
      r.fail("drag.model", std::string("is ") + name_of(c.drag.model) +
                               ", a sphere drag; the multisphere species '" + sp.name +
                               "' needs the Lu-Wei-Wei drag (drag.model = \"lu_wei_wei\")");
    for (const char* k :
         {"drag.viscous_coefficient", "drag.inertial_coefficient", "drag.voidage_exponent",
          "drag.column_diameter", "drag.wall_exponent", "drag.self_induced", "drag.polydisperse"})
      if (r.has(k))
        r.fail(k,
               "is an option of the sphere drag laws (Beetstra and the others), not of the "
               "Lu-Wei-Wei drag that the multisphere species '" +
                   sp.name + "' takes");
    if (sp.spheres.size() > static_cast<std::size_t>(lww::kMaxDiscs))
      r.fail(key, "has " + std::to_string(sp.spheres.size()) +
                      " sub-spheres; the Lu-Wei-Wei drag's projected area takes at most " +
                      std::to_string(lww::kMaxDiscs));
  }
}

// [species.NAME] (and [particles]); scales the domain when lengths are in diameters.
void read_species(Reader& r, Case& c, bool in_diameters)
{
  // [species.NAME]
  const auto names = r.table_keys("species");
  if (names.empty()) r.fail("species", "no species defined (add a [species.particle] table)");
  for (const auto& nm : names) {
    const std::string p = "species." + nm;
    SpeciesSpec s;
    s.name = nm;
    s.density = r.positive(p + ".density", s.density);
    if (r.has(p + ".shape")) {
      read_shape(r, p, s);
    } else {
      if (!r.has(p + ".diameter")) r.fail(p + ".diameter", "missing");
      s.diameter = r.positive(p + ".diameter", 0.0);
    }
    s.youngs_modulus = r.positive(p + ".youngs_modulus", s.youngs_modulus);
    s.poisson_ratio = r.in_range(p + ".poisson_ratio", s.poisson_ratio, 0.0, 0.5, false);
    if (s.poisson_ratio >= 0.5) r.fail(p + ".poisson_ratio", "must be < 0.5");
    const bool has_count = r.has(p + ".count"), has_mass = r.has(p + ".mass"),
               has_frac = r.has(p + ".mass_fraction");
    if (int(has_count) + int(has_mass) + int(has_frac) != 1)
      r.fail(p, "give exactly one of count, mass, mass_fraction");
    if (has_count) {
      s.count = r.integer(p + ".count", 0);
      if (s.count < 0) r.fail(p + ".count", "must be >= 0");
    }
    if (has_mass) s.mass = r.positive(p + ".mass", 0.0);
    if (has_frac) s.mass_fraction = r.in_range(p + ".mass_fraction", 0.0, 0.0, 1.0, false);
    c.species.push_back(s);
  }
  if (in_diameters) {
    double dmax = 0.0;
    for (const auto& sp : c.species) dmax = std::max(dmax, sp.diameter);
    for (double& x : c.domain.size) x *= dmax;
    c.domain.cell_size *= dmax;
  }
  // Bigger particles first (sec. 4.2.2: big ones are inserted first).
  std::stable_sort(
      c.species.begin(), c.species.end(),
      [](const SpeciesSpec& a, const SpeciesSpec& b) { return a.diameter > b.diameter; });
  if (static_cast<int>(c.species.size()) + 1 > 8)
    r.fail("species", "at most 7 species are supported");
  c.particles.total_mass = r.number("particles.total_mass", -1.0);
  if (r.has("particles.total_mass") && !(c.particles.total_mass > 0.0))
    r.fail("particles.total_mass", "must be a positive number");
  bool any_frac = false;
  double frac_sum = 0.0;
  for (const auto& s : c.species)
    if (s.mass_fraction >= 0.0) {
      any_frac = true;
      frac_sum += s.mass_fraction;
    }
  if (any_frac && c.particles.total_mass <= 0.0)
    r.fail("particles.total_mass", "missing: species use mass_fraction");
  if (any_frac && std::fabs(frac_sum - 1.0) > 1e-9)
    r.fail("species", "mass_fraction values must add up to 1 (sum = " + fmt(frac_sum) + ")");
  c.particles.contact_capacity = static_cast<int>(r.integer("particles.contact_capacity", 16));
  if (c.particles.contact_capacity < 1 || c.particles.contact_capacity > 256)
    r.fail("particles.contact_capacity", "must lie in [1, 256]");
  c.particles.skin = r.positive("particles.skin", c.particles.skin);
}

// [wall] material, [interaction] defaults and [interaction.A-B] overrides. Returns the table each
// pair's restitution_model / stokes_impact_velocity came from (for the messages of check_media).
std::map<std::pair<int, int>, std::string> read_interactions(Reader& r, Case& c)
{
  // [wall] material
  c.wall.youngs_modulus = r.positive("wall.youngs_modulus", c.species.front().youngs_modulus);
  c.wall.poisson_ratio =
      r.in_range("wall.poisson_ratio", c.species.front().poisson_ratio, 0.0, 0.5, false);
  if (c.wall.poisson_ratio >= 0.5) r.fail("wall.poisson_ratio", "must be < 0.5");

  // [interaction] defaults and [interaction.A-B] overrides
  c.interaction = read_interaction(r, "interaction", InteractionSpec{});
  // The table each pair's restitution_model = "stokes" comes from (for the checks below).
  std::map<std::pair<int, int>, std::string> interaction_key;
  for (const auto& key : r.table_keys("interaction")) {
    if (!r.is_table("interaction." + key)) continue;  // scalars: read above, or unknown
    const auto dash = key.find('-');
    const std::string a = dash == std::string::npos ? key : key.substr(0, dash);
    const std::string b = dash == std::string::npos ? "" : key.substr(dash + 1);
    const int ia = species_index(c, a);
    const int ib = b == "wall" ? static_cast<int>(c.species.size()) : species_index(c, b);
    if (ia < 0 || ib < 0)
      r.fail("interaction." + key,
             "expected a pair 'A-B' of species names (B may be 'wall'); unknown species");
    const InteractionSpec s = read_interaction(r, "interaction." + key, c.interaction);
    c.pair_interaction[{std::min(ia, ib), std::max(ia, ib)}] = s;
    if (r.has("interaction." + key + ".restitution_model") ||
        r.has("interaction." + key + ".stokes_impact_velocity"))
      interaction_key[{std::min(ia, ib), std::max(ia, ib)}] = "interaction." + key;
  }

  return interaction_key;
}

// [lubrication] and [drag].
void read_lubrication_and_drag(Reader& r, Case& c)
{
  // [lubrication], [drag]
  c.lubrication.enabled = r.boolean("lubrication.enabled", false);
  c.lubrication.cutoff = r.positive("lubrication.cutoff", c.lubrication.cutoff);
  c.lubrication.roughness = r.nonnegative("lubrication.roughness", c.lubrication.roughness);
  c.lubrication.amplification = r.boolean("lubrication.amplification", true);
  c.drag.model = r.choice("drag.model", c.drag.model, kDragLaws);
  c.drag.ergun_viscous = r.positive("drag.viscous_coefficient", c.drag.ergun_viscous);
  c.drag.ergun_inertial = r.positive("drag.inertial_coefficient", c.drag.ergun_inertial);
  if ((r.has("drag.viscous_coefficient") || r.has("drag.inertial_coefficient")) &&
      c.drag.model != DragLaw::Ergun)
    r.fail(r.has("drag.viscous_coefficient") ? "drag.viscous_coefficient"
                                             : "drag.inertial_coefficient",
           "only used by drag.model = \"ergun\" (model is \"" + std::string(name_of(c.drag.model)) +
               "\")");
  // Beetstra's poly-disperse factor (drag::beetstra; docs/physics.md, "Drag closures").
  c.drag.polydisperse = r.choice("drag.polydisperse", c.drag.polydisperse, kPolyFactors);
  if (r.has("drag.polydisperse") && c.drag.model != DragLaw::Beetstra)
    r.fail("drag.polydisperse", "only used by drag.model = \"beetstra\" (model is \"" +
                                    std::string(name_of(c.drag.model)) + "\")");
  // Wall hindrance of a bounded column (drag::wall_factor) and Di Felice's voidage exponent.
  c.drag.column_diameter = r.nonnegative("drag.column_diameter", c.drag.column_diameter);
  c.drag.wall_exponent = r.positive("drag.wall_exponent", c.drag.wall_exponent);
  if (r.has("drag.wall_exponent") && !(c.drag.column_diameter > 0.0))
    r.fail("drag.wall_exponent",
           "needs drag.column_diameter > 0 (the bounded column it describes)");
  c.drag.voidage_exponent =
      r.has("drag.voidage_exponent") ? r.positive("drag.voidage_exponent", 1.0) : 0.0;
  // The liquid a particle's own drag sets moving in its cells, removed from what it samples, and
  // its own volume from its law's eps (kernels::correct_self_induced; vanishes above 1 % solid
  // besides the particle itself).
  c.drag.self_induced = r.boolean("drag.self_induced", c.drag.self_induced);
  for (const auto& sp : c.species)
    if (c.drag.column_diameter > 0.0 && !(c.drag.column_diameter > sp.diameter))
      r.fail("drag.column_diameter",
             "must exceed the particle diameter of species '" + sp.name + "'");
  if (r.has("drag.voidage_exponent") && c.drag.model != DragLaw::DiFelice)
    r.fail("drag.voidage_exponent",
           "replaces Di Felice's chi: only used by drag.model = \"di_felice\"");
}

// [experiment], [bed], [output], [random], [insertion].
void read_experiment(Reader& r, Case& c, bool in_diameters)
{
  const bool fixed_bed = c.kind == ExperimentKind::FixedBed;
  // [experiment] consolidation: steady once the bed is at rest and dp/H changes by less than this
  // (relative) between two checks (moving particles keep the void fraction jittering).
  if (c.kind == ExperimentKind::Consolidation) {
    c.experiment.steady_tolerance = r.positive("experiment.steady_tolerance", 1e-3);
    c.experiment.min_flow_time = r.positive("experiment.min_flow_time", c.experiment.min_flow_time);
    c.experiment.flow_ramp_time =
        r.nonnegative("experiment.flow_ramp_time", c.experiment.flow_ramp_time);
  }

  // [bed] (fixed_bed with a prescribed void fraction)
  if (fixed_bed) c.bed.source = r.choice("bed.source", c.bed.source, kBedSources);
  if (fixed_bed && c.bed.source == BedSource::Packing) {
    c.experiment.steady_tolerance =
        r.positive("experiment.steady_tolerance", c.experiment.steady_tolerance);
    if (r.has("bed.void_fraction") || r.has("bed.height"))
      r.fail(r.has("bed.void_fraction") ? "bed.void_fraction" : "bed.height",
             "is set by the DEM-poured bed with bed.source = \"packing\"; remove it");
  } else if (fixed_bed) {
    if (!r.has("bed.void_fraction"))
      r.fail("bed.void_fraction", "missing (the bed's uniform void fraction)");
    c.bed.void_fraction = r.in_range("bed.void_fraction", 0.0, 0.0, 1.0, false);
    if (!(c.bed.void_fraction > 0.2 && c.bed.void_fraction < 1.0))
      r.fail("bed.void_fraction", "must lie in (0.2, 1)");
    c.bed.height = r.positive("bed.height", c.domain.size[2]);
    if (c.bed.height > c.domain.size[2] * (1 + 1e-12))
      r.fail("bed.height", "exceeds the domain height " + fmt(c.domain.size[2]) + " m");
    c.experiment.steady_tolerance =
        r.positive("experiment.steady_tolerance", c.experiment.steady_tolerance);
  }

  // [output], [random]
  c.output.snapshot_interval = r.positive("output.snapshot_interval", c.output.snapshot_interval);
  c.output.checkpoint_interval =
      r.positive("output.checkpoint_interval", c.output.checkpoint_interval);
  c.output.series_interval = r.nonnegative("output.series_interval", 0.0);
  c.seed = r.integer("random.seed", 1);
  if (c.seed < 1) r.fail("random.seed", "must be >= 1 (Park-Miller generator)");

  // [insertion]
  if (r.has("insertion.region_min") || r.has("insertion.region_max")) {
    c.insertion.region_set = true;
    c.insertion.min = r.vec3("insertion.region_min", {0.0, 0.0, 0.0});
    c.insertion.max = r.vec3("insertion.region_max", c.domain.size);
    if (in_diameters) {
      double dmax = 0.0;
      for (const auto& sp : c.species) dmax = std::max(dmax, sp.diameter);
      for (int d = 0; d < 3; ++d) {
        c.insertion.min[d] *= dmax;
        if (r.has("insertion.region_max")) c.insertion.max[d] *= dmax;
      }
    }
    for (int d = 0; d < 3; ++d)
      if (!(c.insertion.max[d] > c.insertion.min[d]) || c.insertion.min[d] < 0.0 ||
          c.insertion.max[d] > c.domain.size[d] * (1 + 1e-12))
        r.fail("insertion.region_max", "the region must be non-empty and inside domain.size");
  }

  // [experiment]
  c.experiment.target = r.choice("experiment.target", c.experiment.target, kTargets);
  c.experiment.impact_velocity =
      r.nonnegative("experiment.impact_velocity", c.experiment.impact_velocity);
  c.experiment.impact_angle = r.in_range("experiment.impact_angle", 0.0, 0.0, 89.9, false);
  c.experiment.initial_gap = r.positive("experiment.initial_gap", c.experiment.initial_gap);
  c.experiment.release_height = r.nonnegative("experiment.release_height", 0.0);
  c.experiment.tilt = r.in_range("experiment.tilt", c.experiment.tilt, 0.0, 90.0, false);
  c.experiment.settle_velocity =
      r.positive("experiment.settle_velocity", c.experiment.settle_velocity);
  c.experiment.settle_rotation =
      r.boolean("experiment.settle_rotation", c.experiment.settle_rotation);
  c.experiment.check_interval =
      r.positive("experiment.check_interval", c.experiment.check_interval);
  c.experiment.min_time = r.number("experiment.min_time", -1.0);
  if (c.kind == ExperimentKind::Collision && c.experiment.impact_velocity <= 0.0 &&
      c.experiment.release_height <= 0.0)
    r.fail("experiment.impact_velocity", "must be > 0, or give experiment.release_height > 0");
}

// A periodic extent must hold two interaction ranges: the neighbour search takes the minimum image
// of a centre difference (kernels/geometry.hpp), which is the only interacting image only when the
// range d_max + skin is at most half the extent. Narrower, a pair touches through two images at once
// or a particle through none (a 200 um wide box of 250 um spheres packs to a void fraction of 0.22).
// The skin is the DEM's (host/simulation.cpp setup_dem): particles.skin x d_max, plus half the
// lubrication range x d_max in a lubricated liquid.
void check_periodic_extents(Reader& r, const Case& c)
{
  double dmax = 0.0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  double skin = c.particles.skin * dmax;
  if (c.lubrication.enabled) skin += lubrication::kDefaultRange * 0.5 * dmax;
  const double need = 2.0 * (dmax + skin);
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d)
    if (c.domain.periodic[d] && c.domain.size[d] < need)
      r.fail("domain.size",
             std::string("the periodic ") + axis[d] + " extent " + fmt(c.domain.size[d]) +
                 " m is below the minimum 2 (d_max + skin) = " + fmt(need) +
                 " m (d_max = " + fmt(dmax) + " m, skin = " + fmt(skin) +
                 " m): the minimum image would miss or double contacts; enlarge it, or make the "
                 "axis non-periodic in domain.periodic");
}

// What the fluid kinds, lubrication and the Stokes restitution need of the rest of the case.
void check_media(Reader& r, Case& c,
                 const std::map<std::pair<int, int>, std::string>& interaction_key)
{
  const std::string& file = c.file;
  const bool fixed_bed = c.kind == ExperimentKind::FixedBed;
  if (c.kind == ExperimentKind::Consolidation && !c.fluid.enabled)
    throw CaseError(file, "fluid.enabled", "a consolidation case needs fluid.enabled = true");
  if (c.kind == ExperimentKind::Suspension && !c.fluid.enabled)
    throw CaseError(file, "fluid.enabled", "a suspension case needs fluid.enabled = true");
  if (c.kind == ExperimentKind::Settling && !c.fluid.enabled)
    throw CaseError(file, "fluid.enabled", "a settling case needs fluid.enabled = true");
  if (c.lubrication.enabled && !c.fluid.enabled)
    throw CaseError(file, "lubrication.enabled",
                    "lubrication acts in a liquid: it needs fluid.enabled = true");
  // restitution_model = "stokes": the constant equivalent restitution of Eq. 3.7 (sec. 4.3.3.3), the
  // cheaper alternative to the lubrication force, for collisions in the case's liquid.
  const int ns = static_cast<int>(c.species.size());
  for (int a = 0; a < ns; ++a)
    for (int b = a; b <= ns; ++b) {
      auto it = c.pair_interaction.find({a, b});
      const InteractionSpec& s = it == c.pair_interaction.end() ? c.interaction : it->second;
      if (s.restitution_model != RestitutionModel::Stokes) continue;
      auto k = interaction_key.find({a, b});
      const std::string prefix = k == interaction_key.end() ? "interaction" : k->second;
      if (!c.fluid.enabled)
        r.fail(prefix + ".restitution_model",
               "'stokes' (Eq. 3.7) is the restitution of an impact in a liquid: it needs "
               "fluid.enabled = true; use 'constant' in dry runs");
      if (c.lubrication.enabled)
        r.fail(prefix + ".restitution_model",
               "'stokes' (Eq. 3.7) and lubrication.enabled = true are alternatives (sec. 4.3.3.3): "
               "the lubrication force already damps the impact; disable one of them");
      if (s.stokes_impact_velocity > 0.0) continue;
      const double g = std::sqrt(c.domain.gravity[0] * c.domain.gravity[0] +
                                 c.domain.gravity[1] * c.domain.gravity[1] +
                                 c.domain.gravity[2] * c.domain.gravity[2]);
      for (int m : {a, b})
        if (m < ns && !(c.species[m].density > c.fluid.density && g > 0.0))
          r.fail(
              prefix + ".stokes_impact_velocity",
              "not given, and species '" + c.species[m].name +
                  "' does not settle in the liquid "
                  "(density <= fluid.density or no gravity): its terminal velocity (Eq. 3.4) cannot "
                  "stand for the impact speed of Eq. 3.1; give the impact speed [m/s]");
    }
  if (fixed_bed && !c.fluid.enabled)
    throw CaseError(file, "fluid.enabled", "a fixed_bed case needs fluid.enabled = true");
  if (c.fluid.enabled) check_fluid(c, file);
}

}  // namespace

Case load_case(const std::string& file, const std::vector<std::string>& sets)
{
  if (!std::filesystem::is_regular_file(file))
    throw CaseError(file, "", "cannot read the case file (no such file)");
  std::ifstream probe(file);
  if (!probe) throw CaseError(file, "", "cannot read the case file (permission denied?)");
  std::stringstream text;
  text << probe.rdbuf();
  const std::string s = text.str();
  // toml11 must not see invalid UTF-8 (utf8.hpp).
  if (const std::size_t at = invalid_utf8_at(s); at != std::string::npos)
    throw CaseError(file, "", utf8_error_where(s, at) + " (a case file is UTF-8 text)");
  toml::value root;
  try {
    std::istringstream in(s);
    root = toml::parse(in, file);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw CaseError(file, "", "not valid TOML: " + msg);
  }
  std::set<std::string> override_keys;
  for (const auto& s : sets) apply_override(root, file, s, override_keys);

  Reader r(file, root, override_keys);
  Case c;
  c.file = file;
  c.name = std::filesystem::path(file).stem().string();
  c.overrides.assign(override_keys.begin(), override_keys.end());

  if (!r.has("experiment.kind"))
    r.fail("experiment.kind",
           "missing (one of collision, settling, packing, fixed_bed, consolidation, suspension)");
  c.kind = r.choice("experiment.kind", ExperimentKind::Packing, kKinds);
  check_key_kinds(r, c.kind);
  const bool in_diameters = read_domain(r, c);
  read_time_and_fluid(r, c);
  read_species(r, c, in_diameters);
  const auto interaction_key = read_interactions(r, c);
  read_lubrication_and_drag(r, c);
  read_experiment(r, c, in_diameters);
  r.check_unused();
  check_media(r, c, interaction_key);
  check_clumps(r, c);
  check_periodic_extents(r, c);
  return c;
}

}  // namespace cakeflow
