// tests/fuzz/fuzz_support.hpp -- what the libFuzzer harnesses share: a private scratch folder for the
// files the loaders read, and the split of one input into its parts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace cakeflow::fuzz {

// $TMPDIR/cakeflow_fuzz_PID/, made once per process and made the working directory: the loaders
// then see short relative names (toml11 copies the file name into every parsed region, and a name
// within the string's small-buffer size costs no allocation: 1.3x faster under the sanitizers).
// So give libFuzzer absolute corpus and artifact paths (tests/fuzz/run.sh does).
inline void enter_scratch()
{
  static const bool done = [] {
    const char* t = std::getenv("TMPDIR");
    const std::filesystem::path p = std::filesystem::path(t && *t ? t : "/tmp") /
                                    ("cakeflow_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    std::filesystem::current_path(p);
    return true;
  }();
  (void)done;
}

// Writes `text` to NAME in the scratch folder; returns NAME.
inline std::string write_scratch(const std::string& name, const std::string& text)
{
  enter_scratch();
  std::ofstream(name, std::ios::binary | std::ios::trunc) << text;
  return name;
}

// Splits `text` at every line that is exactly `sep` (the separator lines are dropped).
inline std::vector<std::string> split_at(const std::string& text, const std::string& sep)
{
  std::vector<std::string> parts(1);
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    if (line == sep) parts.emplace_back();
    else parts.back() += line + (end < text.size() ? "\n" : "");
    pos = end + 1;
  }
  return parts;
}

}  // namespace cakeflow::fuzz
