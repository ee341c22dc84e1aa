// civnav-eval's stripe scoring: used when the truth log carries the simulator's true stripe
// (GT_STRIPE_CENTRES, civnav-sim's stripes stream; stripes.cpp).
#pragma once

#include <string>

namespace civnav::evalapp {

struct StripeEvalOptions {
  std::string truth_channel = "GT_STRIPE_CENTRES";
  std::string reflections_channel = "GT_STRIPE_REFLECTIONS";
  std::string profiles_channel = "CIVNAV_RANGE_PROFILES";
  std::string reference_path;  ///< a second run (e.g. the reference path) to compare; optional
};

/// Scores the run's range profiles against the true stripe, frame by frame (by utime), and writes
/// report.md, stripes_summary.csv, stripes_resolution.csv, stripes_error_resolution.png and
/// stripe_matches.csv into `out` (with a reference run, the two-path agreement too). Returns the
/// exit status; `summary_line` the one-line summary.
int RunStripes(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const StripeEvalOptions& o, std::string* summary_line);

}  // namespace civnav::evalapp
