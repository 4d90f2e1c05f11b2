// tests/fuzz/fuzz_calibrate_csv.cpp -- libFuzzer harness of the calibrate data loader
// (host/calibrate_data.cpp): the CSV and its meta file.
//
// Input: the CSV text, a line `%%meta`, then the meta TOML. Both go to scratch files (d.csv,
// d.meta.toml) and load_dataset reads them as `cakeflow calibrate --data` would, including the
// template case and every row's overrides through the case loader. The template is `tmpl.toml`
// beside them (kTemplate: the shipped restitution template without its comments, small because the
// loader parses it once per row) or a project case name such as "collision" (cases/). A CaseError is the expected answer to bad input; anything else
// is a defect. Inputs naming /proc, /sys or /dev are skipped: a template case there is no file a
// user would give, and reading one can block.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "calibrate_types.hpp"
#include "case.hpp"
#include "fuzz_support.hpp"

namespace {
constexpr const char* kTemplate = R"([experiment]
kind = "collision"
target = "wall"
impact_velocity = 0.2
release_height = 0.0
[domain]
size = [6e-3, 6e-3, 12e-3]
periodic = [true, true, false]
cell_size = 1.5e-3
[time]
dt = 2e-7
fluid_dt = 2e-5
end = 0.1
[fluid]
enabled = true
density = 789.0
viscosity = 1.1e-3
[lubrication]
enabled = false
[species.particle]
diameter = 500e-6
density = 6060.0
youngs_modulus = 1e8
poisson_ratio = 0.3
count = 1
[interaction]
restitution = 0.846
sliding_friction = 0.3
rolling_friction = 0.002
[drag]
model = "beetstra"
)";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const char* bad : {"/proc", "/sys", "/dev"})
    if (text.find(bad) != std::string::npos) return 0;
  static const std::string tmpl = cakeflow::fuzz::write_scratch("tmpl.toml", kTemplate);
  const std::vector<std::string> parts = cakeflow::fuzz::split_at(text, "%%meta");
  const std::string csv = cakeflow::fuzz::write_scratch("d.csv", parts[0]);
  const std::string meta =
      cakeflow::fuzz::write_scratch("d.meta.toml", parts.size() > 1 ? parts[1] : "");
  try {
    (void)cakeflow::calib::load_dataset(csv, meta);
  } catch (const cakeflow::CaseError&) {
    // bad input, reported as such
  }
  return 0;
}
