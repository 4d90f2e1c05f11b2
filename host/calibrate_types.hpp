// host/calibrate_types.hpp -- the shared types of `cakeflow calibrate` (issue 5): dataset, effects, options, result.
//
// The bottom of the calibrate wing: the dataset (calibrate_data.cpp) and the effect library
// (calibrate_effects.cpp) need only this header, not the loop's (calibrate.hpp).
#pragma once

#include "case.hpp"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace cakeflow::calib {

struct Dataset {
  std::string csv, meta;  // paths as given / resolved
  std::string name, experiment, case_file, observable, observable_column, uncertainty_column;
  ExperimentKind kind = ExperimentKind::Collision;  // `experiment`, parsed by case.cpp's table
  std::vector<std::string> columns;                 // CSV header, in order
  std::vector<std::vector<double>> values;          // values[column][row] (NaN in a text column)
  std::vector<std::vector<std::string>> labels;     // labels[column][row]; empty: a numeric column
  std::vector<std::pair<std::string, std::string>> mapping;  // column -> case key (meta order)
  std::vector<std::string> extra;  // numeric columns neither mapped nor observable nor uncertainty
  std::vector<std::string> categorical;  // text columns not mapped: categorical variables
  std::vector<long> row_lines;           // the CSV line of each row (for messages)
  std::vector<double> y;                 // the observable
  std::vector<double> sigma;             // declared 1-sigma per row (empty: not declared)

  std::size_t rows() const { return y.size(); }
  const std::vector<double>& column(const std::string& name) const;
  // The cells of a text column (a column with a cell that is not a number); empty if numeric.
  const std::vector<std::string>& text(const std::string& name) const;
  // `key=value` overrides of row i (the mapped columns).
  std::vector<std::string> row_sets(std::size_t i) const;
};

// Reads and checks FILE.csv and its meta file (default: FILE.meta.toml beside it; a UTF-8 byte-order
// mark at the start of either is skipped): columns present, the observable, its uncertainty and the
// mapped inputs numbers (a text column maps only to a key the template sets to a string), no column
// both observable and input, every mapped key a key of the template case, values within the
// physical range of their key and not an SI-prefix factor away from the template's (SI units), the
// observable a summary key of the experiment. Other text columns are categorical variables.
// Throws CaseError.
Dataset load_dataset(const std::string& csv, const std::string& meta);

// One free parameter of an effect: a case key fitted within [lo, hi] (in log10 when `log`).
struct EffectParam {
  std::string key;
  double lo = 0, hi = 1;
  bool log = false;
  std::string unit;
};

// A candidate effect: the switches that turn it on, its free parameter (at most one), and the
// variables it acts through. Effects of one `group` are alternatives: once one is added the others
// are no longer candidates.
struct Effect {
  std::string name, description, group;
  std::vector<std::string> sets;    // key=value switches
  std::vector<EffectParam> params;  // 0 or 1
  std::vector<std::string> acts_through;
  bool uniform = false;       // shifts every row alike (acts through the mean residual)
  std::string length_column;  // wall hindrance: the extra column giving D
};

// The effect library for the dataset's experiment, given the case the current model runs with
// (its switches decide which effects are still missing) and the groups already added.
struct CaseView {
  bool fluid = false, lubrication = false, adhesion = false;
  DragLaw drag_model = DragLaw::Beetstra;
  RestitutionModel restitution_model = RestitutionModel::Constant;
  double diameter = 0;  // largest particle diameter [m]
};
std::vector<Effect> effect_library(const Dataset& data, const CaseView& model,
                                   const std::vector<std::string>& added_groups);

struct CalibrateOptions {
  std::string data, meta, out_dir;
  std::string exe;  // the cakeflow binary to run rows with
  int jobs = 0;     // rows run at once (0: OpenMP's thread count)
  int folds = 5;
  int max_effects = 3;
  long seed = 1;
  bool quiet = false;
  bool keep_runs = false;  // keep every row's output folder (default: only before/after)
};

// What the loop concluded (the same as DIR/report.json), for tests and callers.
struct CalibrationResult {
  struct Added {
    std::string name, key;  // effect, and its fitted case key ("" when it has no parameter)
    double value = 0, sigma = 0, lo95 = 0, hi95 = 0;
  };
  std::vector<Added> effects;
  double rmse_before = 0, rmse_after = 0, heldout_before = 0, heldout_after = 0;
  double rms_measured = 0;               // rms of the measured values (scale of relative errors)
  std::vector<std::string> unexplained;  // variables the final residual still follows
  bool consistent_with_noise = false;
  long failed_rows = 0;
};

}  // namespace cakeflow::calib
