// host/calibrate_data.cpp -- the dataset contract of `cakeflow calibrate` (issue 5): FILE.csv (header
// row, one measurement per row, SI units) and FILE.meta.toml ([dataset] and [columns]). Everything is
// checked before a single simulation runs; a bad file exits with code 2 naming file, key and problem.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <toml.hpp>

#include "calibrate_types.hpp"
#include "case.hpp"
#include "utf8.hpp"

#ifndef CAKEFLOW_SOURCE_DIR
#define CAKEFLOW_SOURCE_DIR "."
#endif

namespace cakeflow::calib {
namespace fs = std::filesystem;

const std::vector<double>& Dataset::column(const std::string& name) const
{
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k] == name) return values[k];
  throw CaseError(csv, name, "no such column");
}

const std::vector<std::string>& Dataset::text(const std::string& name) const
{
  for (std::size_t k = 0; k < columns.size(); ++k)
    if (columns[k] == name) return labels[k];
  throw CaseError(csv, name, "no such column");
}

namespace {

// A TOML basic string holding `s` (quotes, backslashes and control characters escaped), so a text
// cell reaches a string key unchanged whatever it contains.
std::string toml_string(const std::string& s)
{
  std::string o = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += static_cast<char>(ch);
    } else if (ch < 0x20 || ch == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", ch);
      o += b;
    } else {
      o += static_cast<char>(ch);
    }
  }
  return o + "\"";
}

}  // namespace

std::vector<std::string> Dataset::row_sets(std::size_t i) const
{
  std::vector<std::string> s;
  for (const auto& [col, key] : mapping) {
    const auto& t = text(col);
    if (!t.empty()) {
      s.push_back(key + "=" + toml_string(t[i]));
      continue;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", column(col)[i]);
    s.push_back(key + "=" + buf);
  }
  return s;
}

namespace {

constexpr char kBom[] = "\xEF\xBB\xBF";  // UTF-8 byte-order mark (Excel's "CSV UTF-8")

std::string trim(const std::string& s)
{
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  std::string t = s.substr(a, b - a + 1);
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

std::vector<std::string> split_csv(const std::string& line)
{
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') quoted = !quoted;
    if (ch == ',' && !quoted) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(trim(cur));
  return out;
}

// Physical range of a case key by its last component, SI units: a value outside is almost always a
// unit slip (um for m, g/cm^3 for kg/m^3, mPa s for Pa s, mJ/m^2 for J/m^2, % for a fraction).
struct Range {
  const char* suffix;
  double lo, hi;
  const char* unit;
};
constexpr Range kRanges[] = {
    {"diameter", 1e-7, 0.1, "m"},
    {"column_diameter", 1e-5, 10.0, "m"},
    {"density", 0.1, 3e4, "kg/m^3"},
    {"viscosity", 1e-6, 100.0, "Pa s"},
    {"youngs_modulus", 1e3, 1e13, "Pa"},
    {"poisson_ratio", 0.0, 0.5, "-"},
    {"restitution", 0.0, 1.0, "-"},
    {"sliding_friction", 0.0, 5.0, "-"},
    {"rolling_friction", 0.0, 5.0, "-"},
    {"work_of_adhesion", 0.0, 10.0, "J/m^2"},
    {"impact_velocity", 0.0, 100.0, "m/s"},
    {"inlet_velocity", -100.0, 100.0, "m/s"},
    {"release_height", 0.0, 10.0, "m"},
    {"cell_size", 1e-7, 10.0, "m"},
    {"initial_gap", 0.0, 10.0, "m"},
    {"height", 0.0, 100.0, "m"},
    {"void_fraction", 0.0, 1.0, "-"},
    {"mass_fraction", 0.0, 1.0, "-"},
    {"roughness", 0.0, 1.0, "x R"},
    {"cutoff", 0.0, 1.0, "x R"},
    {"count", 1.0, 1e9, "-"},
    {"mass", 0.0, 1e4, "kg"},
    {"dt", 0.0, 1e3, "s"},
    {"end", 0.0, 1e6, "s"},
    {"fluid_dt", 0.0, 1e3, "s"},
    {"wall_exponent", 0.0, 20.0, "-"},
    {"voidage_exponent", 0.0, 20.0, "-"},
};

const Range* range_of(const std::string& key)
{
  const std::string last = key.substr(key.rfind('.') + 1);
  for (const Range& r : kRanges)
    if (last == r.suffix) return &r;
  return nullptr;
}

// Summary keys an experiment reports that can be calibrated against, with their physical range.
struct Observable {
  ExperimentKind kind;
  const char* key;
  double lo, hi;
};
constexpr Observable kObservables[] = {
    {ExperimentKind::Collision, "restitution", 0.0, 1.5},
    {ExperimentKind::Collision, "rebound_height", 0.0, 10.0},
    {ExperimentKind::Collision, "rebound_velocity", 0.0, 100.0},
    {ExperimentKind::Settling, "terminal_velocity", 0.0, 100.0},
    {ExperimentKind::Packing, "void_fraction_top", 0.0, 1.0},
    {ExperimentKind::Packing, "void_fraction_bulk", 0.0, 1.0},
    {ExperimentKind::Packing, "coordination_mean", 0.0, 20.0},
    {ExperimentKind::FixedBed, "pressure_drop_per_height", 0.0, 1e10},
    {ExperimentKind::FixedBed, "void_fraction_bulk", 0.0, 1.0},
    {ExperimentKind::Suspension, "suspension_velocity", -100.0, 100.0},
    {ExperimentKind::Consolidation, "pressure_drop_per_height", 0.0, 1e10},
    {ExperimentKind::Consolidation, "void_fraction_top", 0.0, 1.0},
    {ExperimentKind::Consolidation, "void_fraction_bulk", 0.0, 1.0},
};

std::string fmt(double v)
{
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Resolves the template case: relative to the meta file, as given, or a project case name.
std::string resolve_case(const std::string& meta, const std::string& name)
{
  const fs::path base = fs::path(meta).parent_path();
  std::vector<fs::path> tries = {base / name, fs::path(name)};
  for (const fs::path& root : {fs::path("cases"), fs::path(CAKEFLOW_SOURCE_DIR) / "cases"}) {
    tries.push_back(root / name);
    tries.push_back(root / (name + ".toml"));
  }
  for (const auto& p : tries)
    if (fs::is_regular_file(p)) return p.lexically_normal().string();
  throw CaseError(meta, "dataset.case",
                  "'" + name + "' is neither a file (relative to " +
                      (base.empty() ? std::string(".") : base.string()) +
                      ") nor a project case in cases/");
}

// The template's value of a dotted key, null if it does not set it.
const toml::value* template_lookup(const toml::value& root, const std::string& key)
{
  const toml::value* v = &root;
  std::stringstream ss(key);
  std::string part;
  while (std::getline(ss, part, '.')) {
    if (!v->is_table() || !v->as_table().count(part)) return nullptr;
    v = &v->as_table().at(part);
  }
  return v;
}

// The template's own numeric value of a dotted key, NaN if it does not set it.
double template_value(const toml::value& root, const std::string& key)
{
  const toml::value* v = template_lookup(root, key);
  if (!v) return NAN;
  if (v->is_floating()) return v->as_floating();
  if (v->is_integer()) return static_cast<double>(v->as_integer());
  return NAN;
}

// The template's value of a dotted key is a string.
bool template_is_string(const toml::value& root, const std::string& key)
{
  const toml::value* v = template_lookup(root, key);
  return v && v->is_string();
}

// A TOML file read as text, a leading UTF-8 byte-order mark skipped, parsed under its own name.
toml::value parse_toml(const std::string& file)
{
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.rfind(kBom, 0) == 0) text.erase(0, 3);
  // toml11 must not see invalid UTF-8 (utf8.hpp); the caller reports it as not valid TOML.
  if (const std::size_t at = invalid_utf8_at(text); at != std::string::npos)
    throw std::runtime_error(utf8_error_where(text, at));
  std::istringstream is(text);
  return toml::parse(is, file);
}

// The [dataset] and [columns] tables of the meta file; returns the observable's entry (its range).
const Observable* read_meta(Dataset& d, const std::string& csv)
{
  toml::value root;
  try {
    root = parse_toml(d.meta);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw CaseError(d.meta, "", "not valid TOML: " + msg);
  }
  if (!root.is_table() || !root.as_table().count("dataset") || !root.at("dataset").is_table())
    throw CaseError(d.meta, "dataset", "missing table [dataset]");
  for (const auto& [k, v] : root.as_table())
    if (k != "dataset" && k != "columns")
      throw CaseError(d.meta, k, "unknown table (expected [dataset] and [columns])");
  const auto& ds = root.at("dataset").as_table();
  const std::set<std::string> known = {"name",       "experiment",        "case",
                                       "observable", "observable_column", "uncertainty_column"};
  for (const auto& [k, v] : ds)
    if (!known.count(k)) throw CaseError(d.meta, "dataset." + k, "unknown key");
  auto str = [&](const std::string& k, bool required) -> std::string {
    if (!ds.count(k)) {
      if (required) throw CaseError(d.meta, "dataset." + k, "missing");
      return "";
    }
    if (!ds.at(k).is_string()) throw CaseError(d.meta, "dataset." + k, "expected a string");
    return ds.at(k).as_string();
  };
  d.name = str("name", false);
  if (d.name.empty()) d.name = fs::path(csv).stem().string();
  d.experiment = str("experiment", true);
  d.case_file = resolve_case(d.meta, str("case", true));
  d.observable = str("observable", true);
  d.observable_column = str("observable_column", true);
  d.uncertainty_column = str("uncertainty_column", false);
  const std::optional<ExperimentKind> kind = experiment_kind(d.experiment);
  if (!kind)
    throw CaseError(
        d.meta, "dataset.experiment",
        "'" + d.experiment +
            "' is not one of collision, settling, packing, fixed_bed, suspension, consolidation");
  d.kind = *kind;
  const Observable* obs = nullptr;
  for (const Observable& o : kObservables)
    if (d.kind == o.kind && d.observable == o.key) obs = &o;
  if (!obs) {
    std::string list;
    for (const Observable& o : kObservables)
      if (d.kind == o.kind) list += (list.empty() ? "" : ", ") + std::string(o.key);
    throw CaseError(d.meta, "dataset.observable",
                    "'" + d.observable + "' is not a summary key a " + d.experiment +
                        " run reports (" + list + ")");
  }
  if (root.as_table().count("columns")) {
    if (!root.at("columns").is_table())
      throw CaseError(d.meta, "columns", "expected a table column = \"case.key\"");
    for (const auto& [col, key] : root.at("columns").as_table()) {
      if (!key.is_string()) throw CaseError(d.meta, "columns." + col, "expected a case key string");
      // The measured result (or its uncertainty) as an input would let the model copy the answer.
      if (col == d.observable_column)
        throw CaseError(d.meta, "columns." + col,
                        "'" + col +
                            "' is the observable column (dataset.observable_column): the measured "
                            "result cannot also be an input");
      if (!d.uncertainty_column.empty() && col == d.uncertainty_column)
        throw CaseError(d.meta, "columns." + col,
                        "'" + col +
                            "' is the uncertainty column (dataset.uncertainty_column): it cannot "
                            "also be an input");
      d.mapping.emplace_back(col, key.as_string());
    }
  }
  return obs;
}

// The CSV: a header row, then one cell per column (blank lines and # comments skipped); a leading
// UTF-8 byte-order mark is skipped. A column with a non-empty cell that is not a number is a text
// column; an empty cell in a numeric column is refused.
void read_csv(Dataset& d, const std::string& csv)
{
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw CaseError(csv, "", "cannot read the data file (permission denied?)");
  std::string line;
  long lineno = 0;
  std::vector<std::vector<std::string>> cells;  // cells[column][row]
  std::vector<long> row_line;                   // the line of each row
  while (std::getline(in, line)) {
    if (++lineno == 1 && line.rfind(kBom, 0) == 0) line.erase(0, 3);
    // Names and text cells go to report.json and to the case as strings: UTF-8 only.
    if (const std::size_t at = invalid_utf8_at(line); at != std::string::npos) {
      const std::string w = utf8_error_where(line, at);  // "line 1, column C: ..."
      throw CaseError(
          csv, "line " + std::to_string(lineno),
          w.substr(w.find(',') + 2) + " (save the file as UTF-8, e.g. Excel's \"CSV UTF-8\")");
    }
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (d.columns.empty()) {
      d.columns = split_csv(t);
      std::set<std::string> seen;
      for (const auto& c : d.columns) {
        if (c.empty())
          throw CaseError(csv, "line " + std::to_string(lineno), "empty column name in the header");
        if (!seen.insert(c).second)
          throw CaseError(csv, "column '" + c + "'", "appears twice in the header");
      }
      cells.assign(d.columns.size(), {});
      continue;
    }
    const auto row = split_csv(t);
    if (row.size() != d.columns.size())
      throw CaseError(csv, "line " + std::to_string(lineno),
                      "has " + std::to_string(row.size()) + " cells, the header has " +
                          std::to_string(d.columns.size()));
    for (std::size_t k = 0; k < row.size(); ++k) cells[k].push_back(row[k]);
    row_line.push_back(lineno);
  }
  if (d.columns.empty() || cells.front().empty()) throw CaseError(csv, "", "no data rows");
  const std::size_t n = row_line.size();
  d.values.assign(d.columns.size(), std::vector<double>(n, NAN));
  d.labels.assign(d.columns.size(), {});
  for (std::size_t k = 0; k < d.columns.size(); ++k) {
    long bad = -1;  // first row whose cell is not a number (-1: none)
    for (std::size_t i = 0; i < n; ++i) {
      const std::string& cell = cells[k][i];
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end == cell.c_str() || *end != '\0' || !std::isfinite(v)) {
        if (bad < 0 || (cells[k][bad].empty() && !cell.empty())) bad = static_cast<long>(i);
      } else {
        d.values[k][i] = v;
      }
    }
    if (bad < 0) continue;
    const std::string& col = d.columns[k];
    const std::string& cell = cells[k][bad];
    const std::string where = "line " + std::to_string(row_line[bad]) + ", column '" + col + "'";
    // An empty cell in a column of numbers is a missing value, not a category.
    if (cell.empty() || col == d.observable_column || col == d.uncertainty_column)
      throw CaseError(csv, where, "'" + cell + "' is not a number");
    d.labels[k] = cells[k];
  }
  d.row_lines = row_line;
}

// The columns the meta file names exist; the observable, its uncertainty and the extra columns.
void bind_columns(Dataset& d, const std::string& csv)
{
  auto has_col = [&](const std::string& c) {
    return std::find(d.columns.begin(), d.columns.end(), c) != d.columns.end();
  };
  auto all_cols = [&] {
    std::string s;
    for (const auto& c : d.columns) s += (s.empty() ? "" : ", ") + c;
    return s;
  };
  if (!has_col(d.observable_column))
    throw CaseError(
        d.meta, "dataset.observable_column",
        "no column '" + d.observable_column + "' in " + csv + " (columns: " + all_cols() + ")");
  if (!d.uncertainty_column.empty() && !has_col(d.uncertainty_column))
    throw CaseError(
        d.meta, "dataset.uncertainty_column",
        "no column '" + d.uncertainty_column + "' in " + csv + " (columns: " + all_cols() + ")");
  for (const auto& [col, key] : d.mapping)
    if (!has_col(col))
      throw CaseError(d.meta, "columns." + col,
                      "no column '" + col + "' in " + csv + " (columns: " + all_cols() + ")");
  d.y = d.column(d.observable_column);
  if (!d.uncertainty_column.empty()) {
    d.sigma = d.column(d.uncertainty_column);
    for (std::size_t i = 0; i < d.sigma.size(); ++i)
      if (!(d.sigma[i] > 0.0))
        throw CaseError(csv,
                        "row " + std::to_string(i + 1) + ", column '" + d.uncertainty_column + "'",
                        "an uncertainty must be > 0 (got " + fmt(d.sigma[i]) + ")");
  }
  for (const auto& c : d.columns) {
    bool mapped = false;
    for (const auto& m : d.mapping) mapped = mapped || m.first == c;
    if (!mapped && c != d.observable_column && c != d.uncertainty_column)
      (d.text(c).empty() ? d.extra : d.categorical).push_back(c);
  }
}

// A value a factor of 1000 or more from the template's (|log10(v / t0)| >= 3, less 1e-9 for the
// rounding of an exact 1000: log10(1.1 / 1.1e-3) evaluates to 3.0), or a column whose median is a
// factor of 10^2.5 (316) or more from it, is an SI-prefix slip: mPa s for Pa s, mm for m, g for kg.
void check_prefix_factor(const std::string& csv, const std::string& col, const std::string& key,
                         const std::vector<double>& v, double t0)
{
  if (!(std::isfinite(t0) && t0 > 0.0)) return;
  const std::string what = "column '" + col + "' (" + key + ")";
  std::vector<double> pos;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] > 0.0)) continue;
    pos.push_back(v[i]);
    if (std::fabs(std::log10(v[i] / t0)) >= 3.0 - 1e-9)
      throw CaseError(csv, "row " + std::to_string(i + 1) + ", " + what,
                      fmt(v[i]) + " is a factor of " + fmt(v[i] / t0) +
                          " from the template case's " + fmt(t0) +
                          " (1000 or more: an SI prefix, such as mPa s for Pa s or mm for m?): SI "
                          "units expected");
  }
  if (pos.empty()) return;
  std::sort(pos.begin(), pos.end());
  const std::size_t m = pos.size();
  const double median = m % 2 ? pos[m / 2] : 0.5 * (pos[m / 2 - 1] + pos[m / 2]);
  if (std::fabs(std::log10(median / t0)) >= 2.5)
    throw CaseError(csv, what,
                    "the median " + fmt(median) + " is a factor of " + fmt(median / t0) +
                        " from the template case's " + fmt(t0) +
                        " (316 or more: an SI prefix, such as mPa s for Pa s or mm for m?): SI "
                        "units expected");
}

// Ranges (SI units) of the observable and of every mapped key.
void check_ranges(const Dataset& d, const std::string& csv, const Observable* obs)
{
  for (std::size_t i = 0; i < d.rows(); ++i)
    if (d.y[i] < obs->lo || d.y[i] > obs->hi)
      throw CaseError(csv,
                      "row " + std::to_string(i + 1) + ", column '" + d.observable_column + "'",
                      fmt(d.y[i]) + " is outside the physical range " + fmt(obs->lo) + " .. " +
                          fmt(obs->hi) + " of " + d.observable + " (SI units expected)");
  toml::value tmpl;
  try {
    tmpl = parse_toml(d.case_file);
  } catch (const std::exception&) {
    tmpl = toml::value();  // load_case below reports it properly
  }
  for (const auto& [col, key] : d.mapping) {
    if (!d.text(col).empty()) {
      // A text column reaches the case as a string: only a key the template sets to a string.
      if (template_is_string(tmpl, key)) continue;
      const auto& cells = d.text(col);
      std::size_t i = 0;
      while (i + 1 < cells.size() && (cells[i].empty() || std::isfinite(d.column(col)[i]))) ++i;
      throw CaseError(
          csv, "line " + std::to_string(d.row_lines[i]) + ", column '" + col + "' (" + key + ")",
          "'" + cells[i] +
              "' is not a number: a text column maps only to a case key the template "
              "case " +
              d.case_file + " sets to a string");
    }
    const auto& v = d.column(col);
    if (const Range* r = range_of(key))
      for (std::size_t i = 0; i < v.size(); ++i)
        if (v[i] < r->lo || v[i] > r->hi)
          throw CaseError(csv,
                          "row " + std::to_string(i + 1) + ", column '" + col + "' (" + key + ")",
                          fmt(v[i]) + " is outside the physical range " + fmt(r->lo) + " .. " +
                              fmt(r->hi) + " " + r->unit + ": SI units expected");
    check_prefix_factor(csv, col, key, v, template_value(tmpl, key));
  }
}

// The template and every row's overrides must make a valid case.
void check_cases(const Dataset& d, const std::string& csv)
{
  Case c0;
  try {
    c0 = load_case(d.case_file);
  } catch (const CaseError& e) {
    throw CaseError(d.meta, "dataset.case",
                    std::string("the template case is invalid: ") + e.what());
  }
  if (d.kind != c0.kind)
    throw CaseError(d.meta, "dataset.experiment",
                    "'" + d.experiment + "' but the case " + d.case_file + " is of kind '" +
                        name_of(c0.kind) + "'");
  // A mapped key the case does not know is the meta file's fault; any other refusal is the row's.
  for (std::size_t i = 0; i < d.rows(); ++i) {
    try {
      load_case(d.case_file, d.row_sets(i));
    } catch (const CaseError& e) {
      const std::string what = e.what();
      if (what.find("unknown key") != std::string::npos)
        for (const auto& [col, key] : d.mapping)
          if (what.find("--set " + key + ":") != std::string::npos)
            throw CaseError(d.meta, "columns." + col,
                            "'" + key + "' names no key of the case " + d.case_file);
      throw CaseError(csv, "row " + std::to_string(i + 1),
                      std::string("makes an invalid case: ") + what);
    }
  }
}

}  // namespace

Dataset load_dataset(const std::string& csv, const std::string& meta_in)
{
  Dataset d;
  d.csv = csv;
  d.meta = meta_in;
  if (d.meta.empty()) {
    fs::path p(csv);
    d.meta = (p.parent_path() / (p.stem().string() + ".meta.toml")).string();
  }
  if (!fs::is_regular_file(csv))
    throw CaseError(csv, "", "cannot read the data file (no such file)");
  if (!fs::is_regular_file(d.meta))
    throw CaseError(d.meta, "", "cannot read the meta file (no such file; give it with --meta)");

  const Observable* obs = read_meta(d, csv);
  read_csv(d, csv);
  bind_columns(d, csv);
  check_ranges(d, csv, obs);
  check_cases(d, csv);
  return d;
}

}  // namespace cakeflow::calib
