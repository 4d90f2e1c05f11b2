// host/calibrate.hpp -- `cakeflow calibrate`: close the loop with measured data (issue 5).
//
// A dataset (FILE.csv + FILE.meta.toml) names a template case and which CSV column sets which case
// key. Every row is a virtual experiment: the real engine runs the template with that row's
// overrides (a `cakeflow run` child process per row and model, several at once). The loop then
//   1. measures the error (residual = model - measured) and tests the residual for structure
//      against every input column, every extra column and the dimensionless groups of the
//      experiment, and for consistency with the noise (chi-square against the declared sigma);
//   2. ranks the candidate effects of the library (real model switches with a free parameter) by
//      how much of the structure the variables they act through explain;
//   3. fits each candidate's parameter on the data and its k-fold training splits, scores it by
//      held-out error and BIC, adds the best one only if both improve, and repeats;
//   4. reports what it added, the error before and after, and any structure nothing explains.
#pragma once

#include "calibrate_types.hpp"

namespace cakeflow::calib {

// Runs the loop and writes DIR/report.json, report.md and the plots. Returns the exit code
// (0, or 1 when fewer than 2 rows of the starting model simulate). Throws CaseError on bad data.
int calibrate(const CalibrateOptions& opt, CalibrationResult* result = nullptr);

}  // namespace cakeflow::calib
