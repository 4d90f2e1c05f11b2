// host/progress.cpp -- a one-line progress bar (a line per 10 % when stderr is not a terminal).
#include "progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace cakeflow {

Progress::Progress(std::string label, double total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()), last_(start_)
{
}

void Progress::update(double done, const std::string& extra)
{
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double frac = total_ > 0 ? std::clamp(done / total_, 0.0, 1.0) : 1.0;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double eta = frac > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    if (std::chrono::duration<double>(now - last_).count() < 0.5) return;
    const int width = 30, fill = static_cast<int>(frac * width);
    std::fprintf(stderr, "\r%s [%s%s] %5.1f%%  %.0f s elapsed, ETA %.0f s  %s\033[K",
                 label_.c_str(), std::string(fill, '#').c_str(),
                 std::string(width - fill, ' ').c_str(), 100.0 * frac, elapsed, eta, extra.c_str());
  } else {
    const int decile = static_cast<int>(frac * 10.0);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s %3d%%  %.0f s elapsed, ETA %.0f s  %s\n", label_.c_str(), decile * 10,
                 elapsed, eta, extra.c_str());
  }
  std::fflush(stderr);
  last_ = now;
}

void Progress::finish(const std::string& extra)
{
  if (!enabled_) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "%s%s done in %.1f s  %s\n", tty_ ? "\r\033[K" : "", label_.c_str(), elapsed,
               extra.c_str());
}

}  // namespace cakeflow
