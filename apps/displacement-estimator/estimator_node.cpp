#include "estimator_node.h"

#include <time.h>

#include <cmath>
#include <filesystem>

#include "civnav/convert/displacement.h"
#include "civnav/convert/screen.h"
#include "civnav/core/log.h"
#include "civnav/core/time.h"
#include "civnav/plot/plot.h"

namespace civnav::apps {
namespace {

using displacement::Matrix6;
using displacement::Vector6;

const char* const kPoseNames[6] = {"x_m", "y_m", "z_m", "theta_rad", "phi_rad", "psi_rad"};

std::vector<std::string> PoseHeader() {
  std::vector<std::string> h = {"utime", "module"};
  for (const char* n : kPoseNames) h.emplace_back(n);
  h.emplace_back("iterations");
  h.emplace_back("status");
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) h.push_back("c" + std::to_string(i) + std::to_string(j));
  return h;
}

void PoseRow(CsvWriter* w, int64_t utime, int module, const Vector6& p, int iterations,
             const std::string& status, const Matrix6& c) {
  auto r = w->Begin();
  r.Int(utime).Int(module);
  for (int i = 0; i < 6; ++i) r.Real(p[i]);
  r.Int(iterations).Str(status);
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) r.Real(c(i, j));
  r.End();
}

plot::Series MakeSeries(const std::string& label, const std::vector<double>& x,
                        const std::vector<double>& y, plot::Style style) {
  plot::Series s;
  s.label = label;
  s.x = x;
  s.y = y;
  s.style = style;
  return s;
}

constexpr int kPlottedModules = 3;
// The largest image a screen camera may send (pixels); larger ones are rejected unread.
constexpr int64_t kMaxImagePixels = 4096 * 4096;

// What each module's frames are made of: its own lasers and distance meter.
std::vector<displacement::FrameComponents> FrameComponentsOf(
    const displacement::EstimatorSettings& s) {
  std::vector<displacement::FrameComponents> c;
  for (const auto& g : s.module_geometry)
    c.push_back({!g.lasers_b.empty(), !g.lasers_a.empty(), g.distance_meter.has_value()});
  return c;
}

std::string SpotName(const displacement::Spot& spot) {
  return "spot of laser " + std::to_string(spot.laser) + " on screen " +
         (spot.screen == displacement::Screen::kA ? "A" : "B");
}

// CPU time of the calling thread (seconds): what solving costs, whatever else the machine does.
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

EstimatorNode::EstimatorNode(const Config& config, const runtime::Options& options)
    : s_(displacement::LoadEstimatorSettings(config)),
      window_us_(static_cast<int64_t>(std::llround(s_.pairing_window_s * 1e6))),
      cameras_{screen::LoadCameraSettings(config, "camera_a"),
               screen::LoadCameraSettings(config, "camera_b")},
      options_(options),
      assembler_(FrameComponentsOf(s_), window_us_,
                 static_cast<int64_t>(std::llround(s_.pairing_max_latency_s * 1e6))),
      traced_(static_cast<size_t>(s_.modules), false),
      epochs_(s_.modules, window_us_),
      solve_plot_(static_cast<size_t>(std::min(s_.modules, kPlottedModules))),
      track_plot_(static_cast<size_t>(std::min(s_.modules, kPlottedModules))) {
  modules_.reserve(static_cast<size_t>(s_.modules));
  for (int k = 0; k < s_.modules; ++k)
    modules_.emplace_back(s_.module_geometry[k], s_.module_start[k], s_.solver,
                          s_.ekf_enabled ? &s_.ekf : nullptr);
  // Screen cameras: one per screen, told apart by their image source, each for a lit screen.
  if (cameras_[0] && cameras_[1] && cameras_[0]->source == cameras_[1]->source)
    config.Fail("camera_b", "source",
                "is the same as [camera_a] source '" + cameras_[0]->source +
                    "': images could not be told apart");
  if (cameras_[0] && s_.geometry.lasers_b.empty())
    config.Fail("camera_a", "", "no laser of station B hits screen A ([laser_b0] is missing)");
  if (cameras_[1] && s_.geometry.lasers_a.empty())
    config.Fail("camera_b", "", "no laser of station A hits screen B ([laser_a0] is missing)");
}

void EstimatorNode::PlotSeries::Add(double t, double a, double b, double c) {
  if (seen++ % stride != 0) return;
  if (t_s.size() >= kMaxPoints) {
    auto halve = [](std::vector<double>* v) {
      size_t j = 0;
      for (size_t i = 0; i < v->size(); i += 2) (*v)[j++] = (*v)[i];
      v->resize(j);
    };
    halve(&t_s);
    for (auto& v : values) halve(&v);
    stride *= 2;
  }
  t_s.push_back(t);
  values[0].push_back(a);
  values[1].push_back(b);
  values[2].push_back(c);
}

void EstimatorNode::Start(runtime::Context& ctx) {
  if (!options_.results_dir.empty()) {
    // Created here, once the whole configuration has been checked (the runtime made the folder).
    const std::filesystem::path dir(options_.results_dir);
    poses_csv_ = std::make_unique<CsvWriter>((dir / "poses.csv").string(), PoseHeader());
    if (s_.ekf_enabled)
      tracks_csv_ = std::make_unique<CsvWriter>((dir / "tracks.csv").string(), PoseHeader());
    std::vector<std::string> chain_header = {"utime", "station"};
    for (const char* n : kPoseNames) chain_header.emplace_back(n);
    for (const char* n : kPoseNames) chain_header.push_back(std::string("s") + n);
    chain_csv_ = std::make_unique<CsvWriter>((dir / "chain.csv").string(), chain_header);
    std::vector<std::string> conv_header = {"utime", "module", "iteration"};
    for (const char* n : kPoseNames) conv_header.emplace_back(n);
    convergence_csv_ = std::make_unique<CsvWriter>((dir / "convergence.csv").string(), conv_header);
    displacement_csv_ = std::make_unique<CsvWriter>(
        (dir / "displacement.csv").string(),
        std::vector<std::string>{"utc", "utime", "station", "dx_mm", "dy_mm", "dz_mm",
                                 "dtheta_mrad", "dphi_mrad", "dpsi_mrad", "sx_mm", "sy_mm", "sz_mm",
                                 "stheta_mrad", "sphi_mrad", "spsi_mrad"});
  }
  ctx.Subscribe<laser_spots_t>(ctx.Channel("spots"),
                               [this, &ctx](const laser_spots_t& m) { OnSpots(ctx, m); });
  if (cameras_[0] || cameras_[1])
    ctx.Subscribe<image_t>(ctx.Channel("images"),
                           [this, &ctx](const image_t& m) { OnImage(ctx, m); });
}

void EstimatorNode::OnImage(runtime::Context& ctx, const image_t& msg) {
  int cam = -1;
  for (int i = 0; i < 2; ++i)
    if (cameras_[i] && cameras_[i]->source == msg.source) cam = i;
  if (cam < 0) {
    ctx.Reject("value", "image from camera '" + msg.source +
                            "', which is neither [camera_a] source nor [camera_b] source");
    return;
  }
  if (msg.module < 0 || msg.module >= s_.modules) {
    ctx.Reject("value", "image for module " + std::to_string(msg.module) +
                            ", but [geometry] modules = " + std::to_string(s_.modules));
    return;
  }
  if (static_cast<int64_t>(msg.width) * msg.height > kMaxImagePixels) {
    ctx.Reject("size", "image of " + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
                           " pixels from '" + msg.source +
                           "' is larger than a screen camera's limit of 4096x4096");
    return;
  }
  const auto view = convert::ToImageView(msg);
  if (!view) {
    ctx.Reject("value",
               "image pixel format " + std::to_string(msg.pixel_format) + " not supported");
    return;
  }
  const screen::CameraSettings& camera = *cameras_[cam];
  const auto detections = screen::DetectSpots(*view, camera.homography, camera.detector);
  // The assignment rule: each laser aimed at this screen whose beam meets it has a predicted spot
  // at the module's latest good estimate, in the module's own geometry; detections and lasers are
  // matched one-to-one by increasing distance within the camera's gate_m (screen.h). Before the
  // module's first good solve the predicted pattern is first moved onto the detections' centroid
  // (module_tracker.h: one detection per predicted laser, or the image waits for a later one).
  const displacement::Screen screen =
      cam == 0 ? displacement::Screen::kA : displacement::Screen::kB;
  std::vector<Eigen::Vector2d> detected_uv(detections.size());
  for (size_t i = 0; i < detections.size(); ++i) detected_uv[i] = detections[i].uv_m;
  displacement::LaserPrediction predicted;
  std::string why;
  if (!modules_[msg.module].PredictForAssignment(screen, detected_uv, &predicted, &why)) {
    ctx.Reject("unassigned_spot",
               "module " + std::to_string(msg.module) + " camera '" + msg.source + "': " + why);
    return;
  }
  const auto assignment = screen::AssignSpots(predicted.uv_m, detections, camera.gate_m);
  for (int d : assignment.unmatched_detections)
    ctx.Count("unassigned_spot", "module " + std::to_string(msg.module) + " camera '" + msg.source +
                                     "': spot at pixel (" + std::to_string(detections[d].px.x()) +
                                     ", " + std::to_string(detections[d].px.y()) +
                                     ") is not within gate_m of any laser's predicted spot");
  displacement::Observation part;
  for (const auto& [laser, d] : assignment.pairs)
    part.spots.push_back(
        {screen, predicted.lasers[laser], detections[d].uv_m, detections[d].sigma_m});
  AddPart(ctx, msg.module, msg.utime, part);
}

void EstimatorNode::OnSpots(runtime::Context& ctx, const laser_spots_t& msg) {
  if (msg.module >= s_.modules) {
    ctx.Reject("value", "spots for module " + std::to_string(msg.module) +
                            ", but [geometry] modules = " + std::to_string(s_.modules));
    return;
  }
  displacement::Observation part;
  std::string error;
  if (!convert::ToObservation(msg, s_.module_geometry[msg.module], s_.solver.default_sigma_m, &part,
                              &error)) {
    ctx.Reject("value", "module " + std::to_string(msg.module) + ": " + error);
    return;
  }
  AddPart(ctx, msg.module, msg.utime, part);
}

void EstimatorNode::AddPart(runtime::Context& ctx, int module, int64_t utime,
                            const displacement::Observation& part) {
  ready_.clear();
  const displacement::PartStatus st = assembler_.Add(module, utime, part, &ready_);
  if (st == displacement::PartStatus::kLate)
    ctx.Reject("late_part", "module " + std::to_string(module) + " utime " + std::to_string(utime) +
                                ": its frame was already released ([pairing] max_latency_s)");
  else if (st == displacement::PartStatus::kConflict)
    ctx.Reject("conflicting_part", "module " + std::to_string(module) + " utime " +
                                       std::to_string(utime) +
                                       ": a pending part has the same utime and screen or range");
  for (const auto& f : ready_) Process(ctx, f);
}

void EstimatorNode::Process(runtime::Context& ctx, const displacement::Frame& frame) {
  displacement::ModuleTracker& m = modules_[frame.module];
  if (first_utime_ < 0) first_utime_ = frame.utime;
  const double t_s = static_cast<double>(frame.utime - first_utime_) * 1e-6;
  // The frame's name in a message, built only when there is something to say.
  const auto where = [&frame] {
    return "module " + std::to_string(frame.module) + " utime " + std::to_string(frame.utime);
  };

  // The first solve of each module starts from the configured start: its iterates are the
  // paper's Figure 6 (convergence.csv, convergence.png).
  const bool trace = convergence_csv_ && !traced_[frame.module];
  const double cpu0 = ThreadCpuSeconds();
  const auto step = m.Process(frame.observation, frame.utime, trace ? &trace_ : nullptr);
  solve_cpu_s_ += ThreadCpuSeconds() - cpu0;
  ++frames_;
  if (!step.finite) {  // the solver never does this; nothing NaN leaves
    ctx.Count("nan_result", where() + ": non-finite solve");
    return;
  }
  const displacement::SolveSummary& sum = step.solve;
  if (trace) {
    traced_[frame.module] = true;
    for (size_t k = 0; k < trace_.size(); ++k) {
      auto r = convergence_csv_->Begin();
      r.Int(frame.utime).Int(frame.module).Int(static_cast<int64_t>(k));
      for (int i = 0; i < 6; ++i) r.Real(trace_[k][i]);
      r.End();
    }
    if (frame.module == 0) first_trace_ = trace_;
  }
  // A usable solve may have located one spot as the frame's outlier and solved without it; an
  // unresolved outlier is published with its status (so a user sees it) but used by nothing.
  for (int idx : sum.rejected_spot_indices)
    ctx.Count("gated_spot", where() + ": " + SpotName(frame.observation.spots[idx]) +
                                " located as the frame's outlier and left out of the solve");
  if (sum.status == displacement::SolveStatus::kUnresolvedOutlier)
    ctx.Count("unresolved_outlier",
              where() +
                  ": the frame fails the consistency test and its outlier cannot be located; "
                  "not used by the chain");
  ctx.Publish(
      ctx.Channel("displacement"),
      convert::ToDisplacementMessage(frame.utime, "solve", frame.module, step.estimate, sum));
  if (poses_csv_)
    PoseRow(poses_csv_.get(), frame.utime, frame.module, step.estimate, sum.iterations,
            displacement::ToString(sum.status), sum.covariance);
  if (step.usable) {
    if (frame.module < kPlottedModules)
      solve_plot_[frame.module].Add(t_s, step.estimate[displacement::kX],
                                    step.estimate[displacement::kY],
                                    step.estimate[displacement::kPsi]);
    std::optional<int64_t> abandoned;
    const auto epoch =
        epochs_.Add(frame.utime, frame.module, step.estimate, sum.covariance, &abandoned);
    if (abandoned) LogDebug("chain: epoch " + std::to_string(*abandoned) + " incomplete, skipped");
    if (epoch) CloseEpoch(ctx, *epoch);
  } else {
    LogDebug("module " + std::to_string(frame.module) + ": " + sum.BriefReport());
  }

  if (step.ekf_update) {
    const auto& u = *step.ekf_update;
    for (int idx : u.rejected_spot_indices)
      ctx.Count("ekf_gated_spot", where() + ": EKF: " + SpotName(frame.observation.spots[idx]) +
                                      " located as the innovation's outlier and left out");
    if (u.status == displacement::DisplacementEkf::UpdateStatus::kUnresolvedOutlier)
      ctx.Count("ekf_unresolved_outlier", where() + ": EKF: " + u.message + "; prediction only");
  }
  if (step.ekf_restarted)
    LogWarn(where() + ": EKF re-initialised from the solve after " +
            std::to_string(displacement::ModuleTracker::kMaxFailedUpdates) +
            " updates without a spot");
  if (step.tracked) {
    const displacement::DisplacementEkf& ekf = *m.ekf();
    ctx.Publish(ctx.Channel("track"),
                convert::ToDisplacementMessage(frame.utime, "ekf", frame.module, ekf.state(),
                                               ekf.covariance()));
    if (tracks_csv_)
      PoseRow(tracks_csv_.get(), frame.utime, frame.module, ekf.state(), 1, "tracking",
              ekf.covariance());
    if (frame.module < kPlottedModules)
      track_plot_[frame.module].Add(t_s, ekf.state()[displacement::kX],
                                    ekf.state()[displacement::kY], ekf.state()[displacement::kPsi]);
  }
}

void EstimatorNode::CloseEpoch(runtime::Context& ctx,
                               const displacement::EpochGrouper::Epoch& epoch) {
  const int64_t utime = epoch.utime;
  const auto stations = displacement::ComposeChain(epoch.poses, epoch.covariances, s_.mounts);

  ctx.Publish(ctx.Channel("chain"), convert::ToChainMessage(utime, "solve", stations));
  if (!reference_ && utime >= s_.reference_utime) {
    reference_ = stations;
    reference_epoch_utime_ = utime;
  }
  for (size_t k = 0; k < stations.size(); ++k) {
    const auto& st = stations[k];
    if (chain_csv_) {
      auto r = chain_csv_->Begin();
      r.Int(utime).Int(static_cast<int64_t>(k));
      for (int i = 0; i < 6; ++i) r.Real(st.pose[i]);
      for (int i = 0; i < 6; ++i) r.Real(std::sqrt(std::max(0.0, st.covariance(i, i))));
      r.End();
    }
    if (!reference_) continue;
    // Displacement from the reference epoch (chain.h StationDisplacement): translation change in
    // station 0's frame, rotation ref_R^T R in the paper's angles, covariance propagated from both
    // (independent) epochs. The reference epoch's own row is exactly zero, with zero sigma.
    const bool is_reference = utime == reference_epoch_utime_;
    displacement::StationPose d;
    if (!is_reference) d = displacement::StationDisplacement((*reference_)[k], st);
    if (displacement_csv_) {
      auto r = displacement_csv_->Begin();
      r.Str(UtimeToIso8601(utime)).Int(utime).Int(static_cast<int64_t>(k));
      for (int i = 0; i < 6; ++i) r.Real(d.pose[i] * 1e3);
      for (int i = 0; i < 6; ++i) r.Real(std::sqrt(std::max(0.0, d.covariance(i, i))) * 1e3);
      r.End();
    }
    if (k + 1 == stations.size()) {
      station_plot_.Add(static_cast<double>(utime - first_utime_) * 1e-6, d.pose[0] * 1e3,
                        d.pose[1] * 1e3, d.pose[2] * 1e3);
    }
  }
}

void EstimatorNode::Finish(runtime::Context& ctx) {
  ready_.clear();
  assembler_.Flush(&ready_);
  for (const auto& f : ready_) Process(ctx, f);
  if (poses_csv_) poses_csv_->Flush();
  if (tracks_csv_) tracks_csv_->Flush();
  if (chain_csv_) chain_csv_->Flush();
  if (displacement_csv_) displacement_csv_->Flush();
  if (convergence_csv_) convergence_csv_->Flush();
  if (!options_.results_dir.empty()) WritePlots();
  // The summary line's own fields: frames solved and the CPU time of solving and tracking them.
  ctx.SetSummaryField("frames", std::to_string(frames_));
  ctx.SetSummaryField("solve_cpu_s", solve_cpu_s_);
}

void EstimatorNode::WritePlots() const {
  namespace fs = std::filesystem;
  const fs::path dir(options_.results_dir);
  const char* labels[3] = {"x (m)", "y (m)", "psi (rad)"};
  const int shown = static_cast<int>(solve_plot_.size());
  for (int m = 0; m < shown; ++m) {
    plot::Figure fig;
    fig.title = "module " + std::to_string(m) + ": per-frame solve and EKF";
    for (int q = 0; q < 3; ++q) {
      plot::Axes ax;
      ax.xlabel = "time (s)";
      ax.ylabel = labels[q];
      ax.series.push_back(
          MakeSeries("solve", solve_plot_[m].t_s, solve_plot_[m].values[q], plot::Style::kPoints));
      if (!track_plot_[m].t_s.empty())
        ax.series.push_back(
            MakeSeries("EKF", track_plot_[m].t_s, track_plot_[m].values[q], plot::Style::kLine));
      fig.panels.push_back(std::move(ax));
    }
    plot::SavePng(fig, (dir / ("module" + std::to_string(m) + ".png")).string());
  }
  if (!first_trace_.empty()) {
    plot::Figure fig;
    fig.title = "module 0, first frame: iterates from the configured start";
    fig.columns = 2;
    const char* names[6] = {"x (m)", "y (m)", "z (m)", "theta (rad)", "phi (rad)", "psi (rad)"};
    for (int q = 0; q < 6; ++q) {
      plot::Axes ax;
      ax.xlabel = "iteration";
      ax.ylabel = names[q];
      std::vector<double> k, v;
      for (size_t i = 0; i < first_trace_.size(); ++i) {
        k.push_back(static_cast<double>(i));
        v.push_back(first_trace_[i][q]);
      }
      ax.series.push_back(MakeSeries("estimate", k, v, plot::Style::kLinePoints));
      fig.panels.push_back(std::move(ax));
    }
    plot::SavePng(fig, (dir / "convergence.png").string());
  }
  if (!station_plot_.t_s.empty()) {
    plot::Figure fig;
    fig.title = "station " + std::to_string(s_.modules) +
                ": displacement from the reference epoch (station 0 frame)";
    const char* names[3] = {"dx (mm)", "dy (mm)", "dz (mm)"};
    for (int q = 0; q < 3; ++q) {
      plot::Axes ax;
      ax.xlabel = "time (s)";
      ax.ylabel = names[q];
      ax.series.push_back(
          MakeSeries("estimate", station_plot_.t_s, station_plot_.values[q], plot::Style::kLine));
      fig.panels.push_back(std::move(ax));
    }
    plot::SavePng(fig, (dir / "displacement_last_station.png").string());
  }
}

}  // namespace civnav::apps
