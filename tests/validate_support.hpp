// tests/validate_support.hpp -- shared by the validation drivers (validate_*.cpp): running a shipped
// case with overrides, and reading a number from the summary.json text that run_case returns.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "case.hpp"
#include "run.hpp"

namespace cftest {

// The number stored under "KEY" in a summary.json text; NaN when the key is absent.
inline double summary_number(const std::string& json, const std::string& key)
{
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return NAN;
  return std::stod(json.substr(at + key.size() + 4));
}

// cases/NAME.toml with the `--set` overrides `sets`, run quietly into `out` on `threads` threads
// (one sphere: a second thread only adds a barrier to every kernel); returns summary.json's text.
inline std::string run_shipped_case(const std::string& name, const std::vector<std::string>& sets,
                                    const std::string& out, int threads = 1)
{
  const cakeflow::Case c =
      cakeflow::load_case(std::string(CAKEFLOW_SOURCE_DIR) + "/cases/" + name + ".toml", sets);
  cakeflow::RunOptions o;
  o.quiet = true;
  o.threads = threads;
  o.out_dir = out;
  return cakeflow::run_case(c, o);
}

}  // namespace cftest
