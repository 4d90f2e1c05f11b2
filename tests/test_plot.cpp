// tests/test_plot.cpp -- the PNG plotting module (host/plot.hpp): the file is a valid 8-bit RGB PNG
// of the requested size (decoded here with zlib), the series are drawn in their colours, degenerate
// data does not crash, and a failed write throws and leaves nothing behind.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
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

std::uint32_t be32(const std::string& s, std::size_t at)
{
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}

// A decoded PNG: checks the structure (signature, chunk CRCs, IHDR) with gtest assertions.
struct Image {
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3, filters undone (the writer uses filter 0)

  unsigned at(std::uint32_t x, std::uint32_t y) const
  {
    const std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    return (static_cast<unsigned>(p[0]) << 16) | (static_cast<unsigned>(p[1]) << 8) | p[2];
  }
  std::size_t count(unsigned colour) const
  {
    std::size_t n = 0;
    for (std::uint32_t y = 0; y < height; ++y)
      for (std::uint32_t x = 0; x < width; ++x) n += at(x, y) == colour;
    return n;
  }
};

void decode(const std::string& png, Image& img)
{
  ASSERT_GE(png.size(), 8u + 25u + 12u);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string idat;
  bool ihdr = false, iend = false;
  std::size_t at = 8;
  while (at + 12 <= png.size() && !iend) {
    const std::uint32_t len = be32(png, at);
    ASSERT_LE(at + 12 + len, png.size());
    const std::string type = png.substr(at + 4, 4);
    const std::string data = png.substr(at + 8, len);
    const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), len + 4);
    EXPECT_EQ(be32(png, at + 8 + len), static_cast<std::uint32_t>(crc)) << type;
    if (type == "IHDR") {
      EXPECT_EQ(at, 8u) << "IHDR must come first";
      ASSERT_EQ(len, 13u);
      img.width = be32(data, 0);
      img.height = be32(data, 4);
      EXPECT_EQ(data[8], 8);   // bit depth
      EXPECT_EQ(data[9], 2);   // RGB
      EXPECT_EQ(data[10], 0);  // deflate
      EXPECT_EQ(data[11], 0);  // filter method
      EXPECT_EQ(data[12], 0);  // not interlaced
      ihdr = true;
    } else if (type == "IDAT") {
      idat += data;
    } else if (type == "IEND") {
      EXPECT_EQ(len, 0u);
      iend = true;
    }
    at += 12 + len;
  }
  ASSERT_TRUE(ihdr);
  ASSERT_TRUE(iend);
  EXPECT_EQ(at, png.size()) << "bytes after IEND";

  const std::size_t stride = static_cast<std::size_t>(img.width) * 3;
  std::vector<Bytef> raw((stride + 1) * img.height + 1);  // one spare byte: detects extra data
  uLongf raw_len = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &raw_len, reinterpret_cast<const Bytef*>(idat.data()),
                       idat.size()),
            Z_OK);
  ASSERT_EQ(raw_len, (stride + 1) * img.height) << "decompressed image data has the wrong size";
  img.rgb.resize(stride * img.height);
  for (std::uint32_t y = 0; y < img.height; ++y) {
    ASSERT_EQ(raw[y * (stride + 1)], 0) << "row " << y << ": filter type";
    std::copy_n(raw.begin() + y * (stride + 1) + 1, stride, img.rgb.begin() + y * stride);
  }
}

Image load(const fs::path& p)
{
  Image img;
  decode(read_file(p), img);
  return img;
}

std::vector<std::string> dir_entries(const fs::path& dir)
{
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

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

TEST(Plot, WritesValidRgbPngOfRequestedSize)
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
  EXPECT_GT(img.count(0xd62728), 50u) << "markers of the first series";
  EXPECT_GT(img.count(0x2ca02c), 50u) << "line of the second series";
  EXPECT_GT(img.count(0x222222), 500u) << "frame, ticks and text";
  EXPECT_EQ(dir_entries(dir), std::vector<std::string>{"residuals_before.png"}) << "temp file left";
}

TEST(Plot, ParityPlotAndOverwrite)
{
  const fs::path dir = out_dir("parity");
  Figure f;
  f.title = "Parity";
  f.xlabel = "measured";
  f.ylabel = "simulated";
  f.diagonal = true;
  Series s;
  s.label = "cases";
  s.rgb = 0x9467bd;
  for (int i = 0; i < 20; ++i) {
    s.x.push_back(1e4 * (1 + i));
    s.y.push_back(1e4 * (1 + i) * (1 + 0.05 * std::cos(i)));
  }
  f.series = {s};
  const fs::path p = dir / "parity.png";
  std::ofstream(p) << "old contents";
  cakeflow::plot::write_png(f, p.string());
  const Image img = load(p);
  EXPECT_EQ(img.width, 800u);
  EXPECT_EQ(img.height, 600u);
  EXPECT_GT(img.count(0x9467bd), 100u);
}

TEST(Plot, DegenerateDataDoesNotCrash)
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

  Figure flat;  // all-equal values, a line series of one value, huge and tiny magnitudes
  Series fl;
  fl.x = {2.0, 2.0, 2.0};
  fl.y = {7.0, 7.0, 7.0};
  fl.line = true;
  Series big;
  big.x = {1e-300, 1e300, -1e308};
  big.y = {1e-300, 5e299, 1e308};
  flat.series = {fl, big};
  flat.title = std::string("non-ASCII: \xc2\xb5m, tab\there");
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
  EXPECT_GT(load(dir / "fig2.png").count(0x17becf), 10u) << "the single point is drawn";

  Figure bad;
  bad.width = 0;
  EXPECT_THROW(cakeflow::plot::write_png(bad, (dir / "bad.png").string()), std::invalid_argument);
}

TEST(Plot, UnwritablePathThrowsAndLeavesNoFile)
{
  const fs::path dir = out_dir("unwritable");
  const Figure f = residual_figure();
  // Parent is a regular file (fails even as root).
  std::ofstream(dir / "file") << "x";
  EXPECT_THROW(cakeflow::plot::write_png(f, (dir / "file" / "out.png").string()),
               std::runtime_error);
  // Parent does not exist.
  EXPECT_THROW(cakeflow::plot::write_png(f, (dir / "missing" / "out.png").string()),
               std::runtime_error);
  // Target is a directory: the temporary file is written, the rename fails, and it must be removed.
  fs::create_directories(dir / "adir");
  EXPECT_THROW(cakeflow::plot::write_png(f, (dir / "adir").string()), std::runtime_error);
  std::vector<std::string> left = dir_entries(dir);
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"adir", "file"}));
  EXPECT_TRUE(fs::is_empty(dir / "adir"));
  EXPECT_EQ(read_file(dir / "file"), "x");
}

// Example figures for a look by eye (build/.../tests/out/plot/example/); checked for size only.
TEST(Plot, ExampleFigures)
{
  const fs::path dir = out_dir("example");
  cakeflow::plot::write_png(residual_figure(), (dir / "residuals.png").string());
  EXPECT_EQ(load(dir / "residuals.png").width, 800u);

  Figure m;  // four marker shapes, small values (scientific labels), a wide log range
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
  for (unsigned c : colours) EXPECT_GT(img.count(c), 50u) << std::hex << c;
}

}  // namespace
