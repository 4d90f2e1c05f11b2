// tests/fuzz/fuzz_case.cpp -- libFuzzer harness of the case loader (host/case.cpp) with --set overrides.
//
// Input: a TOML case document, then optionally a line `%%set`, after which every line is one
// `--set key.path=value` override. The loader reads the document from a scratch file (so its
// messages name a file, as for a user). A CaseError is the expected answer to bad input; anything
// else (another exception, a crash, a sanitizer report, a hang) is a defect.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "case.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::vector<std::string> parts = cakeflow::fuzz::split_at(text, "%%set");
  std::vector<std::string> sets;
  for (std::size_t k = 1; k < parts.size(); ++k) {
    std::istringstream in(parts[k]);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) sets.push_back(line);
  }
  const std::string file = cakeflow::fuzz::write_scratch("c.toml", parts[0]);
  try {
    (void)cakeflow::load_case(file, sets);
  } catch (const cakeflow::CaseError&) {
    // bad input, reported as such
  }
  return 0;
}
