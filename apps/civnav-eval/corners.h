// civnav-eval's corner scoring: used when the truth log carries ground-truth corners
// (corners.cpp).
#pragma once

#include <string>

namespace civnav::evalapp {

struct CornerEvalOptions {
  std::string truth_channel = "GT_CORNERS";
  std::string ambiguous_channel = "GT_CORNERS_AMBIGUOUS";  ///< read when present
  std::string corners_channel = "CIVNAV_CORNERS";
  double max_range_m = 10;  ///< the range cap (--max-range)
  double min_radius_m = 0.05, sigma_factor = 2;
};

/// Does the log hold at least one message on `channel`? Throws if it cannot be read.
bool LogHasChannel(const std::string& path, const std::string& channel);

/// Scores the run's corner lists against the truth's, profile by profile (by utime), and writes
/// report.md, corners_bands.csv, corners_f1_range.csv, corners_f1_range.png and
/// corner_matches.csv into `out`. Returns the exit status; `summary_line` the one-line summary.
int RunCorners(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const CornerEvalOptions& o, std::string* summary_line);

}  // namespace civnav::evalapp
