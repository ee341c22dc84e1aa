// Tracking a module's pose over time (the paper's EKF): identity process model with random-walk
// process noise, the spot/range kinematics of kinematics.h as the measurement model, relinearised
// at the prediction. No z prior is needed once initialised: z keeps its initial variance plus
// its process noise (0 for the unobserved z of parallel beams).
#pragma once

#include <cstdint>
#include <string>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

struct EkfOptions {
  // Variance added per second to each parameter (x y z theta phi psi): m^2/s, rad^2/s.
  Vector6 process_noise_density = Vector6::Zero();
  // 1-sigma of the state when Update() is called before Initialize(): the filter then starts at
  // the nominal pose (0, 0, nominal_distance_m, 0, 0, 0) with covariance diag(initial_sigma^2).
  Vector6 initial_sigma = (Vector6() << 1.0, 1.0, 0.05, 0.05, 0.05, 0.05).finished();
  double default_sigma_m = 0.001;  // spot sigma when Spot::sigma_m <= 0 (and range sigma)
  double gate_chi2 = 13.8155;      // per-spot innovation gate (2 dof, 99.9%); <= 0 disables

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

  struct UpdateSummary {
    bool accepted = false;  // false: no usable measurement, invalid input or time going backwards
    double nis = 0.0;       // normalised innovation squared of the rows used
    int dof = 0;            // rows used (2 per spot, 1 for a range)
    int spots_used = 0;
    int spots_rejected = 0;  // by the per-spot innovation gate
  };

  // Predicts to utime (dt from the difference of utimes, microseconds; P += diag(q) dt) and
  // updates with the observation. An observation with NaN/Inf, unknown lasers or utime earlier
  // than the last is not used (accepted = false, the state is unchanged).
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
};

}  // namespace civnav::displacement
