// The policy of a running estimator, per module and over the chain, apart from any transport:
// ModuleTracker solves each frame from the module's last good solve, retries from the configured
// start after failures, runs the module's EKF and restarts it when it has lost the structure;
// EpochGrouper gathers one usable solve of every module into an epoch for the chain.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "civnav/displacement/ekf.h"
#include "civnav/displacement/kinematics.h"
#include "civnav/displacement/solver.h"

namespace civnav::displacement {

/// Whether a solve may (re)initialise an EKF: a usable solve (IsUsable, solver.h) that determines
/// every direction.
bool InitialisesEkf(SolveStatus status);

/// The lasers aimed at one screen whose beams meet it, with their predicted spots (screen metres).
struct LaserPrediction {
  std::vector<int> lasers;  ///< laser index (into lasers_b for screen A, lasers_a for screen B)
  std::vector<Eigen::Vector2d> uv_m;
};

// One module of a running estimator. Each frame is solved from the module's last usable solve;
// a failed solve leaves the start alone, and after kMaxFailedSolves failures in a row the start
// goes back to the configured one. An unresolved outlier (the solve converged, but the frame is
// inconsistent and its bad spot cannot be located) is not used and is not a failure of the start.
// With an EKF: it starts at the first solve that InitialisesEkf, is updated with every later frame,
// and is started again from the solve when kMaxFailedUpdates updates in a row took no spot while
// the solve InitialisesEkf (the structure jumped farther than the EKF's gate). Nothing non-finite
// is ever taken up: such a solve changes no state.
class ModuleTracker {
 public:
  static constexpr int kMaxFailedSolves = 3;
  static constexpr int kMaxFailedUpdates = 5;

  /// `ekf` null: no EKF. Throws std::invalid_argument as Solver and DisplacementEkf do.
  ModuleTracker(const ModuleGeometry& geometry, const Vector6& configured_start,
                const SolverOptions& solver, const EkfOptions* ekf);

  struct Step {
    bool finite = true;  ///< false: the solve was not finite; nothing else happened
    Vector6 estimate = Vector6::Zero();
    SolveSummary solve;
    bool usable = false;                                       ///< IsUsable(solve.status)
    std::optional<DisplacementEkf::UpdateSummary> ekf_update;  ///< when the EKF was updated
    bool ekf_restarted = false;  ///< re-initialised from the solve after kMaxFailedUpdates
    bool tracked = false;        ///< the EKF has a finite state at this frame's utime
  };
  /// Solves one frame and applies the policy. `trace` (may be null) receives the solver's
  /// iterates.
  Step Process(const Observation& obs, int64_t utime, std::vector<Vector6>* trace = nullptr);

  /// Predicted spots for assigning detections on `screen` to lasers, at the module's latest
  /// usable solve (or its configured start). Lasers whose beam misses the screen there are left
  /// out. Before the first usable solve the pose may be far off, so the predicted pattern is
  /// moved onto the detections' centroid: that needs one detection per predicted laser, and
  /// without it the function returns false with the reason in *why.
  bool PredictForAssignment(Screen screen, const std::vector<Eigen::Vector2d>& detected_uv_m,
                            LaserPrediction* out, std::string* why) const;

  const Vector6& start() const { return start_; }
  bool has_estimate() const { return has_estimate_; }
  int failed_solves() const { return failed_solves_; }
  int failed_updates() const { return failed_updates_; }
  const Solver& solver() const { return solver_; }
  /// Null without an EKF.
  const DisplacementEkf* ekf() const { return ekf_ ? &*ekf_ : nullptr; }

 private:
  Solver solver_;
  std::optional<DisplacementEkf> ekf_;
  Vector6 configured_start_;
  Vector6 start_;
  bool has_estimate_ = false;  // start_ is the last usable solve, not the configured start
  int failed_solves_ = 0;      // in a row
  int failed_updates_ = 0;     // EKF updates in a row that took no spot
};

// Groups the usable solves of every module into epochs, the chain's unit: an epoch opens at the
// utime of its first solve and is complete when every module has one. A solve more than
// `window_us` after the open epoch's utime, or a second solve of a module already in it, abandons
// the open epoch (it cannot be chained) and opens a new one with that solve.
class EpochGrouper {
 public:
  /// Throws std::invalid_argument when modules < 1 or window_us < 0.
  EpochGrouper(int modules, int64_t window_us);

  struct Epoch {
    int64_t utime = 0;
    std::vector<Vector6> poses;  ///< one per module
    std::vector<Matrix6> covariances;
  };
  /// Adds one module's usable solve; returns the epoch it completes, if any. *abandoned_utime
  /// (may be null) receives the utime of an epoch this solve abandoned.
  std::optional<Epoch> Add(int64_t utime, int module, const Vector6& pose, const Matrix6& cov,
                           std::optional<int64_t>* abandoned_utime = nullptr);
  /// Epochs abandoned so far.
  int abandoned() const { return abandoned_; }

 private:
  int64_t window_us_;
  std::optional<int64_t> open_utime_;
  std::vector<bool> present_;
  Epoch epoch_;
  int abandoned_ = 0;
};

}  // namespace civnav::displacement
