// corner-extractor's node: range_profile_t in; corner_list_t (corners and their segments) out,
// and the result files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "civnav/core/csv.h"
#include "civnav/features/config_io.h"
#include "civnav/features/extractor.h"
#include "civnav/runtime/program.h"

namespace civnav::apps {

// Extracts the features of every profile (libs/features); a profile that cannot be processed
// (unsorted columns, a non-finite point, none valid, too few valid points) is rejected with its
// reason and nothing is published for it. `scan` in the result files is the 0-based index of the
// profile among every message that arrived on the profile channel, rejected ones included.
class CornerNode : public runtime::Node {
 public:
  CornerNode(const Config& config, const runtime::Options& options);
  void Start(runtime::Context& ctx) override;
  void Finish(runtime::Context& ctx) override;

 private:
  // A profile kept for a PNG.
  struct Plotted {
    int64_t scan = 0;
    std::vector<features::ProfilePoint> points;
    features::Features features;
  };

  void OnProfile(runtime::Context& ctx, const range_profile_t& msg);
  void WriteRows(int64_t scan, int64_t utime, const corner_list_t& list,
                 const features::Features& f);
  void WritePlots() const;

  features::CornerSettings s_;
  features::Extractor extractor_;
  runtime::Options options_;
  int profile_plots_ = 4;
  int64_t plot_spacing_ = 100;  // scans between two plotted profiles, at least
  int64_t next_plot_scan_ = 0;
  std::vector<Plotted> plotted_;
  std::unique_ptr<CsvWriter> corners_csv_, segments_csv_;
  std::vector<features::ProfilePoint> points_;  // reused between messages
};

}  // namespace civnav::apps
