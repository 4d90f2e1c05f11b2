// tests/validate_support.hpp -- shared by the validation drivers (validate_*.cpp): reading a number
// from the summary.json text that run_case returns.
#pragma once

#include <cmath>
#include <string>

namespace cftest {

// The number stored under "KEY" in a summary.json text; NaN when the key is absent.
inline double summary_number(const std::string& json, const std::string& key)
{
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return NAN;
  return std::stod(json.substr(at + key.size() + 4));
}

}  // namespace cftest
