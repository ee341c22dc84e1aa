#include "civnav/eval/path_plot.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "civnav/plot/plot.h"

namespace civnav::eval {

namespace {

std::string Metres(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g m", v);
  return b;
}

}  // namespace

void SavePathErrorPng(const std::vector<PathErrorCurve>& curves, const std::string& title,
                      const std::string& png) {
  int64_t t0 = std::numeric_limits<int64_t>::max();
  for (const PathErrorCurve& c : curves) {
    for (const Matched& m : c.score.matched) t0 = std::min(t0, m.truth.utime);
  }
  plot::Axes ax;
  ax.title = title;
  ax.xlabel = "time since the first truth pose (s)";
  ax.ylabel = "position error (m)";
  int color = 0;
  for (const PathErrorCurve& c : curves) {
    plot::Series raw, fit;
    raw.label = c.label + ": truth frame, RMS " + Metres(c.score.truth_frame.rms);
    fit.label = c.label + ": after SE(2), ATE " + Metres(c.score.fitted.rms);
    raw.color = color;
    fit.color = color + 1;
    color += 2;
    fit.style = plot::Style::kLine;
    fit.line_width = 1.0;
    for (const Matched& m : c.score.matched) {
      const double t = 1e-6 * static_cast<double>(m.truth.utime - t0);
      raw.x.push_back(t);
      raw.y.push_back(m.error_m);
      fit.x.push_back(t);
      fit.y.push_back(m.error_fit_m);
    }
    ax.series.push_back(std::move(raw));
    ax.series.push_back(std::move(fit));
  }
  plot::SavePng(ax, png);
}

PathScore SavePathErrorPng(const std::vector<PlanarEstimate>& estimate,
                           const std::vector<PlanarEstimate>& truth, int64_t tolerance_us,
                           const std::string& png, const std::string& title) {
  PathErrorCurve c;
  c.label = "path";
  c.score = ScorePath(estimate, truth, tolerance_us);
  SavePathErrorPng({c}, title, png);
  return c.score;
}

}  // namespace civnav::eval
