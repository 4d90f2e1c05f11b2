// Minimal PNG plotting for diagnostic figures (calibration residuals, parity plots).
// Self-contained: a software rasteriser, an embedded 5x7 bitmap font, and a PNG encoder on zlib.
#pragma once

#include <string>
#include <vector>

namespace cakeflow::plot {

// One data set. Points i < min(x.size(), y.size()) are drawn; a point whose x or y is NaN/inf (or
// x <= 0 on a log x axis) is skipped. yerr is optional: empty, or yerr[i] is the half-length of
// point i's error bar (a missing, NaN or inf entry draws no bar).
struct Series {
  std::vector<double> x, y, yerr;
  std::string label;      // legend text; series with an empty label are left out of the legend
  unsigned rgb = 0x1f77b4;
  bool line = false;      // connect the points in x order instead of drawing markers
};

struct Figure {
  std::string title, xlabel, ylabel;
  bool logx = false;       // log10 x axis with decade ticks
  bool zero_line = false;  // horizontal line at y = 0 (and y = 0 included in the y range)
  bool diagonal = false;   // y = x line (parity plots); x and y then share one range
  std::vector<Series> series;
  int width = 800, height = 600;  // pixels, each in [64, 16384]
};

// Renders the figure and writes it atomically (temp file in the same folder + rename) as an 8-bit
// RGB PNG. Throws std::runtime_error on I/O failure (no partial file is left behind) and
// std::invalid_argument for a width or height outside [64, 16384].
void write_png(const Figure& fig, const std::string& path);

}  // namespace cakeflow::plot
