// The path error against time as a PNG (libs/plot): for civnav-eval's report and for any program
// that has its estimated path and the ground truth (beacon-slam's own error plot).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "civnav/eval/planar.h"

namespace civnav::eval {

struct PathErrorCurve {
  std::string label;  ///< e.g. "path.tum"
  PathScore score;    ///< from ScorePath
};

/// One panel: for each curve |estimate - truth| against time (seconds since the first truth
/// sample of all curves), in the truth frame (line) and after the curve's rigid fit (points-line),
/// with the ATE after the fit in the legend. Throws std::runtime_error when the file cannot be
/// written.
void SavePathErrorPng(const std::vector<PathErrorCurve>& curves, const std::string& title,
                      const std::string& png);

/// Scores `estimate` against `truth` (ScorePath, matching by utime within tolerance_us), draws it
/// as above and returns the score.
PathScore SavePathErrorPng(const std::vector<PlanarEstimate>& estimate,
                           const std::vector<PlanarEstimate>& truth, int64_t tolerance_us,
                           const std::string& png, const std::string& title = "path error");

}  // namespace civnav::eval
