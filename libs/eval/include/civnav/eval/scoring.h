// Scoring estimates against ground truth: errors, RMSE against the reported sigma, and NEES with
// its chi-square band. Used by civnav-eval; knows nothing of LCM or files.
//
// Poses and covariances are ordered x y z theta phi psi (civnav/displacement/kinematics.h).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::eval {

using displacement::Matrix6;
using displacement::Vector6;

/// e^T C^-1 e over all six parameters.
double Nees(const Vector6& e, const Matrix6& c);

/// NEES of the five parameters other than z, conditioned on z's error: the Schur complement
/// C_55 - C_5z C_zz^-1 C_z5 and the error e_5 - C_5z C_zz^-1 e_z. With parallel beams z is known
/// only through its prior; this scores what the spots determine. (C_zz = 0: unconditioned.)
double NeesGivenZ(const Vector6& e, const Matrix6& c);

/// The two-sided band that holds the mean of n independent NEES values of `dof` dof with
/// probability `probability`: n * mean ~ chi-square(n * dof). Throws std::invalid_argument for
/// n = 0, dof < 1 or a probability outside (0, 1).
std::pair<double, double> NeesBand(int dof, size_t n, double probability = 0.95);

/// Accumulates the errors of one estimate (a module's solves, its EKF, a chain station).
class ErrorStats {
 public:
  explicit ErrorStats(std::string name) : name_(std::move(name)) {}

  /// One error e = estimate - truth at time t (seconds) with the reported covariance c.
  void Add(double t_s, const Vector6& e, const Matrix6& c);

  const std::string& name() const { return name_; }
  size_t n() const { return n_; }
  /// NaN when empty.
  double Rmse(int i) const;
  double MeanError(int i) const;
  double RmsSigma(int i) const;   ///< sqrt of the mean reported variance
  double MeanNees() const;        ///< 6 dof
  double MeanNeesGivenZ() const;  ///< 5 dof

  /// The samples, for plots: time, error and reported sigma per parameter.
  const std::vector<double>& t_s() const { return t_s_; }
  const std::vector<Vector6>& errors() const { return err_; }
  const std::vector<Vector6>& sigmas() const { return sigma_; }

 private:
  std::string name_;
  size_t n_ = 0;
  Vector6 sum_ = Vector6::Zero();
  Vector6 sum_sq_ = Vector6::Zero();
  Vector6 sum_var_ = Vector6::Zero();
  double nees6_ = 0;
  double nees5_ = 0;
  std::vector<double> t_s_;
  std::vector<Vector6> err_, sigma_;
};

}  // namespace civnav::eval
