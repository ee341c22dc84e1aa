// displacement-estimator's node: laser_spots_t (or the screen cameras' image_t) in; per-frame
// solves, EKF tracks and the chain out, and the result files.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "civnav/core/csv.h"
#include "civnav/displacement/config_io.h"
#include "civnav/displacement/frame_assembler.h"
#include "civnav/displacement/module_tracker.h"
#include "civnav/runtime/program.h"
#include "civnav/screen/config_io.h"

namespace civnav::apps {

// Turns each module's spots into frames (pairing the screens), solves every frame, tracks each
// module with an EKF, and composes the chain once per epoch in which every module was solved.
// Everything it publishes or writes has passed a finiteness check.
class EstimatorNode : public runtime::Node {
 public:
  EstimatorNode(const Config& config, const runtime::Options& options);
  void Start(runtime::Context& ctx) override;
  void Finish(runtime::Context& ctx) override;

 private:
  // Three quantities over time for a PNG, bounded for long live runs: past kMaxPoints samples
  // every other one is dropped and the sampling stride doubles.
  struct PlotSeries {
    static constexpr size_t kMaxPoints = 20000;
    std::vector<double> t_s;
    std::vector<double> values[3];
    uint64_t seen = 0;
    uint64_t stride = 1;
    void Add(double t, double a, double b, double c);
  };

  void OnSpots(runtime::Context& ctx, const laser_spots_t& msg);
  void OnImage(runtime::Context& ctx, const image_t& msg);
  void AddPart(runtime::Context& ctx, int module, int64_t utime,
               const displacement::Observation& part);
  void Process(runtime::Context& ctx, const displacement::Frame& frame);
  void CloseEpoch(runtime::Context& ctx, const displacement::EpochGrouper::Epoch& epoch);
  void WritePlots() const;

  displacement::EstimatorSettings s_;
  int64_t window_us_;
  std::optional<screen::CameraSettings> cameras_[2];  // behind screen A, behind screen B
  runtime::Options options_;
  displacement::FrameAssembler assembler_;
  std::vector<displacement::ModuleTracker> modules_;  // one per module (its own geometry)
  std::vector<bool> traced_;  // the module's first solve's iterates went to convergence.csv
  std::vector<displacement::Frame> ready_;

  // The chain is composed per epoch: one usable solve of every module within the pairing window.
  displacement::EpochGrouper epochs_;
  std::optional<std::vector<displacement::StationPose>> reference_;
  int64_t reference_epoch_utime_ = -1;

  std::unique_ptr<CsvWriter> poses_csv_, tracks_csv_, chain_csv_, displacement_csv_,
      convergence_csv_;
  std::vector<displacement::Vector6> trace_;
  std::vector<displacement::Vector6> first_trace_;  // module 0's, for convergence.png
  int64_t first_utime_ = -1;
  uint64_t frames_ = 0;       // frames solved
  double solve_cpu_s_ = 0.0;  // thread CPU time in ModuleTracker::Process (summary field)
  std::vector<PlotSeries> solve_plot_, track_plot_;  // per module: x, y, psi
  PlotSeries station_plot_;                          // last station: dx dy dz (mm)
};

}  // namespace civnav::apps
