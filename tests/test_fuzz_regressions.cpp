// Inputs the fuzzers (tests/fuzz/, docs/testing.md) found to break a parser, kept as regression
// tests: each must now end in a CaseError naming the file and the place, never in undefined
// behaviour (these ran past a buffer's end under AddressSanitizer before the fix).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "calibrate_types.hpp"
#include "case.hpp"
#include "utf8.hpp"

using namespace cakeflow;

namespace {

std::string out(const std::string& rel)
{
  return std::string(CAKEFLOW_TEST_OUT) + "/fuzz_regressions/" + rel;
}

std::string write(const std::string& name, const std::string& text)
{
  std::filesystem::create_directories(out(""));
  std::ofstream(out(name), std::ios::binary) << text;
  return out(name);
}

template <class F>
std::string error_of(F&& f)
{
  try {
    f();
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// The validator against RFC 3629's cases: ASCII, 2/3/4-byte sequences, and the ill-formed ones (a
// lead byte without its continuation, a stray continuation, overlong forms, a surrogate, > U+10FFFF,
// a sequence cut by the end).
TEST(Utf8, ValidatorFollowsRfc3629)
{
  EXPECT_EQ(invalid_utf8_at("kind = \"collision\""), std::string::npos);
  EXPECT_EQ(invalid_utf8_at("\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"), std::string::npos);
  EXPECT_EQ(invalid_utf8_at("ab\xD3<"), 2u);
  EXPECT_EQ(invalid_utf8_at("\x80"), 0u);
  EXPECT_EQ(invalid_utf8_at("\xC0\xAF"), 0u);          // overlong '/'
  EXPECT_EQ(invalid_utf8_at("\xE0\x80\xAF"), 0u);      // overlong '/'
  EXPECT_EQ(invalid_utf8_at("\xED\xA0\x80"), 0u);      // surrogate U+D800
  EXPECT_EQ(invalid_utf8_at("\xF4\x90\x80\x80"), 0u);  // U+110000
  EXPECT_EQ(invalid_utf8_at("x\xE2\x82"), 1u);         // cut short
}

// fuzz_case, 10 bytes `'+in\xD3<='  `: a literal-string key holding a 2-byte lead byte followed by
// '<' made toml11 3.7.1 read past its buffer (heap-buffer-overflow in parse_literal_string). Now
// refused before toml11 sees it, naming line, column and byte; likewise in a --set override.
TEST(FuzzRegressions, InvalidUtf8InACaseFileIsRefused)
{
  const std::string f = write("bad_utf8.toml", "'+in\xD3<='  ");
  const std::string e = error_of([&] { load_case(f); });
  EXPECT_NE(e.find("bad_utf8.toml: line 1, column 5: byte 0xd3 is not valid UTF-8"),
            std::string::npos)
      << e;
  const std::string ok = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/collision.toml";
  const std::string e2 = error_of([&] { load_case(ok, {"species.particle.name='a\xD3<'"}); });
  EXPECT_NE(e2.find("--set species.particle.name: character 25"), std::string::npos) << e2;
  EXPECT_NE(e2.find("not valid UTF-8"), std::string::npos) << e2;
}

// The same bytes in a calibrate meta file, and in a CSV (whose names and text cells reach
// report.json and the case as strings): refused with the line.
TEST(FuzzRegressions, InvalidUtf8InCalibrateFilesIsRefused)
{
  const std::string tmpl = std::string(CAKEFLOW_SOURCE_DIR) + "/cases/collision.toml";
  const std::string meta = "[dataset]\nexperiment = \"collision\"\ncase = \"" + tmpl +
                           "\"\nobservable = \"restitution\"\nobservable_column = \"e\"\n";
  write("m.csv", "v,e\n0.3,0.6\n");
  const std::string m = write("m.meta.toml", meta + "name = 'a\xD3<'\n");
  const std::string e = error_of([&] { calib::load_dataset(out("m.csv"), m); });
  EXPECT_NE(e.find("not valid TOML: line 6, column 10: byte 0xd3 is not valid UTF-8"),
            std::string::npos)
      << e;
  const std::string c = write("c.csv", "v,e,fluid\n0.3,0.6,\xE9thanol\n");
  write("c.meta.toml", meta);
  const std::string e2 = error_of([&] { calib::load_dataset(c, ""); });
  EXPECT_NE(
      e2.find("c.csv: line 2: column 9: byte 0xe9 is not valid UTF-8 (save the file as UTF-8"),
      std::string::npos)
      << e2;
}
