#include "civnav/displacement/module_tracker.h"

#include <stdexcept>

namespace civnav::displacement {

bool InitialisesEkf(SolveStatus status) { return status == SolveStatus::kConverged; }

ModuleTracker::ModuleTracker(const ModuleGeometry& geometry, const Vector6& configured_start,
                             const SolverOptions& solver, const EkfOptions* ekf)
    : solver_(geometry, solver), configured_start_(configured_start), start_(configured_start) {
  if (ekf) ekf_.emplace(geometry, *ekf);
}

ModuleTracker::Step ModuleTracker::Process(const Observation& obs, int64_t utime,
                                           std::vector<Vector6>* trace) {
  Step step;
  step.solve = solver_.Solve(obs, start_, &step.estimate, trace);
  if (!step.estimate.allFinite() || !step.solve.covariance.allFinite()) {
    step.finite = false;  // the solver never does this; nothing non-finite is taken up
    return step;
  }
  step.usable = IsUsable(step.solve.status);
  // A failed solve reports its start as the estimate. The next frame starts again from the last
  // usable solve; after kMaxFailedSolves failures in a row, from the configured start.
  if (step.usable) {
    start_ = step.estimate;
    has_estimate_ = true;
    failed_solves_ = 0;
  } else if (step.solve.status != SolveStatus::kUnresolvedOutlier &&
             ++failed_solves_ >= kMaxFailedSolves) {
    start_ = configured_start_;
    has_estimate_ = false;
  }
  if (!ekf_) return step;
  const bool initialises = InitialisesEkf(step.solve.status);
  if (!ekf_->initialized()) {
    if (initialises) ekf_->Initialize(step.estimate, step.solve.covariance, utime);
  } else {
    step.ekf_update = ekf_->Update(obs, utime);
    failed_updates_ = step.ekf_update->accepted ? 0 : failed_updates_ + 1;
    if (failed_updates_ >= kMaxFailedUpdates && initialises) {
      ekf_->Initialize(step.estimate, step.solve.covariance, utime);
      failed_updates_ = 0;
      step.ekf_restarted = true;
    }
  }
  step.tracked = ekf_->initialized() && ekf_->state().allFinite() && ekf_->covariance().allFinite();
  return step;
}

bool ModuleTracker::PredictForAssignment(Screen screen,
                                         const std::vector<Eigen::Vector2d>& detected_uv_m,
                                         LaserPrediction* out, std::string* why) const {
  const ModuleGeometry& g = solver_.geometry();
  const size_t n = screen == Screen::kA ? g.lasers_b.size() : g.lasers_a.size();
  out->lasers.clear();
  out->uv_m.clear();
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector2d uv;
    if (!PredictSpot(g, start_, screen, static_cast<int>(i), &uv, nullptr)) continue;
    out->lasers.push_back(static_cast<int>(i));
    out->uv_m.push_back(uv);
  }
  if (has_estimate_ || out->uv_m.empty()) return true;
  if (detected_uv_m.size() != out->uv_m.size()) {
    if (why)
      *why = std::to_string(detected_uv_m.size()) + " spots for " +
             std::to_string(out->uv_m.size()) + " lasers before the first solve";
    return false;
  }
  // Centroid difference: every term finite, as both patterns are.
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < out->uv_m.size(); ++i) shift += detected_uv_m[i] - out->uv_m[i];
  shift /= static_cast<double>(out->uv_m.size());
  for (auto& p : out->uv_m) p += shift;
  return true;
}

EpochGrouper::EpochGrouper(int modules, int64_t window_us) : window_us_(window_us) {
  if (modules < 1) throw std::invalid_argument("EpochGrouper: modules must be >= 1");
  if (window_us < 0) throw std::invalid_argument("EpochGrouper: window must be >= 0");
  present_.assign(static_cast<size_t>(modules), false);
  epoch_.poses.assign(static_cast<size_t>(modules), Vector6::Zero());
  epoch_.covariances.assign(static_cast<size_t>(modules), Matrix6::Zero());
}

std::optional<EpochGrouper::Epoch> EpochGrouper::Add(int64_t utime, int module, const Vector6& pose,
                                                     const Matrix6& cov,
                                                     std::optional<int64_t>* abandoned_utime) {
  if (module < 0 || module >= static_cast<int>(present_.size()))
    throw std::out_of_range("EpochGrouper: module " + std::to_string(module) + " out of range");
  if (abandoned_utime) abandoned_utime->reset();
  if (open_utime_ && (utime - *open_utime_ > window_us_ || present_[module])) {
    if (abandoned_utime) *abandoned_utime = *open_utime_;
    ++abandoned_;
    present_.assign(present_.size(), false);
    open_utime_.reset();
  }
  if (!open_utime_) open_utime_ = utime;
  present_[module] = true;
  epoch_.poses[module] = pose;
  epoch_.covariances[module] = cov;
  for (bool p : present_)
    if (!p) return std::nullopt;
  Epoch done = epoch_;
  done.utime = *open_utime_;
  present_.assign(present_.size(), false);
  open_utime_.reset();
  return done;
}

}  // namespace civnav::displacement
