// host/plot.cpp -- PNG figures: a small anti-aliased rasteriser, an embedded bitmap font, nice
// ticks, and a PNG encoder on zlib. See plot.hpp.
#include "plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <zlib.h>

#include "output.hpp"

namespace cakeflow::plot {

namespace {

// ---- font --------------------------------------------------------------------------------------

// 5x7 glyphs (rows 0-6 above the baseline) plus a 2-row descender (rows 7-8), ASCII 32-126.
// One byte per row, bit 4 = leftmost column. Drawn in 6 x 11 cells (1 column, 2 rows of spacing).
constexpr int kGlyphW = 5;
constexpr int kGlyphRows = 9;
constexpr int kCellW = 6;
constexpr int kCap = 7;  // rows above the baseline

// clang-format off
const std::uint8_t kFont[95][kGlyphRows] = {
    {0x00,0x00,0x00,0x00,0x00,0x00,0x00,0x00,0x00},  // space
    {0x04,0x04,0x04,0x04,0x04,0x00,0x04,0x00,0x00},  // !
    {0x0A,0x0A,0x0A,0x00,0x00,0x00,0x00,0x00,0x00},  // "
    {0x0A,0x0A,0x1F,0x0A,0x1F,0x0A,0x0A,0x00,0x00},  // #
    {0x04,0x0F,0x14,0x0E,0x05,0x1E,0x04,0x00,0x00},  // $
    {0x18,0x19,0x02,0x04,0x08,0x13,0x03,0x00,0x00},  // %
    {0x0C,0x12,0x14,0x08,0x15,0x12,0x0D,0x00,0x00},  // &
    {0x04,0x04,0x08,0x00,0x00,0x00,0x00,0x00,0x00},  // '
    {0x02,0x04,0x08,0x08,0x08,0x04,0x02,0x00,0x00},  // (
    {0x08,0x04,0x02,0x02,0x02,0x04,0x08,0x00,0x00},  // )
    {0x00,0x04,0x15,0x0E,0x15,0x04,0x00,0x00,0x00},  // *
    {0x00,0x04,0x04,0x1F,0x04,0x04,0x00,0x00,0x00},  // +
    {0x00,0x00,0x00,0x00,0x00,0x0C,0x04,0x08,0x00},  // ,
    {0x00,0x00,0x00,0x1F,0x00,0x00,0x00,0x00,0x00},  // -
    {0x00,0x00,0x00,0x00,0x00,0x0C,0x0C,0x00,0x00},  // .
    {0x00,0x01,0x02,0x04,0x08,0x10,0x00,0x00,0x00},  // /
    {0x0E,0x11,0x13,0x15,0x19,0x11,0x0E,0x00,0x00},  // 0
    {0x04,0x0C,0x04,0x04,0x04,0x04,0x0E,0x00,0x00},  // 1
    {0x0E,0x11,0x01,0x02,0x04,0x08,0x1F,0x00,0x00},  // 2
    {0x1F,0x02,0x04,0x02,0x01,0x11,0x0E,0x00,0x00},  // 3
    {0x02,0x06,0x0A,0x12,0x1F,0x02,0x02,0x00,0x00},  // 4
    {0x1F,0x10,0x1E,0x01,0x01,0x11,0x0E,0x00,0x00},  // 5
    {0x06,0x08,0x10,0x1E,0x11,0x11,0x0E,0x00,0x00},  // 6
    {0x1F,0x01,0x02,0x04,0x08,0x08,0x08,0x00,0x00},  // 7
    {0x0E,0x11,0x11,0x0E,0x11,0x11,0x0E,0x00,0x00},  // 8
    {0x0E,0x11,0x11,0x0F,0x01,0x02,0x0C,0x00,0x00},  // 9
    {0x00,0x0C,0x0C,0x00,0x0C,0x0C,0x00,0x00,0x00},  // :
    {0x00,0x0C,0x0C,0x00,0x0C,0x04,0x08,0x00,0x00},  // ;
    {0x02,0x04,0x08,0x10,0x08,0x04,0x02,0x00,0x00},  // <
    {0x00,0x00,0x1F,0x00,0x1F,0x00,0x00,0x00,0x00},  // =
    {0x08,0x04,0x02,0x01,0x02,0x04,0x08,0x00,0x00},  // >
    {0x0E,0x11,0x01,0x02,0x04,0x00,0x04,0x00,0x00},  // ?
    {0x0E,0x11,0x01,0x0D,0x15,0x15,0x0E,0x00,0x00},  // @
    {0x0E,0x11,0x11,0x1F,0x11,0x11,0x11,0x00,0x00},  // A
    {0x1E,0x11,0x11,0x1E,0x11,0x11,0x1E,0x00,0x00},  // B
    {0x0E,0x11,0x10,0x10,0x10,0x11,0x0E,0x00,0x00},  // C
    {0x1C,0x12,0x11,0x11,0x11,0x12,0x1C,0x00,0x00},  // D
    {0x1F,0x10,0x10,0x1E,0x10,0x10,0x1F,0x00,0x00},  // E
    {0x1F,0x10,0x10,0x1E,0x10,0x10,0x10,0x00,0x00},  // F
    {0x0E,0x11,0x10,0x17,0x11,0x11,0x0F,0x00,0x00},  // G
    {0x11,0x11,0x11,0x1F,0x11,0x11,0x11,0x00,0x00},  // H
    {0x0E,0x04,0x04,0x04,0x04,0x04,0x0E,0x00,0x00},  // I
    {0x07,0x02,0x02,0x02,0x02,0x12,0x0C,0x00,0x00},  // J
    {0x11,0x12,0x14,0x18,0x14,0x12,0x11,0x00,0x00},  // K
    {0x10,0x10,0x10,0x10,0x10,0x10,0x1F,0x00,0x00},  // L
    {0x11,0x1B,0x15,0x15,0x11,0x11,0x11,0x00,0x00},  // M
    {0x11,0x11,0x19,0x15,0x13,0x11,0x11,0x00,0x00},  // N
    {0x0E,0x11,0x11,0x11,0x11,0x11,0x0E,0x00,0x00},  // O
    {0x1E,0x11,0x11,0x1E,0x10,0x10,0x10,0x00,0x00},  // P
    {0x0E,0x11,0x11,0x11,0x15,0x12,0x0D,0x00,0x00},  // Q
    {0x1E,0x11,0x11,0x1E,0x14,0x12,0x11,0x00,0x00},  // R
    {0x0F,0x10,0x10,0x0E,0x01,0x01,0x1E,0x00,0x00},  // S
    {0x1F,0x04,0x04,0x04,0x04,0x04,0x04,0x00,0x00},  // T
    {0x11,0x11,0x11,0x11,0x11,0x11,0x0E,0x00,0x00},  // U
    {0x11,0x11,0x11,0x11,0x11,0x0A,0x04,0x00,0x00},  // V
    {0x11,0x11,0x11,0x15,0x15,0x15,0x0A,0x00,0x00},  // W
    {0x11,0x11,0x0A,0x04,0x0A,0x11,0x11,0x00,0x00},  // X
    {0x11,0x11,0x11,0x0A,0x04,0x04,0x04,0x00,0x00},  // Y
    {0x1F,0x01,0x02,0x04,0x08,0x10,0x1F,0x00,0x00},  // Z
    {0x0E,0x08,0x08,0x08,0x08,0x08,0x0E,0x00,0x00},  // [
    {0x00,0x10,0x08,0x04,0x02,0x01,0x00,0x00,0x00},  // backslash
    {0x0E,0x02,0x02,0x02,0x02,0x02,0x0E,0x00,0x00},  // ]
    {0x04,0x0A,0x11,0x00,0x00,0x00,0x00,0x00,0x00},  // ^
    {0x00,0x00,0x00,0x00,0x00,0x00,0x00,0x1F,0x00},  // _
    {0x08,0x04,0x02,0x00,0x00,0x00,0x00,0x00,0x00},  // `
    {0x00,0x00,0x0E,0x01,0x0F,0x11,0x0F,0x00,0x00},  // a
    {0x10,0x10,0x16,0x19,0x11,0x11,0x1E,0x00,0x00},  // b
    {0x00,0x00,0x0E,0x10,0x10,0x11,0x0E,0x00,0x00},  // c
    {0x01,0x01,0x0D,0x13,0x11,0x11,0x0F,0x00,0x00},  // d
    {0x00,0x00,0x0E,0x11,0x1F,0x10,0x0E,0x00,0x00},  // e
    {0x06,0x09,0x08,0x1C,0x08,0x08,0x08,0x00,0x00},  // f
    {0x00,0x00,0x0F,0x11,0x11,0x11,0x0F,0x01,0x0E},  // g
    {0x10,0x10,0x16,0x19,0x11,0x11,0x11,0x00,0x00},  // h
    {0x04,0x00,0x0C,0x04,0x04,0x04,0x0E,0x00,0x00},  // i
    {0x02,0x00,0x06,0x02,0x02,0x02,0x02,0x12,0x0C},  // j
    {0x10,0x10,0x12,0x14,0x18,0x14,0x12,0x00,0x00},  // k
    {0x0C,0x04,0x04,0x04,0x04,0x04,0x0E,0x00,0x00},  // l
    {0x00,0x00,0x1A,0x15,0x15,0x15,0x15,0x00,0x00},  // m
    {0x00,0x00,0x16,0x19,0x11,0x11,0x11,0x00,0x00},  // n
    {0x00,0x00,0x0E,0x11,0x11,0x11,0x0E,0x00,0x00},  // o
    {0x00,0x00,0x1E,0x11,0x11,0x11,0x1E,0x10,0x10},  // p
    {0x00,0x00,0x0F,0x11,0x11,0x11,0x0F,0x01,0x01},  // q
    {0x00,0x00,0x16,0x19,0x10,0x10,0x10,0x00,0x00},  // r
    {0x00,0x00,0x0F,0x10,0x0E,0x01,0x1E,0x00,0x00},  // s
    {0x08,0x08,0x1C,0x08,0x08,0x09,0x06,0x00,0x00},  // t
    {0x00,0x00,0x11,0x11,0x11,0x13,0x0D,0x00,0x00},  // u
    {0x00,0x00,0x11,0x11,0x11,0x0A,0x04,0x00,0x00},  // v
    {0x00,0x00,0x11,0x11,0x15,0x15,0x0A,0x00,0x00},  // w
    {0x00,0x00,0x11,0x0A,0x04,0x0A,0x11,0x00,0x00},  // x
    {0x00,0x00,0x11,0x11,0x11,0x11,0x0F,0x01,0x0E},  // y
    {0x00,0x00,0x1F,0x02,0x04,0x08,0x1F,0x00,0x00},  // z
    {0x03,0x04,0x04,0x08,0x04,0x04,0x03,0x00,0x00},  // {
    {0x04,0x04,0x04,0x04,0x04,0x04,0x04,0x00,0x00},  // |
    {0x18,0x04,0x04,0x02,0x04,0x04,0x18,0x00,0x00},  // }
    {0x00,0x00,0x08,0x15,0x02,0x00,0x00,0x00,0x00},  // ~
};
// clang-format on

// Text as the font can draw it: one glyph per code point, '?' for anything outside ASCII 32-126
// (a UTF-8 sequence becomes one '?'), tabs and other controls become spaces.
std::string printable(const std::string& s)
{
  std::string out;
  out.reserve(s.size());
  for (unsigned char c : s) {
    if (c >= 32 && c < 127) out += static_cast<char>(c);
    else if (c < 32 || c == 127) out += ' ';
    else if ((c & 0xC0) != 0x80) out += '?';  // lead byte of a multi-byte sequence
  }
  return out;
}

int text_width(const std::string& s, int scale)
{
  return s.empty() ? 0 : (static_cast<int>(s.size()) * kCellW - 1) * scale;
}

// ---- canvas ------------------------------------------------------------------------------------

double clamp01(double v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }

class Canvas {
 public:
  Canvas(int w, int h) : w_(w), h_(h), px_(static_cast<std::size_t>(w) * h * 3, 255) { no_clip(); }

  int width() const { return w_; }
  int height() const { return h_; }
  const std::vector<std::uint8_t>& pixels() const { return px_; }

  void clip(int x0, int y0, int x1, int y1)  // half-open [x0, x1) x [y0, y1)
  {
    cx0_ = std::max(0, x0);
    cy0_ = std::max(0, y0);
    cx1_ = std::min(w_, x1);
    cy1_ = std::min(h_, y1);
  }
  void no_clip() { clip(0, 0, w_, h_); }

  // Blends colour rgb with opacity a into pixel (x, y).
  void put(int x, int y, unsigned rgb, double a = 1.0)
  {
    if (x < cx0_ || x >= cx1_ || y < cy0_ || y >= cy1_ || !(a > 0)) return;
    a = std::min(a, 1.0);
    std::uint8_t* p = &px_[(static_cast<std::size_t>(y) * w_ + x) * 3];
    const unsigned c[3] = {(rgb >> 16) & 0xFFu, (rgb >> 8) & 0xFFu, rgb & 0xFFu};
    for (int k = 0; k < 3; ++k)
      p[k] = static_cast<std::uint8_t>(std::lround(p[k] + a * (static_cast<double>(c[k]) - p[k])));
  }

  void fill_rect(int x, int y, int w, int h, unsigned rgb)
  {
    for (int j = std::max(y, cy0_); j < std::min(y + h, cy1_); ++j)
      for (int i = std::max(x, cx0_); i < std::min(x + w, cx1_); ++i) put(i, j, rgb);
  }

  void rect_outline(int x, int y, int w, int h, unsigned rgb)
  {
    fill_rect(x, y, w, 1, rgb);
    fill_rect(x, y + h - 1, w, 1, rgb);
    fill_rect(x, y, 1, h, rgb);
    fill_rect(x + w - 1, y, 1, h, rgb);
  }

  // Anti-aliased shape: cov(px, py) is the coverage of the pixel centred at (px, py), evaluated
  // over the pixels of the bounding box [x0, x1] x [y0, y1] (continuous coordinates).
  template <class Cov>
  void shade(double x0, double y0, double x1, double y1, unsigned rgb, Cov cov)
  {
    if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(x1) && std::isfinite(y1))) return;
    const int i0 = std::max(cx0_, static_cast<int>(std::floor(std::max(x0, -1.0))));
    const int j0 = std::max(cy0_, static_cast<int>(std::floor(std::max(y0, -1.0))));
    const int i1 = std::min(cx1_ - 1, static_cast<int>(std::ceil(std::min(x1, 1e6))));
    const int j1 = std::min(cy1_ - 1, static_cast<int>(std::ceil(std::min(y1, 1e6))));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double a = cov(i + 0.5, j + 0.5);
        if (a > 0) put(i, j, rgb, a);
      }
  }

  // Segment of the given width with round caps.
  void line(double x0, double y0, double x1, double y1, double width, unsigned rgb)
  {
    const double hw = 0.5 * width, m = hw + 1.0;
    const double dx = x1 - x0, dy = y1 - y0, len2 = dx * dx + dy * dy;
    shade(std::min(x0, x1) - m, std::min(y0, y1) - m, std::max(x0, x1) + m, std::max(y0, y1) + m,
          rgb, [&](double px, double py) {
            double t = len2 > 0 ? ((px - x0) * dx + (py - y0) * dy) / len2 : 0.0;
            t = std::clamp(t, 0.0, 1.0);
            const double ex = px - (x0 + t * dx), ey = py - (y0 + t * dy);
            return clamp01(hw + 0.5 - std::sqrt(ex * ex + ey * ey));
          });
  }

  // Polyline, optionally dashed (dash > 0: dash on, gap off, in pixels along the path).
  void polyline(const std::vector<std::array<double, 2>>& p, double width, unsigned rgb,
                double dash = 0, double gap = 0)
  {
    if (dash <= 0) {
      for (std::size_t i = 1; i < p.size(); ++i)
        line(p[i - 1][0], p[i - 1][1], p[i][0], p[i][1], width, rgb);
      return;
    }
    double phase = 0;  // distance into the current dash+gap period
    const double period = dash + gap;
    for (std::size_t i = 1; i < p.size(); ++i) {
      const double dx = p[i][0] - p[i - 1][0], dy = p[i][1] - p[i - 1][1];
      const double len = std::hypot(dx, dy);
      if (!(len > 0) || !std::isfinite(len)) continue;
      double s = 0;
      while (s < len) {
        const double in_period = std::fmod(phase, period);
        const bool on = in_period < dash;
        const double step = std::min(len - s, on ? dash - in_period : period - in_period);
        if (on) {
          const double a = s / len, b = (s + step) / len;
          line(p[i - 1][0] + a * dx, p[i - 1][1] + a * dy, p[i - 1][0] + b * dx,
               p[i - 1][1] + b * dy, width, rgb);
        }
        s += step;
        phase += step;
      }
    }
  }

  void disc(double cx, double cy, double r, unsigned rgb)
  {
    shade(cx - r - 1, cy - r - 1, cx + r + 1, cy + r + 1, rgb, [&](double px, double py) {
      return clamp01(r + 0.5 - std::hypot(px - cx, py - cy));
    });
  }

  // Filled convex polygon (vertices in either winding order).
  void convex(const std::vector<std::array<double, 2>>& v, unsigned rgb)
  {
    if (v.size() < 3) return;
    double x0 = v[0][0], x1 = x0, y0 = v[0][1], y1 = y0, area = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto& a = v[i];
      const auto& b = v[(i + 1) % v.size()];
      x0 = std::min(x0, a[0]), x1 = std::max(x1, a[0]);
      y0 = std::min(y0, a[1]), y1 = std::max(y1, a[1]);
      area += a[0] * b[1] - b[0] * a[1];
    }
    const double sign = area >= 0 ? 1.0 : -1.0;
    shade(x0 - 1, y0 - 1, x1 + 1, y1 + 1, rgb, [&](double px, double py) {
      double d = std::numeric_limits<double>::infinity();  // signed distance inside
      for (std::size_t i = 0; i < v.size(); ++i) {
        const auto& a = v[i];
        const auto& b = v[(i + 1) % v.size()];
        const double ex = b[0] - a[0], ey = b[1] - a[1], len = std::hypot(ex, ey);
        if (len <= 0) continue;
        d = std::min(d, sign * (ex * (py - a[1]) - ey * (px - a[0])) / len);
      }
      return clamp01(d + 0.5);
    });
  }

  // Text with its top-left corner at (x, y); glyph pixels are scale x scale blocks.
  void text(int x, int y, const std::string& s, int scale, unsigned rgb, bool bold = false)
  {
    for (std::size_t k = 0; k < s.size(); ++k) {
      const unsigned char c = static_cast<unsigned char>(s[k]);
      const std::uint8_t* g = kFont[(c >= 32 && c < 127) ? c - 32 : '?' - 32];
      for (int r = 0; r < kGlyphRows; ++r)
        for (int col = 0; col < kGlyphW; ++col)
          if (g[r] & (0x10 >> col)) {
            const int gx = x + (static_cast<int>(k) * kCellW + col) * scale;
            fill_rect(gx, y + r * scale, scale + (bold ? 1 : 0), scale, rgb);
          }
    }
  }

  // Text rotated 90 degrees counter-clockwise (reads bottom to top); (x, y) is the bottom-left
  // corner of the rotated run (glyph tops face -x, so the run occupies x .. x + 9*scale).
  void text_up(int x, int y, const std::string& s, int scale, unsigned rgb)
  {
    for (std::size_t k = 0; k < s.size(); ++k) {
      const unsigned char c = static_cast<unsigned char>(s[k]);
      const std::uint8_t* g = kFont[(c >= 32 && c < 127) ? c - 32 : '?' - 32];
      for (int r = 0; r < kGlyphRows; ++r)
        for (int col = 0; col < kGlyphW; ++col)
          if (g[r] & (0x10 >> col)) {
            const int u = (static_cast<int>(k) * kCellW + col) * scale;  // along the text
            fill_rect(x + r * scale, y - u - scale, scale, scale, rgb);
          }
    }
  }

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
  int cx0_ = 0, cy0_ = 0, cx1_ = 0, cy1_ = 0;
};

// ---- ranges and ticks --------------------------------------------------------------------------

// Values beyond this are treated like inf: their spans would overflow.
constexpr double kHuge = 1e300;

bool usable(double v) { return std::isfinite(v) && std::fabs(v) < kHuge; }

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v)
  {
    if (!usable(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// An axis: limits in axis units (log10 of the value on a log axis), major ticks with labels, minor
// ticks (log axes only), and the mapping to [0, 1].
struct Axis {
  bool log = false;
  double lo = 0, hi = 1;  // axis units
  std::vector<double> major;  // axis units
  std::vector<std::string> labels;
  std::vector<double> minor;

  double unit(double v) const { return log ? std::log10(v) : v; }
  double frac(double v) const { return (unit(v) - lo) / (hi - lo); }
  double frac_unit(double u) const { return (u - lo) / (hi - lo); }
};

// Data range -> axis limits: degenerate ranges widened, then a 5 % margin on each side.
void set_limits(Axis& ax, Range r)
{
  if (ax.log) {
    Range lr;
    if (!r.empty()) {
      lr.add(std::log10(r.lo));
      lr.add(std::log10(r.hi));
    }
    r = lr;
  }
  double lo = 0, hi = 1;
  if (!r.empty()) {
    lo = r.lo;
    hi = r.hi;
    const double mag = std::max(std::fabs(lo), std::fabs(hi));
    if (!(hi - lo > 1e-12 * mag) || hi - lo < 1e-290) {
      const double d = ax.log ? 0.5 : (mag > 1e-290 ? 0.1 * mag : 1.0);
      const double c = 0.5 * (lo + hi);
      lo = c - d;
      hi = c + d;
    }
  }
  const double m = 0.05 * (hi - lo);
  ax.lo = lo - m;
  ax.hi = hi + m;
}

// Smallest of 1, 2, 5 x 10^k that is >= raw.
double nice_step(double raw)
{
  const double e = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / e;
  return (f <= 1.0 + 1e-9 ? 1.0 : f <= 2.0 + 1e-9 ? 2.0 : f <= 5.0 + 1e-9 ? 5.0 : 10.0) * e;
}

double next_step(double step) { return nice_step(step * 1.5); }

// Shortest fixed-point rendering of v that is within tol of it.
std::string fmt_fixed(double v, double tol)
{
  char buf[64];
  for (int p = 0; p <= 12; ++p) {
    std::snprintf(buf, sizeof buf, "%.*f", p, v);
    if (std::fabs(std::strtod(buf, nullptr) - v) <= tol) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Shortest scientific rendering within tol, compacted: 2.5e+04 -> 2.5e+4, 1e-03 -> 1e-3, 5e+00 -> 5
std::string fmt_sci(double v, double tol)
{
  char buf[64];
  for (int p = 0; p <= 12; ++p) {
    std::snprintf(buf, sizeof buf, "%.*e", p, v);
    if (std::fabs(std::strtod(buf, nullptr) - v) <= tol || p == 12) break;
  }
  std::string s = buf;
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e);
  const char sign = s[e + 1];
  std::string digits = s.substr(e + 2);
  digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
  if (digits.empty()) return mant;
  return mant + "e" + (sign == '-' ? "-" : "+") + digits;
}

std::string fmt_zero_aware(double v, double tol, bool sci)
{
  if (std::fabs(v) <= tol) return "0";
  return sci ? fmt_sci(v, tol) : fmt_fixed(v, tol);
}

// Labels for linear ticks: one format for the whole axis.
std::vector<std::string> linear_labels(const std::vector<double>& ticks, double step)
{
  const double tol = step * 1e-6;
  double amax = 0;
  for (double t : ticks) amax = std::max(amax, std::fabs(t));
  bool sci = amax >= 1e5 || (amax > 0 && amax < 1e-3);
  std::vector<std::string> out;
  if (!sci) {
    for (double t : ticks) {
      out.push_back(fmt_zero_aware(t, tol, false));
      if (out.back().size() > 7) sci = true;
    }
  }
  if (sci) {
    out.clear();
    for (double t : ticks) out.push_back(fmt_zero_aware(t, tol, true));
  }
  return out;
}

std::string log_label(double v)
{
  const std::string f = fmt_fixed(v, v * 1e-9);
  if (v >= 1e-3 && v < 1e4 && f.size() <= 6) return f;
  return fmt_sci(v, v * 1e-9);
}

std::vector<double> multiples(double lo, double hi, double step)
{
  std::vector<double> out;
  const double k0 = std::ceil(lo / step - 1e-9), k1 = std::floor(hi / step + 1e-9);
  if (!(k1 - k0 < 1000)) return out;
  for (double k = k0; k <= k1; k += 1) {
    double v = k * step;
    if (std::fabs(v) < step * 1e-9) v = 0;
    out.push_back(v);
  }
  return out;
}

// Do the labels, centred at their ticks along an axis `length` px long, keep `gap` px apart?
// (For a vertical axis pass the label height as every width.)
bool labels_fit(const Axis& ax, double length, int gap, const std::vector<int>& widths)
{
  for (std::size_t i = 1; i < ax.major.size(); ++i) {
    const double d = (ax.frac_unit(ax.major[i]) - ax.frac_unit(ax.major[i - 1])) * length;
    if (d < 0.5 * (widths[i] + widths[i - 1]) + gap) return false;
  }
  return true;
}

// Chooses ticks for an axis `length` px long, about `spacing` px apart, labels `gap` px apart.
// extent(label) is a label's size in pixels along the axis.
template <class Extent>
void make_ticks(Axis& ax, double length, double spacing, int gap, Extent extent)
{
  auto widths_of = [&] {
    std::vector<int> w;
    for (const auto& l : ax.labels) w.push_back(extent(l));
    return w;
  };
  const double span = ax.hi - ax.lo;
  const int target = std::max(2, static_cast<int>(length / spacing));
  if (ax.log) {
    const double d0 = std::ceil(ax.lo - 1e-9), d1 = std::floor(ax.hi + 1e-9);
    if (d1 - d0 >= 1) {  // at least two decades: ticks at 10^k, every `stride` decades
      for (double stride = 1.0;; stride = next_step(stride)) {
        ax.major.clear();
        ax.labels.clear();
        for (double d = std::ceil(ax.lo / stride - 1e-9) * stride; d <= ax.hi + 1e-9; d += stride) {
          ax.major.push_back(d);
          ax.labels.push_back(log_label(std::pow(10.0, d)));
        }
        if (ax.major.size() <= 2 ||
            (ax.major.size() <= 1.5 * target + 1 && labels_fit(ax, length, gap, widths_of()))) {
          ax.minor.clear();
          if (stride == 1.0 && span < 12)
            for (double d = d0 - 1; d <= d1; d += 1)
              for (int m = 2; m <= 9; ++m) {
                const double u = d + std::log10(static_cast<double>(m));
                if (u >= ax.lo && u <= ax.hi) ax.minor.push_back(u);
              }
          return;
        }
      }
    }
    // Under two decades: 1-2-5 ticks if they give at least three, else linear ticks in value.
    ax.major.clear();
    ax.labels.clear();
    for (double d = std::floor(ax.lo) - 1; d <= ax.hi + 1; d += 1)
      for (int m : {1, 2, 5}) {
        const double u = d + std::log10(static_cast<double>(m));
        if (u >= ax.lo - 1e-9 && u <= ax.hi + 1e-9) {
          ax.major.push_back(u);
          ax.labels.push_back(log_label(std::pow(10.0, u)));
        }
      }
    if (ax.major.size() >= 3 && labels_fit(ax, length, gap, widths_of())) {
      for (double d = std::floor(ax.lo) - 1; d <= ax.hi + 1; d += 1)
        for (int m : {3, 4, 6, 7, 8, 9}) {
          const double u = d + std::log10(static_cast<double>(m));
          if (u >= ax.lo && u <= ax.hi) ax.minor.push_back(u);
        }
      return;
    }
    const double vlo = std::pow(10.0, ax.lo), vhi = std::pow(10.0, ax.hi);
    for (double step = nice_step((vhi - vlo) / target);; step = next_step(step)) {
      const std::vector<double> vals = multiples(vlo, vhi, step);
      ax.major.clear();
      for (double v : vals)
        if (v > 0) ax.major.push_back(std::log10(v));
      std::vector<double> pos;
      for (double u : ax.major) pos.push_back(std::pow(10.0, u));
      ax.labels = linear_labels(pos, step);
      if (ax.major.size() <= 2 || labels_fit(ax, length, gap, widths_of())) return;
    }
  }
  for (double step = nice_step(span / target);; step = next_step(step)) {
    ax.major = multiples(ax.lo, ax.hi, step);
    ax.labels = linear_labels(ax.major, step);
    if (ax.major.size() <= 2 || labels_fit(ax, length, gap, widths_of())) return;
  }
}

// ---- figure layout and drawing -----------------------------------------------------------------

struct Point {
  double x, y, err;  // err: half-length of the error bar, NaN for none
};

std::vector<Point> usable_points(const Series& s, bool logx)
{
  std::vector<Point> out;
  const std::size_t n = std::min(s.x.size(), s.y.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double x = s.x[i], y = s.y[i];
    if (!usable(x) || !usable(y) || (logx && !(x > 0))) continue;
    double e = i < s.yerr.size() ? std::fabs(s.yerr[i]) : std::nan("");
    if (!usable(e)) e = std::nan("");
    out.push_back({x, y, e});
  }
  return out;
}

enum class Marker { circle, square, diamond, triangle };

void draw_marker(Canvas& c, Marker m, double x, double y, double r, unsigned rgb)
{
  switch (m) {
    case Marker::circle: c.disc(x, y, r, rgb); break;
    case Marker::square: {
      const double h = 0.9 * r;
      c.convex({{x - h, y - h}, {x + h, y - h}, {x + h, y + h}, {x - h, y + h}}, rgb);
      break;
    }
    case Marker::diamond: {
      const double h = 1.25 * r;
      c.convex({{x, y - h}, {x + h, y}, {x, y + h}, {x - h, y}}, rgb);
      break;
    }
    case Marker::triangle: {
      const double h = 1.3 * r;
      c.convex({{x, y - h}, {x + 0.866 * h, y + 0.5 * h}, {x - 0.866 * h, y + 0.5 * h}}, rgb);
      break;
    }
  }
}

constexpr unsigned kInk = 0x222222;
constexpr unsigned kGrid = 0xe6e6e6;
constexpr unsigned kRefLine = 0x666666;

struct Rendered {
  std::vector<std::uint8_t> rgb;
  std::size_t hidden = 0;       // data points under the legend (legend inside the plot)
  bool legend_fits_right = false;  // a legend right of the plot would take at most 1/3 of the width
};

enum class LegendAt {
  corner,    // the corner of the plot with the fewest data under it
  right,     // right of the plot
  headroom,  // a corner, with the y range raised so the top corners are free of data
};

Rendered render(const Figure& fig, LegendAt legend_at)
{
  const int W = fig.width, H = fig.height;
  Canvas cv(W, H);

  // Text scale and spacings, in pixels.
  const int s = std::clamp(static_cast<int>(std::lround(std::sqrt(double(W) * H) / 350.0)), 1, 4);
  const int cap = kCap * s, line_h = 11 * s, pad = 6 * s, tick = 3 * s + 1, gap = 2 * s;
  const std::string title = printable(fig.title), xlabel = printable(fig.xlabel),
                    ylabel = printable(fig.ylabel);

  // Data.
  std::vector<std::vector<Point>> pts;
  Range xr, yr;
  for (const Series& se : fig.series) {
    pts.push_back(usable_points(se, fig.logx));
    for (const Point& p : pts.back()) {
      xr.add(p.x);
      yr.add(p.y);
      if (!std::isnan(p.err)) {
        yr.add(p.y - p.err);
        yr.add(p.y + p.err);
      }
    }
  }
  if (fig.zero_line) yr.add(0.0);
  if (fig.diagonal) {  // one range for x and y (on a log x axis, only its positive part)
    if (!fig.logx) {
      xr.add(yr.lo), xr.add(yr.hi);
      yr = xr;
    } else {
      if (yr.lo > 0) xr.add(yr.lo);
      if (yr.hi > 0) xr.add(yr.hi);
      yr.add(xr.lo), yr.add(xr.hi);
    }
  }
  Axis ax, ay;
  ax.log = fig.logx;
  set_limits(ax, xr);
  set_limits(ay, yr);

  const auto text_w = [s](const std::string& l) { return text_width(l, s); };
  const auto text_h = [cap](const std::string&) { return cap; };

  // Legend size.
  std::vector<std::size_t> entries;
  int lab_w = 0;
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const std::string l = printable(fig.series[k].label);
    if (l.empty()) continue;
    entries.push_back(k);
    lab_w = std::max(lab_w, text_w(l));
  }
  const int sample_w = 4 * kCellW * s;
  const int bw = pad + sample_w + 2 * gap + lab_w + pad;
  const int bh = pad + static_cast<int>(entries.size()) * line_h - (line_h - cap) + pad;
  const bool legend_right = legend_at == LegendAt::right && !entries.empty();

  // Layout: margins depend on the tick labels, which depend on the plot size; two passes settle it.
  const int top = pad + (title.empty() ? 0 : line_h + gap);
  const int bottom = tick + gap + line_h + (xlabel.empty() ? 0 : gap + line_h) + pad;
  const int left_fixed = pad + (ylabel.empty() ? 0 : line_h + 3 * gap) + tick + gap;
  const int right_min = legend_right ? bw + 2 * pad : 3 * pad;
  if (legend_at == LegendAt::headroom && !entries.empty()) {
    const double f = (bh + 2.0 * pad) / std::max(1, H - top - bottom);
    if (f < 0.5) ay.hi = ay.lo + (ay.hi - ay.lo) / (1.0 - f);
  }
  int left = left_fixed + 4 * kCellW * s, right = right_min;
  for (int pass = 0; pass < 2; ++pass) {
    const int ph = std::max(10, H - top - bottom);
    ay.major.clear(), ay.labels.clear(), ay.minor.clear();
    ax.major.clear(), ax.labels.clear(), ax.minor.clear();
    make_ticks(ay, ph, 32.0 * s, 2 * gap, text_h);
    int yw = 0;
    for (const auto& l : ay.labels) yw = std::max(yw, text_w(l));
    left = left_fixed + yw;
    make_ticks(ax, std::max(10, W - left - right), 55.0 * s, 2 * kCellW * s, text_w);
    const double pw = std::max(10, W - left - right);
    right = 3 * pad;
    for (std::size_t i = 0; i < ax.major.size(); ++i) {  // room for the right half of end labels
      const double to_edge = (1.0 - ax.frac_unit(ax.major[i])) * pw;
      const int need = static_cast<int>(std::ceil(text_w(ax.labels[i]) / 2.0 - to_edge)) + pad;
      right = std::max(right, need);
    }
    right = std::max(std::min(right, W / 4), right_min);
  }
  const int L = left, T = top, R = std::max(L + 10, W - right), B = std::max(T + 10, H - bottom);
  const double pw = R - L, ph = B - T;  // frame at columns L and R, rows T and B
  auto px = [&](double u) { return L + 0.5 + ax.frac_unit(u) * pw; };  // u in axis units
  auto py = [&](double v) { return B + 0.5 - ay.frac_unit(v) * ph; };
  auto pxv = [&](double x) { return px(ax.unit(x)); };

  // Grid.
  for (double u : ax.major) {
    const int c = static_cast<int>(std::floor(px(u)));
    if (c > L && c < R) cv.fill_rect(c, T + 1, 1, B - T - 1, kGrid);
  }
  for (double v : ay.major) {
    const int r = static_cast<int>(std::floor(py(v)));
    if (r > T && r < B) cv.fill_rect(L + 1, r, R - L - 1, 1, kGrid);
  }

  // Data, clipped to the inside of the frame.
  cv.clip(L + 1, T + 1, R, B);
  const double ref_w = std::max(1.0, 0.6 * s);
  if (fig.zero_line && 0.0 >= ay.lo && 0.0 <= ay.hi) {
    const int r = static_cast<int>(std::floor(py(0.0)));
    cv.fill_rect(L + 1, r, R - L - 1, std::max(1, s / 2), kRefLine);
  }
  if (fig.diagonal) {
    std::vector<std::array<double, 2>> d;
    for (int i = 0; i <= 200; ++i) {
      const double u = ax.lo + (ax.hi - ax.lo) * i / 200.0;
      const double v = ax.log ? std::pow(10.0, u) : u;
      d.push_back({px(u), py(v)});
    }
    cv.polyline(d, ref_w, kRefLine, 6.0 * s, 4.0 * s);
  }
  const double mr = 1.0 + s;  // marker radius
  const double lw = 0.75 * s + 0.5;
  std::vector<std::array<double, 2>> occupied;  // pixel positions of drawn data (legend placement)
  for (std::size_t k = 0; k < fig.series.size(); ++k) {
    const Series& se = fig.series[k];
    const auto& p = pts[k];
    for (const Point& q : p) {
      if (std::isnan(q.err)) continue;
      const double x = pxv(q.x), y0 = py(q.y - q.err), y1 = py(q.y + q.err);
      cv.line(x, y0, x, y1, std::max(1.0, 0.5 * s), se.rgb);
      cv.line(x - mr, y0, x + mr, y0, std::max(1.0, 0.5 * s), se.rgb);
      cv.line(x - mr, y1, x + mr, y1, std::max(1.0, 0.5 * s), se.rgb);
      occupied.push_back({x, y0});
      occupied.push_back({x, y1});
    }
    if (se.line) {
      std::vector<Point> sorted = p;
      std::stable_sort(sorted.begin(), sorted.end(),
                       [](const Point& a, const Point& b) { return a.x < b.x; });
      std::vector<std::array<double, 2>> poly;
      for (const Point& q : sorted) poly.push_back({pxv(q.x), py(q.y)});
      cv.polyline(poly, lw, se.rgb);
      double extent = 0;  // a line through coincident points would be invisible: draw a dot
      for (const auto& q : poly)
        extent = std::max(extent, std::hypot(q[0] - poly[0][0], q[1] - poly[0][1]));
      if (!poly.empty() && extent < 1.0) cv.disc(poly[0][0], poly[0][1], mr, se.rgb);
      for (std::size_t i = 0; i < poly.size(); ++i)
        for (int j = 0; j < (i + 1 < poly.size() ? 8 : 1); ++j) {
          const double t = j / 8.0;
          const auto& a = poly[i];
          const auto& b = poly[std::min(i + 1, poly.size() - 1)];
          occupied.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
        }
    } else {
      const Marker m = static_cast<Marker>(k % 4);
      for (const Point& q : p) {
        draw_marker(cv, m, pxv(q.x), py(q.y), mr, se.rgb);
        occupied.push_back({pxv(q.x), py(q.y)});
      }
    }
  }
  cv.no_clip();

  // Frame, ticks, tick labels.
  cv.rect_outline(L, T, R - L + 1, B - T + 1, kInk);
  for (std::size_t i = 0; i < ax.major.size(); ++i) {
    const int c = static_cast<int>(std::floor(px(ax.major[i])));
    cv.fill_rect(c, B + 1, 1, tick, kInk);
    const int w = text_w(ax.labels[i]);
    cv.text(c - w / 2, B + tick + gap, ax.labels[i], s, kInk);
  }
  for (double u : ax.minor)
    cv.fill_rect(static_cast<int>(std::floor(px(u))), B + 1, 1, tick / 2 + 1, kInk);
  for (std::size_t i = 0; i < ay.major.size(); ++i) {
    const int r = static_cast<int>(std::floor(py(ay.major[i])));
    cv.fill_rect(L - tick, r, tick, 1, kInk);
    const int w = text_w(ay.labels[i]);
    cv.text(L - tick - gap - w, r - cap / 2, ay.labels[i], s, kInk);
  }

  // Axis labels and title.
  if (!xlabel.empty()) {
    const int w = text_w(xlabel);
    const int x = std::clamp(static_cast<int>(L + pw / 2 - w / 2), 0, std::max(0, W - w));
    cv.text(x, B + tick + gap + line_h + gap, xlabel, s, kInk);
  }
  if (!ylabel.empty()) {
    const int w = text_w(ylabel);
    const int y = std::clamp(static_cast<int>(T + ph / 2 + w / 2), std::min(w, H), H);
    cv.text_up(pad, y, ylabel, s, kInk);
  }
  if (!title.empty()) {
    const int w = text_w(title) + 1;
    const int x = std::clamp(static_cast<int>(L + pw / 2 - w / 2), 0, std::max(0, W - w));
    cv.text(x, pad, title, s, kInk, s >= 2);
  }

  // Legend: in the corner of the plot with the fewest data under it, or right of the plot.
  Rendered out;
  out.legend_fits_right = bw + 2 * pad <= W / 3;
  if (!entries.empty()) {
    int bx = W - pad - bw, by = T;
    if (!legend_right) {
      const int inset = pad;
      const std::array<std::array<int, 2>, 4> corners = {{{R - inset - bw, T + inset},
                                                          {L + inset + 1, T + inset},
                                                          {R - inset - bw, B - inset - bh},
                                                          {L + inset + 1, B - inset - bh}}};
      std::size_t best = 0, best_n = std::numeric_limits<std::size_t>::max();
      for (std::size_t c = 0; c < corners.size(); ++c) {
        std::size_t n = 0;
        for (const auto& o : occupied)
          if (o[0] >= corners[c][0] - mr && o[0] <= corners[c][0] + bw + mr &&
              o[1] >= corners[c][1] - mr && o[1] <= corners[c][1] + bh + mr)
            ++n;
        if (n < best_n) best = c, best_n = n;
      }
      bx = corners[best][0];
      by = corners[best][1];
      out.hidden = best_n;
    }
    cv.fill_rect(bx, by, bw, bh, 0xffffff);
    cv.rect_outline(bx, by, bw, bh, 0xbbbbbb);
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const Series& se = fig.series[entries[e]];
      const int ty = by + pad + static_cast<int>(e) * line_h;
      const double cy = ty + cap / 2.0;
      const double x0 = bx + pad, x1 = x0 + sample_w;
      if (se.line) {
        cv.line(x0, cy, x1, cy, lw, se.rgb);
      } else {
        const bool has_err = std::any_of(pts[entries[e]].begin(), pts[entries[e]].end(),
                                         [](const Point& q) { return !std::isnan(q.err); });
        const double xm = 0.5 * (x0 + x1);
        if (has_err) cv.line(xm, cy - 1.6 * mr, xm, cy + 1.6 * mr, std::max(1.0, 0.5 * s), se.rgb);
        draw_marker(cv, static_cast<Marker>(entries[e] % 4), xm, cy, mr, se.rgb);
      }
      cv.text(static_cast<int>(x1) + 2 * gap, ty, printable(se.label), s, kInk);
    }
  }
  out.rgb = cv.pixels();
  return out;
}

// ---- PNG ---------------------------------------------------------------------------------------

void put_be32(std::string& out, std::uint32_t v)
{
  for (int sh = 24; sh >= 0; sh -= 8) out += static_cast<char>((v >> sh) & 0xFFu);
}

void put_chunk(std::string& out, const char type[4], const std::string& data)
{
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.append(type, 4);
  out += data;
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(out.data() + start),
                          static_cast<uInt>(out.size() - start));
  put_be32(out, static_cast<std::uint32_t>(crc));
}

std::string encode_png(const std::vector<std::uint8_t>& rgb, int w, int h)
{
  // Scanlines, each prefixed with filter type 0 (none).
  const std::size_t stride = static_cast<std::size_t>(w) * 3;
  std::vector<Bytef> raw((stride + 1) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) {
    raw[y * (stride + 1)] = 0;
    std::copy_n(rgb.begin() + static_cast<std::ptrdiff_t>(y * stride), stride,
                raw.begin() + static_cast<std::ptrdiff_t>(y * (stride + 1) + 1));
  }
  uLongf zlen = compressBound(static_cast<uLong>(raw.size()));
  std::string z(zlen, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(&z[0]), &zlen, raw.data(),
                           static_cast<uLong>(raw.size()), 6);
  if (rc != Z_OK)
    throw std::runtime_error("plot: zlib compress2 failed (" + std::to_string(rc) + ")");
  z.resize(zlen);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_be32(ihdr, static_cast<std::uint32_t>(w));
  put_be32(ihdr, static_cast<std::uint32_t>(h));
  ihdr += '\x08';  // bit depth
  ihdr += '\x02';  // colour type: RGB
  ihdr += '\x00';  // compression: deflate
  ihdr += '\x00';  // filter method 0
  ihdr += '\x00';  // no interlace
  put_chunk(png, "IHDR", ihdr);
  put_chunk(png, "IDAT", z);
  put_chunk(png, "IEND", std::string());
  return png;
}

}  // namespace

void write_png(const Figure& fig, const std::string& path)
{
  if (fig.width < 64 || fig.width > 16384 || fig.height < 64 || fig.height > 16384)
    throw std::invalid_argument("plot: figure size " + std::to_string(fig.width) + "x" +
                                std::to_string(fig.height) + " outside [64, 16384]");
  Rendered r = render(fig, LegendAt::corner);
  if (r.hidden > 0)  // the legend would hide data: move it out of the way
    r = render(fig, r.legend_fits_right ? LegendAt::right : LegendAt::headroom);
  io::write_text_atomic(path, encode_png(r.rgb, fig.width, fig.height));
}

}  // namespace cakeflow::plot
