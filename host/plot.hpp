// PNG figures for diagnostics (calibration residuals, parity plots, validation curves), drawn by
// matplotlib: write_png writes the figure's data as JSON beside the PNG and runs plot_figure.py
// (host/, copied next to the executables) with python3 to draw it. See docs/calibrate.md.
#pragma once

#include <string>
#include <vector>

namespace cakeflow::plot {

// One data set. Points i < min(x.size(), y.size()) are drawn; a point whose x or y is NaN/inf (or
// x <= 0 on a log x axis) is skipped. yerr is optional: empty, or yerr[i] is the half-length of
// point i's error bar (a missing, NaN or inf entry draws no bar).
struct Series {
  std::vector<double> x, y, yerr;
  std::string label;  // legend text; series with an empty label are left out of the legend
  unsigned rgb = 0x1f77b4;
  bool line = false;  // connect the points in x order instead of drawing markers
};

struct Figure {
  std::string title, xlabel, ylabel;
  bool logx = false;       // log10 x axis with decade ticks
  bool zero_line = false;  // horizontal line at y = 0 (and y = 0 included in the y range)
  bool diagonal = false;   // y = x line (parity plots); x and y then share one range
  std::vector<Series> series;
  int width = 800, height = 600;  // pixels, each in [64, 16384]
};

// Writes the figure as an 8-bit RGB PNG of width x height pixels at `path`, and its data at
// data_path(path) (written first, atomically, and kept when drawing fails).
//
// The PNG is drawn by plot_figure.py: $CAKEFLOW_PLOT_SCRIPT if set (an error if it is not a file),
// else the one next to the running executable, else the source tree's. The interpreter is
// $CAKEFLOW_PYTHON if set, else /usr/bin/python3 (Debian's python3-matplotlib), else python3 on
// PATH (tried when the first is missing or lacks matplotlib). The PNG is written under a
// temporary name and renamed over `path` only when complete, so an existing figure is replaced
// whole or not at all, and no partial file is left behind.
//
// Throws std::invalid_argument for a width or height outside [64, 16384] (before writing anything)
// and std::runtime_error for anything else that keeps the figure from being written: the data file
// cannot be written, the script or python3 cannot be found, matplotlib is missing, the script
// fails, or the PNG cannot be renamed into place. The message names the figure (path and title)
// and the problem, e.g. "plot: out/parity.png ("fit: model vs measured"): matplotlib is not
// available ...".
void write_png(const Figure& fig, const std::string& path);

// The data file written beside the figure at `png_path`: its name with ".png" replaced by ".json"
// (or ".json" appended if it does not end in ".png"). A JSON object with the Figure's fields
// (series[].color as "#rrggbb"; x, y, yerr as given, each value to 17 significant digits, which
// reads back exactly; NaN and inf as null).
std::string data_path(const std::string& png_path);

}  // namespace cakeflow::plot
