// tests/test_plot.cpp -- figures drawn by matplotlib (host/plot.hpp, host/plot_figure.py): the PNG
// is a valid 8-bit RGB PNG of the requested size with each series in its colour, the same data
// gives the same bytes, the JSON data file beside it holds the values exactly, and each way of
// failing (bad size, unwritable path, no script, no python3, no matplotlib, a failing script)
// throws the stated exception naming the figure and the problem, without a partial file.
//
// The drawing tests need python3 with matplotlib (Debian python3-matplotlib, installed by ./setup).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <zlib.h>

#include "plot.hpp"

namespace {

namespace fs = std::filesystem;
using cakeflow::plot::Figure;
using cakeflow::plot::Series;

fs::path out_dir(const std::string& name)
{
  const fs::path dir = fs::path(CAKEFLOW_TEST_OUT) / "plot" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_file(const fs::path& p)
{
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_file(const fs::path& p, const std::string& s, bool executable = false)
{
  std::ofstream(p, std::ios::binary) << s;
  if (executable)
    fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
}

std::vector<std::string> dir_entries(const fs::path& dir)
{
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Sets an environment variable for the scope of one test, restoring the old value after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name)
  {
    if (const char* old = std::getenv(name)) had_ = true, old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv()
  {
    if (had_) ::setenv(name_, old_.c_str(), 1);
    else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

// The message of the std::runtime_error that write_png throws (fails the test if it does not).
std::string failure_of(const Figure& f, const fs::path& p)
{
  try {
    cakeflow::plot::write_png(f, p.string());
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "invalid_argument, expected runtime_error: " << e.what();
    return e.what();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "write_png(" << p << ") did not throw";
  return "";
}

// ---- PNG decoding ------------------------------------------------------------------------------

std::uint32_t be32(const std::string& s, std::size_t at)
{
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}

struct Image {
  std::uint32_t width = 0, height = 0;
  std::vector<std::string> chunks;  // chunk types in file order
  std::vector<std::uint8_t> rgb;    // width * height * 3, filters undone

  unsigned at(std::uint32_t x, std::uint32_t y) const
  {
    const std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    return (static_cast<unsigned>(p[0]) << 16) | (static_cast<unsigned>(p[1]) << 8) | p[2];
  }
  // Pixels whose every channel is within tol of colour's.
  std::size_t count(unsigned colour, int tol) const
  {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
      bool near = true;
      for (int k = 0; k < 3; ++k)
        near = near && std::abs(int(rgb[i + k]) - int((colour >> (16 - 8 * k)) & 0xFFu)) <= tol;
      n += near;
    }
    return n;
  }
};

int paeth(int a, int b, int c)
{
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
}

// Decodes an 8-bit RGB, non-interlaced PNG, checking its structure (signature, chunk CRCs, IHDR
// first, IEND last, nothing after it) with gtest assertions.
void decode(const std::string& png, Image& img)
{
  ASSERT_GE(png.size(), 8u + 25u + 12u);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string idat;
  bool iend = false;
  std::size_t at = 8;
  while (at + 12 <= png.size() && !iend) {
    const std::uint32_t len = be32(png, at);
    ASSERT_LE(at + 12 + len, png.size());
    const std::string type = png.substr(at + 4, 4);
    const std::string data = png.substr(at + 8, len);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), len + 4);
    EXPECT_EQ(be32(png, at + 8 + len), static_cast<std::uint32_t>(crc)) << type;
    img.chunks.push_back(type);
    if (type == "IHDR") {
      EXPECT_EQ(at, 8u) << "IHDR must come first";
      ASSERT_EQ(len, 13u);
      img.width = be32(data, 0);
      img.height = be32(data, 4);
      ASSERT_EQ(data[8], 8);   // bit depth
      ASSERT_EQ(data[9], 2);   // colour type RGB
      EXPECT_EQ(data[10], 0);  // deflate
      EXPECT_EQ(data[11], 0);  // filter method
      ASSERT_EQ(data[12], 0);  // not interlaced
    } else if (type == "IDAT") {
      idat += data;
    } else if (type == "IEND") {
      EXPECT_EQ(len, 0u);
      iend = true;
    }
    at += 12 + len;
  }
  ASSERT_FALSE(img.chunks.empty());
  ASSERT_EQ(img.chunks.front(), "IHDR");
  ASSERT_TRUE(iend);
  EXPECT_EQ(at, png.size()) << "bytes after IEND";

  const std::size_t stride = static_cast<std::size_t>(img.width) * 3;
  std::vector<Bytef> raw((stride + 1) * img.height + 1);  // one spare byte: detects extra data
  uLongf raw_len = raw.size();
  ASSERT_EQ(
      uncompress(raw.data(), &raw_len, reinterpret_cast<const Bytef*>(idat.data()), idat.size()),
      Z_OK);
  ASSERT_EQ(raw_len, (stride + 1) * img.height) << "decompressed image data has the wrong size";
  img.rgb.assign(stride * img.height, 0);
  for (std::uint32_t y = 0; y < img.height; ++y) {
    const int filter = raw[y * (stride + 1)];
    ASSERT_LE(filter, 4) << "row " << y << ": filter type";
    const Bytef* in = &raw[y * (stride + 1) + 1];
    std::uint8_t* row = &img.rgb[y * stride];
    const std::uint8_t* up = y ? &img.rgb[(y - 1) * stride] : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= 3 ? row[i - 3] : 0, b = up ? up[i] : 0, c = (up && i >= 3) ? up[i - 3] : 0;
      const int pred = filter == 0   ? 0
                       : filter == 1 ? a
                       : filter == 2 ? b
                       : filter == 3 ? (a + b) / 2
                                     : paeth(a, b, c);
      row[i] = static_cast<std::uint8_t>(in[i] + pred);
    }
  }
}

Image load(const fs::path& p)
{
  Image img;
  decode(read_file(p), img);
  return img;
}

// ---- JSON reading (just enough for the data file) ----------------------------------------------

struct Json {
  enum Kind { null, boolean, number, string, array, object } kind = null;
  bool b = false;
  double n = 0;
  std::string s;
  std::vector<Json> a;
  std::vector<std::pair<std::string, Json>> o;

  const Json& operator[](const std::string& key) const
  {
    for (const auto& kv : o)
      if (kv.first == key) return kv.second;
    static const Json none;
    ADD_FAILURE() << "no key " << key;
    return none;
  }
  bool has(const std::string& key) const
  {
    return std::any_of(o.begin(), o.end(), [&](const auto& kv) { return kv.first == key; });
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& t) : t_(t) {}
  Json parse()
  {
    Json v = value();
    ws();
    if (i_ != t_.size()) fail("trailing text");
    return v;
  }
  bool ok() const { return ok_; }

 private:
  void fail(const char* why)
  {
    if (ok_) ADD_FAILURE() << "JSON: " << why << " at offset " << i_;
    ok_ = false;
    i_ = t_.size();
  }
  void ws()
  {
    while (i_ < t_.size() && std::strchr(" \t\r\n", t_[i_])) ++i_;
  }
  bool eat(char c)
  {
    ws();
    if (i_ < t_.size() && t_[i_] == c) return ++i_, true;
    return false;
  }
  bool word(const char* w)
  {
    const std::size_t n = std::strlen(w);
    if (t_.compare(i_, n, w) != 0) return false;
    i_ += n;
    return true;
  }
  std::string str()
  {
    if (!eat('"')) return fail("expected a string"), "";
    std::string s;
    while (i_ < t_.size() && t_[i_] != '"') {
      char c = t_[i_++];
      if (c == '\\' && i_ < t_.size()) {
        c = t_[i_++];
        if (c == 'n') c = '\n';
        else if (c == 't') c = '\t';
        else if (c == 'u') {  // the writer only escapes control characters this way
          c = static_cast<char>(std::strtol(t_.substr(i_, 4).c_str(), nullptr, 16));
          i_ += 4;
        }
      }
      s += c;
    }
    if (!eat('"')) fail("unterminated string");
    return s;
  }
  Json value()
  {
    Json v;
    ws();
    if (i_ >= t_.size()) return fail("unexpected end"), v;
    const char c = t_[i_];
    if (c == '{') {
      v.kind = Json::object;
      ++i_;
      if (eat('}')) return v;
      do {
        std::string k = str();
        if (!eat(':')) return fail("expected ':'"), v;
        v.o.emplace_back(k, value());
      } while (eat(','));
      if (!eat('}')) fail("expected '}'");
    } else if (c == '[') {
      v.kind = Json::array;
      ++i_;
      if (eat(']')) return v;
      do v.a.push_back(value());
      while (eat(','));
      if (!eat(']')) fail("expected ']'");
    } else if (c == '"') {
      v.kind = Json::string;
      v.s = str();
    } else if (word("true")) {
      v.kind = Json::boolean;
      v.b = true;
    } else if (word("false")) {
      v.kind = Json::boolean;
    } else if (word("null")) {
      v.kind = Json::null;
    } else {
      char* end = nullptr;
      v.kind = Json::number;
      v.n = std::strtod(t_.c_str() + i_, &end);
      if (end == t_.c_str() + i_) return fail("bad value"), v;
      i_ = static_cast<std::size_t>(end - t_.c_str());
    }
    return v;
  }
  const std::string& t_;
  std::size_t i_ = 0;
  bool ok_ = true;
};

Json load_json(const fs::path& p)
{
  const std::string text = read_file(p);
  JsonParser parser(text);
  Json j = parser.parse();
  EXPECT_TRUE(parser.ok()) << p;
  return j;
}

// Same bits (so -0.0 differs from 0.0); a null in the file stands for any NaN or infinity.
void expect_same_values(const Json& arr, const std::vector<double>& want, const char* what)
{
  ASSERT_EQ(arr.kind, Json::array) << what;
  ASSERT_EQ(arr.a.size(), want.size()) << what;
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (!std::isfinite(want[i])) {
      EXPECT_EQ(arr.a[i].kind, Json::null) << what << "[" << i << "]";
      continue;
    }
    ASSERT_EQ(arr.a[i].kind, Json::number) << what << "[" << i << "]";
    EXPECT_EQ(std::memcmp(&arr.a[i].n, &want[i], sizeof(double)), 0)
        << what << "[" << i << "]: " << arr.a[i].n << " in the file, " << want[i] << " plotted";
  }
}

// ---- figures -----------------------------------------------------------------------------------

Figure residual_figure()
{
  Figure f;
  f.title = "Residuals before calibration";
  f.xlabel = "shear rate [1/s]";
  f.ylabel = "relative residual";
  f.logx = true;
  f.zero_line = true;
  Series a;
  a.label = "settling velocity";
  a.rgb = 0xd62728;
  Series b;
  b.label = "packing fraction";
  b.rgb = 0x2ca02c;
  b.line = true;
  for (int i = 0; i < 12; ++i) {
    const double x = std::pow(10.0, -2.0 + 0.4 * i);
    a.x.push_back(x);
    a.y.push_back(0.2 * std::sin(0.9 * i) + 0.05);
    a.yerr.push_back(0.03 + 0.01 * (i % 3));
    b.x.push_back(x * 1.3);
    b.y.push_back(-0.15 + 0.025 * i);
  }
  f.series = {a, b};
  return f;
}

// Colour tolerance for counting a series' pixels: 8 of 255 per channel. Agg anti-aliases every
// edge, so only pixels fully inside a marker or line have the exact colour; 8 admits those
// (and rounding in the blend) but not the white background, the grid (0xe6e6e6) or another
// series' colour (the closest pair used here differ by more than 40 in some channel).
constexpr int kColourTol = 8;

TEST(Plot, PngIsValidRgbOfRequestedSizeWithSeriesInTheirColours)
{
  const fs::path dir = out_dir("valid");
  Figure f = residual_figure();
  f.width = 640;
  f.height = 480;
  const fs::path p = dir / "residuals_before.png";
  cakeflow::plot::write_png(f, p.string());
  const Image img = load(p);
  EXPECT_EQ(img.width, 640u);
  EXPECT_EQ(img.height, 480u);
  ASSERT_EQ(img.rgb.size(), 640u * 480u * 3u);
  EXPECT_EQ(img.at(0, 0), 0xffffffu) << "white background";
  // Counts: 12 markers of ~5 px radius give several hundred pixels, the line ~700 px long at
  // ~2 px width over a hundred; the bounds are a tenth of that, so layout changes do not matter.
  EXPECT_GT(img.count(0xd62728, kColourTol), 50u) << "markers of the first series";
  EXPECT_GT(img.count(0x2ca02c, kColourTol), 50u) << "line of the second series";
  EXPECT_GT(img.count(0x000000, 60), 500u) << "frame, ticks and text";
  EXPECT_EQ(dir_entries(dir),
            (std::vector<std::string>{"residuals_before.json", "residuals_before.png"}))
      << "the data file beside the figure, and no temporary file";
}

TEST(Plot, SameFigureGivesSameBytesWithoutTimestamps)
{
  const fs::path dir = out_dir("deterministic");
  cakeflow::plot::write_png(residual_figure(), (dir / "a.png").string());
  cakeflow::plot::write_png(residual_figure(), (dir / "b.png").string());
  // Exact: the same data and the same matplotlib must give the same file (no date, no version).
  EXPECT_EQ(read_file(dir / "a.png"), read_file(dir / "b.png"));
  for (const std::string& c : load(dir / "a.png").chunks)
    EXPECT_TRUE(c == "IHDR" || c == "IDAT" || c == "IEND") << "chunk " << c << " (metadata?)";
}

TEST(Plot, DataFileHoldsThePlottedValuesExactly)
{
  const fs::path dir = out_dir("data");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Figure f;
  f.title = "Parity: \"quoted\" and a\ttab, \xc2\xb5m and a bad byte \xff";
  f.xlabel = "measured";
  f.ylabel = "model";
  f.diagonal = true;
  Series s;
  s.label = "cases";
  s.rgb = 0x9467bd;
  // Values whose shortest decimal forms need all 17 digits, extremes and specials.
  s.x = {0.1,
         1.0 / 3.0,
         2.0 / 3.0 * 1e-17,
         6.02214076e23,
         -0.0,
         4.9406564584124654e-324,
         1.7976931348623157e308,
         nan};
  s.y = {0.1 + 0.2, std::sqrt(2.0), -1e-300, 1e300, 1.0, 2.0, 3.0, 4.0, 5.0};  // one more than x
  s.yerr = {0.01, inf, -0.02};
  Series l;
  l.line = true;
  l.rgb = 0x000000;
  l.x = {0.0, 1.0};
  l.y = {0.0, 1.0};
  f.series = {s, l};
  const fs::path p = dir / "parity.png";
  cakeflow::plot::write_png(f, p.string());
  ASSERT_EQ(cakeflow::plot::data_path(p.string()), (dir / "parity.json").string());

  const Json j = load_json(dir / "parity.json");
  ASSERT_EQ(j.kind, Json::object);
  // Text: control characters become spaces and an invalid byte U+FFFD, as plot.hpp says.
  EXPECT_EQ(j["title"].s, "Parity: \"quoted\" and a tab, \xc2\xb5m and a bad byte \xef\xbf\xbd");
  EXPECT_EQ(j["xlabel"].s, "measured");
  EXPECT_EQ(j["ylabel"].s, "model");
  EXPECT_FALSE(j["logx"].b);
  EXPECT_FALSE(j["zero_line"].b);
  EXPECT_TRUE(j["diagonal"].b);
  EXPECT_EQ(j["width"].n, 800);
  EXPECT_EQ(j["height"].n, 600);
  ASSERT_EQ(j["series"].a.size(), 2u);
  const Json& js = j["series"].a[0];
  EXPECT_EQ(js["label"].s, "cases");
  EXPECT_EQ(js["color"].s, "#9467bd");
  EXPECT_FALSE(js["line"].b);
  // Tolerance zero: %.17g reads back to the same double, so the file is the plotted data.
  expect_same_values(js["x"], s.x, "x");
  expect_same_values(js["y"], s.y, "y");
  expect_same_values(js["yerr"], s.yerr, "yerr");
  EXPECT_EQ(j["series"].a[1]["color"].s, "#000000");
  EXPECT_TRUE(j["series"].a[1]["line"].b);
  EXPECT_EQ(load(p).width, 800u) << "the figure itself, default size";
  EXPECT_EQ(cakeflow::plot::data_path("fig"), "fig.json");
}

TEST(Plot, ReplacesAnExistingFigureWhole)
{
  const fs::path dir = out_dir("overwrite");
  const fs::path p = dir / "parity.png";
  write_file(p, "old contents");
  write_file(dir / "parity.json", "old data");
  cakeflow::plot::write_png(residual_figure(), p.string());
  EXPECT_EQ(load(p).height, 600u);
  EXPECT_EQ(load_json(dir / "parity.json")["title"].s, "Residuals before calibration");
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"parity.json", "parity.png"}));
}

TEST(Plot, DegenerateDataStillGivesAFigureOfTheRequestedSize)
{
  const fs::path dir = out_dir("degenerate");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Figure> figs;

  Figure all_nan;  // all-NaN series next to an empty one, log axis and every reference line on
  all_nan.logx = all_nan.zero_line = all_nan.diagonal = true;
  Series n;
  n.x = {nan, inf, -1.0};
  n.y = {nan, nan, -inf};
  n.yerr = {nan, nan, nan};
  n.label = "nan";
  all_nan.series = {n, Series{}};
  figs.push_back(all_nan);

  figs.push_back(Figure{});  // nothing at all

  Figure one;  // one point, lengths mismatched, error bar of inf
  Series o;
  o.x = {3.0, 4.0};
  o.y = {5.0};
  o.yerr = {inf};
  o.label = "one";
  o.rgb = 0x17becf;
  one.series = {o};
  figs.push_back(one);

  Figure flat;  // all-equal values, a line series of one value, huge and tiny magnitudes, '$'
  Series fl;
  fl.x = {2.0, 2.0, 2.0};
  fl.y = {7.0, 7.0, 7.0};
  fl.line = true;
  fl.label = "costs $5 and $6";  // '$' would start matplotlib's math mode if not escaped
  Series big;
  big.x = {1e-300, 1e300, -1e308};
  big.y = {1e-300, 5e299, 1e308};
  flat.series = {fl, big};
  flat.title = std::string("non-ASCII: \xc2\xb5m, tab\there, a lone $");
  figs.push_back(flat);

  Figure small = one;
  small.width = 64;
  small.height = 64;
  small.title = "a title much wider than the figure itself";
  figs.push_back(small);

  for (std::size_t i = 0; i < figs.size(); ++i) {
    const fs::path p = dir / ("fig" + std::to_string(i) + ".png");
    ASSERT_NO_THROW(cakeflow::plot::write_png(figs[i], p.string())) << i;
    const Image img = load(p);
    EXPECT_EQ(img.width, static_cast<std::uint32_t>(figs[i].width)) << i;
    EXPECT_EQ(img.height, static_cast<std::uint32_t>(figs[i].height)) << i;
  }
  // One marker of ~5 px radius is ~60 px; 10 leaves room for anti-aliasing.
  EXPECT_GT(load(dir / "fig2.png").count(0x17becf, kColourTol), 10u) << "the single point is drawn";
}

TEST(Plot, SizeOutsideRangeThrowsInvalidArgumentAndWritesNothing)
{
  const fs::path dir = out_dir("bad_size");
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{0, 600}, {63, 600}, {800, 16385}}) {
    Figure bad;
    bad.width = w;
    bad.height = h;
    EXPECT_THROW(cakeflow::plot::write_png(bad, (dir / "bad.png").string()), std::invalid_argument)
        << w << "x" << h;
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Plot, UnwritablePathThrowsNamingTheFigureAndLeavesNoPartialFile)
{
  const fs::path dir = out_dir("unwritable");
  const Figure f = residual_figure();
  write_file(dir / "file", "x");
  // Parent is a regular file (fails even as root): the data file cannot be written.
  std::string msg = failure_of(f, dir / "file" / "out.png");
  EXPECT_NE(msg.find((dir / "file" / "out.png").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("Residuals before calibration"), std::string::npos) << msg;
  EXPECT_NE(msg.find("data file"), std::string::npos) << msg;
  // Parent does not exist.
  msg = failure_of(f, dir / "missing" / "out.png");
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  // Target is a directory: the PNG is drawn under a temporary name, the rename fails, and the
  // temporary must be removed; the data file (adir.json) stays.
  fs::create_directories(dir / "adir");
  msg = failure_of(f, dir / "adir");
  EXPECT_NE(msg.find("cannot rename"), std::string::npos) << msg;
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"adir", "adir.json", "file"}));
  EXPECT_TRUE(fs::is_empty(dir / "adir"));
  EXPECT_EQ(read_file(dir / "file"), "x");
}

TEST(Plot, MissingScriptGivesAClearErrorAndKeepsTheData)
{
  const fs::path dir = out_dir("no_script");
  const fs::path p = dir / "parity.png";
  write_file(p, "old figure");
  const ScopedEnv env("CAKEFLOW_PLOT_SCRIPT", (dir / "nowhere" / "plot_figure.py").string());
  const std::string msg = failure_of(residual_figure(), p);
  EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("Residuals before calibration"), std::string::npos) << msg;
  EXPECT_NE(msg.find((dir / "nowhere" / "plot_figure.py").string() + " is not a file"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("its data is in " + (dir / "parity.json").string()), std::string::npos) << msg;
  EXPECT_EQ(read_file(p), "old figure") << "a failed figure leaves the old one as it was";
  EXPECT_EQ(load_json(dir / "parity.json")["series"].a.size(), 2u);
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"parity.json", "parity.png"}));
}

TEST(Plot, MissingPythonGivesAClearError)
{
  const fs::path dir = out_dir("no_python");
  const ScopedEnv env("CAKEFLOW_PYTHON", (dir / "no" / "python3").string());
  const std::string msg = failure_of(residual_figure(), dir / "fig.png");
  EXPECT_NE(msg.find("cannot run " + (dir / "no" / "python3").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("No such file"), std::string::npos) << msg;
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"fig.json"}));
}

TEST(Plot, MissingMatplotlibIsNamedInTheError)
{
  const fs::path dir = out_dir("no_matplotlib");
  // python3 without site-packages (-S) and isolated (-I) cannot import matplotlib: the real
  // script's own check must say so. (PATH's python3 or Debian's, whichever is there.)
  const fs::path py = dir / "bare_python3";
  write_file(py,
             "#!/bin/sh\n"
             "if [ -x /usr/bin/python3 ]; then exec /usr/bin/python3 -I -S \"$@\"; fi\n"
             "exec python3 -I -S \"$@\"\n",
             true);
  const ScopedEnv env("CAKEFLOW_PYTHON", py.string());
  const std::string msg = failure_of(residual_figure(), dir / "fig.png");
  EXPECT_NE(msg.find("matplotlib is not available"), std::string::npos) << msg;
  EXPECT_NE(msg.find("python3-matplotlib"), std::string::npos) << msg;
  EXPECT_NE(msg.find("status 3"), std::string::npos) << msg;
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"bare_python3", "fig.json"}));
}

TEST(Plot, FailingScriptReportsItsStatusAndMessage)
{
  const fs::path dir = out_dir("script_fails");
  const fs::path script = dir / "failing.py";
  write_file(script,
             "import sys\n"
             "open(sys.argv[2], 'wb').write(b'half a png')\n"  // a partial file must not survive
             "sys.stderr.write('plot_figure.py: something broke\\n')\n"
             "sys.exit(1)\n");
  const ScopedEnv env("CAKEFLOW_PLOT_SCRIPT", script.string());
  const std::string msg = failure_of(residual_figure(), dir / "fig.png");
  EXPECT_NE(msg.find("exited with status 1: plot_figure.py: something broke"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find((dir / "fig.png").string()), std::string::npos) << msg;
  EXPECT_EQ(dir_entries(dir), (std::vector<std::string>{"failing.py", "fig.json"}));
}

// Example figures for a look by eye (build/.../tests/out/plot/example/); checked for size only.
TEST(Plot, ExampleFigures)
{
  const fs::path dir = out_dir("example");
  cakeflow::plot::write_png(residual_figure(), (dir / "residuals.png").string());
  EXPECT_EQ(load(dir / "residuals.png").width, 800u);

  Figure m;  // four marker shapes, small values, a wide log range
  m.title = "Four series";
  m.xlabel = "x";
  m.ylabel = "y";
  m.logx = true;
  const unsigned colours[4] = {0x1f77b4, 0xff7f0e, 0x2ca02c, 0xd62728};
  for (int k = 0; k < 4; ++k) {
    Series s;
    s.label = "series " + std::to_string(k);
    s.rgb = colours[k];
    for (int i = 0; i <= 16; ++i) {
      s.x.push_back(std::pow(10.0, -8.0 + i));
      s.y.push_back(1e-4 * (k + 1) * (1.0 + 0.3 * std::sin(i + k)));
    }
    m.series.push_back(s);
  }
  m.width = 1000;
  m.height = 500;
  cakeflow::plot::write_png(m, (dir / "four.png").string());
  const Image img = load(dir / "four.png");
  EXPECT_EQ(img.width, 1000u);
  EXPECT_EQ(img.height, 500u);
  for (unsigned c : colours) EXPECT_GT(img.count(c, kColourTol), 50u) << std::hex << c;
}

}  // namespace
