// Tracking a module's pose over time (the paper's EKF): identity process model with random-walk
// process noise, the spot/range kinematics of kinematics.h as the measurement model, relinearised
// at the prediction. No z prior is needed once initialised: z keeps its initial variance plus
// its process noise (0 for the unobserved z of parallel beams).
//
// Consistency and outliers (gate_probability = p > 0), as in the solver (solver.h) but on the
// innovations: the update's normalised innovation squared NIS = y^T S^-1 y, S = H P H^T + R, is
// tested against the chi-square quantile of p with m = rows degrees of freedom. A frame that fails
// has an outlier; spot i's standardised statistic is w_i = a_i^T [(S^-1)_ii]^-1 a_i, a = S^-1 y
// (the exact drop of NIS when the spot is left out). The spot is located only when exactly one
// spot's removal leaves rows that pass the test with m - 2 > 0 degrees of freedom and no other
// spot's w is within kTieTolerance of its own; the update then uses the other rows
// (kUpdatedWithoutOutlier). Otherwise the update is not made (kUnresolvedOutlier): the state keeps
// its prediction. The prediction gives every spot redundancy, so a tracking filter can often
// locate an outlier that a single-frame solve cannot.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

struct EkfOptions {
  // Variance added per second to each parameter (x y z theta phi psi): m^2/s, rad^2/s.
  Vector6 process_noise_density = Vector6::Zero();
  // 1-sigma of the state when Update() is called before Initialize(): the filter then starts at
  // the nominal pose (0, 0, nominal_distance_m, 0, 0, 0) with covariance diag(initial_sigma^2).
  Vector6 initial_sigma = (Vector6() << 1.0, 1.0, 0.05, 0.05, 0.05, 0.05).finished();
  double default_sigma_m = 0.001;  // spot sigma when Spot::sigma_m <= 0 (and range sigma)
  // Probability of the innovation test (rule above); 0 disables it, otherwise in (0, 1).
  double gate_probability = 0.999;

  // False with a message naming the option, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

// An extended Kalman filter on P = [x y z theta phi psi] of one module.
class DisplacementEkf {
 public:
  // Throws std::invalid_argument when the geometry or the options are invalid.
  DisplacementEkf(ModuleGeometry geometry, EkfOptions options);

  // Sets the state and covariance (x y z theta phi psi) at time utime (microseconds). Throws
  // std::invalid_argument on a non-finite state or a covariance that is not symmetric positive
  // semi-definite.
  void Initialize(const Vector6& x0, const Matrix6& P0, int64_t utime);
  bool initialized() const { return initialized_; }

  enum class UpdateStatus {
    kUpdated,                // every row used
    kUpdatedWithoutOutlier,  // a located outlier left out (rejected_spot_indices)
    kUnresolvedOutlier,      // inconsistent, outlier not locatable: predicted only, no update
    kNoMeasurement,          // no spot met its screen and no range: predicted only
    kInvalidInput,           // CheckObservation failed: nothing changed
    kBackwards,              // utime earlier than the filter's: nothing changed
    kNumericalFailure,       // S not positive definite or a non-finite result: predicted only
  };

  struct UpdateSummary {
    UpdateStatus status = UpdateStatus::kInvalidInput;
    const char* message = "";  // why (a static string)
    bool accepted = false;     // the state was updated (kUpdated, kUpdatedWithoutOutlier)
    double nis = 0.0;          // normalised innovation squared of the rows used
    int dof = 0;               // rows used (2 per spot, 1 for a range)
    int spots_used = 0;
    int spots_rejected = 0;                  // left out as an outlier
    std::vector<int> rejected_spot_indices;  // into Observation::spots
    int spots_missed = 0;         // whose beam does not meet its screen at the prediction
    bool tested = false;          // the innovation test ran (gate enabled, rows > 0)
    double test_statistic = 0.0;  // NIS of every row, before any outlier was left out
    double test_threshold = 0.0;  // ChiSquareQuantile(gate_probability, rows)
  };

  // Predicts to utime (dt from the difference of utimes, microseconds; P += diag(q) dt) and
  // updates with the observation (rule above). An observation that fails CheckObservation
  // (solver.h) or whose utime is earlier than the last is not used and changes nothing.
  UpdateSummary Update(const Observation& obs, int64_t utime);

  const Vector6& state() const { return x_; }
  const Matrix6& covariance() const { return P_; }
  int64_t utime() const { return utime_; }

 private:
  ModuleGeometry geometry_;
  EkfOptions options_;
  bool initialized_ = false;
  Vector6 x_ = Vector6::Zero();
  Matrix6 P_ = Matrix6::Zero();
  int64_t utime_ = 0;
  double quantile_[4 * kMaxLasersPerStation + 2] = {};  // ChiSquareQuantile(p, dof), dof >= 1
};

const char* ToString(DisplacementEkf::UpdateStatus status);

}  // namespace civnav::displacement
