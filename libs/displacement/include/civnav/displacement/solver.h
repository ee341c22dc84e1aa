// Single-frame estimation of a module's pose from its laser spots: the paper's Gauss-Newton
// iteration P(k+1) = P(k) + J+ (M - M(P(k))), or Levenberg-Marquardt for far starts, with a
// chi-square gate on the spots and an honest report of what the measurements determine.
//
// Measurement vector (rows of the whitened system, in this order):
//   1. spots on screen A (from B's lasers), in lasers_b config order, each (u, v);
//   2. spots on screen B (from A's lasers), in lasers_a config order, each (u, v);
//   3. the distance-meter range, if the observation has one;
//   4. the z prior pseudo-measurement z = nominal_distance_m, if z_prior_sigma_m > 0.
// Every row is whitened by its sigma (residual = (measured - predicted) / sigma). The order of
// Observation::spots does not matter; SolveSummary::rejected_spot_indices index into it.
//
// Truncation rule. Singular values of the whitened Jacobian J below rcond * s_max are dropped
// from the step (a truncated pseudo-inverse) and, in the covariance, clamped up to rcond * s_max,
// so that undetermined directions get a huge but finite variance (never Inf or NaN). rank = the
// number of singular values kept; a converged solve with rank < 6 reports kRankDeficient and still
// solves the directions the measurements determine (e.g. only screen B seen: x, y, psi and the
// prior's z; theta, phi stay at the start).
// How it is computed. A Gauss-Newton step is solved by Cholesky (LDL^T) of the 6x6 normal
// equations while every pivot of the column-scaled normal matrix is >= 1e-10 (a scale-free test of
// good conditioning); otherwise by the truncated SVD of J (Householder QR of [J r], then a Jacobi
// SVD of R). At the solution, singular values and covariance come from the symmetric
// eigendecomposition of J^T J when its eigenvalue ratio is >= max(1e-10, 100 rcond^2), where it is
// accurate and rank = 6 by the rule; otherwise from the QR + SVD route, which resolves singular
// values down to rcond * s_max.
// Covariance = (J^T J)^-1 of the whitened system at the solution (with the clamping above),
// ordered x y z theta phi psi. With parallel beams and no distance meter, z's variance is the
// prior's and theta, phi are determined only given z (see kinematics.h).
#pragma once

#include <cmath>

#include <string>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

// Rows of the largest whitened system: 2 screens x kMaxLasersPerStation spots x 2, range, prior.
constexpr int kMaxRows = 4 * kMaxLasersPerStation + 2;

// The sigmas a spot or a range may carry (metres, after the default replaces 0): outside this
// range the whitening over- or underflows, so such an observation is invalid input.
constexpr double kMinSigmaM = 1e-9;
constexpr double kMaxSigmaM = 1e3;
inline bool SigmaInRange(double sigma_m) { return sigma_m >= kMinSigmaM && sigma_m <= kMaxSigmaM; }
// A spot's or range's own sigma: 0 means "use the default"; NaN, Inf and negatives are invalid.
inline bool ObservedSigmaValid(double sigma_m, double default_sigma_m) {
  return std::isfinite(sigma_m) && sigma_m >= 0.0 &&
         SigmaInRange(sigma_m > 0.0 ? sigma_m : default_sigma_m);
}

struct SolverOptions {
  enum class Method { kGaussNewton, kLevenbergMarquardt };
  Method method = Method::kGaussNewton;
  int max_iterations = 20;  // steps per solve (each rerun after a gate rejection gets its own)
  // Convergence: the step is measured in whitened parameter scale, each component multiplied by
  // the norm of its column of the whitened Jacobian (its effect on the measurements in sigmas).
  // The solve has converged when |D step| <= step_tolerance * (|D P| + step_tolerance), D = those
  // column norms (a relative test, like Ceres' parameter_tolerance). The converged step is not
  // applied.
  double step_tolerance = 1e-12;
  double rcond = 1e-9;              // truncation of small singular values (rule above)
  double z_prior_sigma_m = 0.05;    // prior z = nominal_distance_m; <= 0 disables it (allowed only
                                    // with a distance meter or non-parallel beams)
  double default_sigma_m = 0.001;   // spot sigma when Spot::sigma_m <= 0
  double gate_chi2 = 13.8155;       // per-spot (2 dof) chi-square gate, 99.9%; <= 0 disables
  double lm_initial_lambda = 1e-3;  // LM damping, relative to the (unit) scaled diagonal

  // False with a message naming the option, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

enum class SolveStatus {
  kConverged,      // step below tolerance, rank 6
  kRankDeficient,  // converged, but rank < 6: some directions are not determined
  kMaxIterations,  // max_iterations reached; the estimate is the last iterate
  kDiverged,       // a beam missed its screen or the cost became non-finite; estimate = start
  kTooFewSpots,    // no spot and no range
  kInvalidInput,   // NaN/Inf in the observation or start, unknown laser, duplicate spot, range
                   // without a distance meter
};
const char* ToString(SolveStatus status);

// Variance (per parameter) reported when a solve could not evaluate the model at all.
constexpr double kUnknownVariance = 1e12;

struct SolveSummary {
  SolveStatus status = SolveStatus::kInvalidInput;
  const char* message = "";                   // why it stopped (a static string)
  int iterations = 0;                         // steps computed, over all reruns
  double initial_cost = 0.0;                  // 0.5 |whitened residual|^2 at the start, all spots
  double final_cost = 0.0;                    // at the estimate, spots used
  double residual_rms = 0.0;                  // RMS of the used spots' coordinate residuals, metres
  Vector6 singular_values = Vector6::Zero();  // of the whitened Jacobian, descending
  int rank = 0;
  Matrix6 covariance = Matrix6::Identity() * kUnknownVariance;  // x y z theta phi psi
  int spots_used = 0;
  int spots_rejected = 0;
  std::vector<int> rejected_spot_indices;  // into Observation::spots

  std::string BriefReport() const;
};

// Holds a module's geometry and the solver options; Solve() is const and thread-compatible, and
// does not allocate on the heap unless the gate rejects a spot.
class Solver {
 public:
  // Throws std::invalid_argument when the geometry or the options are invalid, or when the z
  // prior is disabled although z is unobservable (no distance meter and parallel beams).
  Solver(ModuleGeometry geometry, SolverOptions options);

  // Estimates the pose from `obs` starting at `start`. On kDiverged, kTooFewSpots and
  // kInvalidInput *estimate = start and the covariance is kUnknownVariance * I. Throws
  // std::invalid_argument if estimate is null. With `trace`, it receives the start and every
  // accepted iterate in order (the paper's Figure 6); without it nothing is allocated.
  SolveSummary Solve(const Observation& obs, const Vector6& start, Vector6* estimate,
                     std::vector<Vector6>* trace = nullptr) const;

  const ModuleGeometry& geometry() const { return geometry_; }
  const SolverOptions& options() const { return options_; }

 private:
  ModuleGeometry geometry_;
  SolverOptions options_;
};

// Covariance of the whitened least-squares problem at pose P: (J^T J)^-1 with the truncation
// rule, rows as in Solve (all spots of obs, range, prior). Used to predict precision (design).
// Returns false on invalid input or when a beam misses. singular_values/rank may be null.
bool CovarianceAt(const ModuleGeometry& geometry, const SolverOptions& options,
                  const Observation& obs, const Vector6& P, Matrix6* covariance,
                  Vector6* singular_values, int* rank);

}  // namespace civnav::displacement
