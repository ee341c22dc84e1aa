// Single-frame estimation of a module's pose from its laser spots: the paper's Gauss-Newton
// iteration P(k+1) = P(k) + J+ (M - M(P(k))), or Levenberg-Marquardt for far starts, with a
// statistical test of the frame's consistency, outliers located only where they can be, and an
// honest report of what the measurements determine.
//
// Measurement vector (rows of the whitened system, in this order):
//   1. spots on screen A (from B's lasers), in lasers_b config order, each (u, v);
//   2. spots on screen B (from A's lasers), in lasers_a config order, each (u, v);
//   3. the distance-meter range, if the observation has one;
//   4. the z prior pseudo-measurement z = nominal_distance_m, if z_prior_sigma_m > 0.
// Every row is whitened by its sigma (residual = (measured - predicted) / sigma). The order of
// Observation::spots does not matter; SolveSummary::rejected_spot_indices index into it.
//
// Column scaling. Rank, step and covariance are computed on the column-scaled whitened Jacobian
// Js = J D^-1, D = diag(|column j of J|) (a column that is zero gets D = 1): every parameter's
// column has unit norm, so the truncation test compares like with like (metres beside radians
// would not). The step and the covariance are mapped back with D^-1.
//
// Truncation rule. Singular values of Js below rcond * s_max are dropped from the step (a
// truncated pseudo-inverse); the covariance gives each dropped direction the scaled variance
// max(kUnknownVariance, 1 / (rcond s_max)^2), above that of every kept direction and above the
// prior's (a scaled column has unit norm, so the prior alone gives a scaled variance of at most
// 1 / (its share of the column's information), far below 1e12 for any real prior). rank = the
// number of singular values kept; the step of every iteration and the covariance use the same
// rank (a Cholesky step is taken only when a bound on the smallest eigenvalue of Js^T Js proves
// that nothing is truncated). A converged solve with rank < 6 reports kRankDeficient and still
// solves the directions the measurements determine (e.g. only screen B seen: x, y, psi and the
// prior's z; theta, phi stay at the start).
// How it is computed. A step is solved by Cholesky (LDL^T) of the 6x6 scaled normal equations
// when every pivot is >= 1e-10 and rank 6 is proven: lambda_min >= 6 rcond^2 by
// lambda_min >= det / 6^5 or lambda_min >= 1 / trace(inverse), with lambda_max <= trace = 6;
// otherwise by the truncated SVD of Js (Householder QR of [Js r], then a Jacobi SVD of R). At the
// solution the same three routes, in order: rank 6 proven (with lambda_min >= 6e-10 as well):
// covariance from the LDL^T inverse; else the symmetric eigendecomposition of Js^T Js when its
// eigenvalue ratio is >= max(1e-10, 100 rcond^2) (accurate, rank 6 by the rule); else QR + SVD,
// which resolves singular values down to rcond * s_max.
// Covariance = D^-1 (Js^T Js)^+ D^-1 of the whitened system at the solution (with the rule
// above), ordered x y z theta phi psi. With parallel beams and no distance meter, z's variance is
// the prior's and theta, phi are determined only given z (see kinematics.h).
// SolveSummary::singular_values are those of the unscaled whitened J (as displacement_t has always
// carried them); the rank is decided on those of Js, so the two can differ (e.g. with the prior's
// z, J's smallest singular value is ~1e-4 of its largest, Js's ~3e-2).
//
// Consistency and outliers (gate_probability = p > 0; see docs/displacement.md).
//  - Global test: at the converged solution, T = |r|^2 of the rows used against the chi-square
//    quantile of p with redundancy = rows - rank degrees of freedom. A frame that passes is used as
//    it is. A frame with redundancy 0 cannot be tested (SolveSummary::tested = false); it is used,
//    and says so in its message.
//  - A frame that fails has an outlier. Each spot i gets the standardised statistic
//    w_i = r_i^T (I - Hat)_ii^+ r_i (Hat = Js Js^+, the 2x2 block of the spot's rows): the
//    linearised drop of T when the spot is removed, with dof_i = the rank of the block
//    (eigenvalues > kMinSpotRedundancy). A spot whose block is singular (dof_i = 0) has no
//    redundancy: it cannot be tested and cannot be identified (counted in untestable_spots).
//  - The outlier is located only when exactly one spot's removal leaves a subset that passes the
//    global test with redundancy left (linearised: T - w_i <= quantile(p, redundancy - dof_i),
//    redundancy - dof_i > 0), and no other spot's statistic is within kTieTolerance of its own.
//    With 2+2 parallel lasers this never happens: a u error shows in one combination of all four
//    spots, a v error in the difference of one screen's two spots, so the candidates are tied.
//  - A located spot is removed and the subset solved again (from the current estimate); the
//    subset is accepted only if it passes the global test itself, with redundancy > 0 (a subset
//    with no redundancy cannot be checked, so it is never called consistent). Its status is
//    kConverged or kRankDeficient, its message says it was solved without the listed spots
//    (rejected_spot_indices). Otherwise (tied candidates, no single spot explains the failure, or
//    the subset fails or has no redundancy) the status is kUnresolvedOutlier: the estimate is the
//    all-spot solution, for diagnosis only.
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
  double rcond = 1e-9;             // truncation of small singular values (rule above)
  double z_prior_sigma_m = 0.05;   // prior z = nominal_distance_m; <= 0 disables it (allowed only
                                   // with a distance meter or non-parallel beams)
  double default_sigma_m = 0.001;  // spot sigma when Spot::sigma_m <= 0
  // Probability of the consistency test (rule above): a clean frame fails it with probability
  // 1 - gate_probability. 0 disables testing (every converged frame is used as it is); otherwise
  // it must be in (0, 1).
  double gate_probability = 0.999;
  double lm_initial_lambda = 1e-3;  // LM damping, relative to the (unit) scaled diagonal
  // LM's damping limit: when lambda would exceed it (no step decreases the cost), the solve stops
  // with kStuck. Must be > lm_initial_lambda.
  double lm_max_lambda = 1e16;

  // False with a message naming the option, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

enum class SolveStatus {
  kConverged,          // step below tolerance, rank 6, consistent (or untestable: see `tested`)
  kRankDeficient,      // the same, but rank < 6: some directions are not determined
  kMaxIterations,      // max_iterations reached; the estimate is the last iterate
  kDiverged,           // a beam missed its screen or the cost became non-finite; estimate = start
  kTooFewSpots,        // no spot and no range
  kInvalidInput,       // see CheckObservation; or a non-finite start
  kUnresolvedOutlier,  // converged, but the frame fails the consistency test and its outlier
                       // cannot be located: do not use the estimate
  kStuck,              // Levenberg-Marquardt at its damping limit: no step decreases the cost
                       // although the step is not below tolerance
};
const char* ToString(SolveStatus status);

// True for the two statuses whose estimate and covariance may be used (by the EKF, the chain,
// the user): kConverged and kRankDeficient. Every other status means "do not use this estimate".
constexpr bool IsUsable(SolveStatus status) {
  return status == SolveStatus::kConverged || status == SolveStatus::kRankDeficient;
}

// The one validation of an observation against a module's geometry, shared by the solver, the
// EKF and civnav::convert: nullptr when valid, else a static message. Invalid: more spots than
// lasers; a spot with an unknown screen or a laser index out of range; a non-finite coordinate;
// a spot sigma that is not ObservedSigmaValid; two spots of one laser on one screen (*spot_index
// receives the later one's index, when not null); a range without a distance meter, a non-finite
// or non-positive range, or a range sigma that is not ObservedSigmaValid.
const char* CheckObservation(const ModuleGeometry& geometry, const Observation& obs,
                             double default_sigma_m, int* spot_index = nullptr);

// Smallest eigenvalue of a spot's 2x2 block of (I - Hat) for which that direction of the spot is
// testable (rule above).
constexpr double kMinSpotRedundancy = 1e-6;
// Two candidate spots are tied when the smaller standardised statistic is at least
// (1 - kTieTolerance) times the larger.
constexpr double kTieTolerance = 0.05;

// Variance (per parameter) reported when a solve could not evaluate the model at all.
constexpr double kUnknownVariance = 1e12;

struct SolveSummary {
  SolveStatus status = SolveStatus::kInvalidInput;
  const char* message = "";                   // why it stopped (a static string)
  int iterations = 0;                         // steps computed, over all reruns
  double initial_cost = 0.0;                  // 0.5 |whitened residual|^2 at the start, all spots
  double final_cost = 0.0;                    // at the estimate, spots used
  double residual_rms = 0.0;                  // RMS of the used spots' coordinate residuals, metres
  Vector6 singular_values = Vector6::Zero();  // of the (unscaled) whitened J, descending
  int rank = 0;
  Matrix6 covariance = Matrix6::Identity() * kUnknownVariance;  // x y z theta phi psi
  int spots_used = 0;
  int spots_rejected = 0;
  std::vector<int> rejected_spot_indices;  // into Observation::spots: removed as outliers
  // The global consistency test of the rows used (rule above).
  bool tested = false;          // false: gate disabled, not converged, or redundancy 0
  int redundancy = 0;           // rows - rank of the rows used
  double test_statistic = 0.0;  // |whitened residual|^2 of the rows used (= 2 final_cost)
  double test_threshold = 0.0;  // ChiSquareQuantile(gate_probability, redundancy)
  int untestable_spots = 0;     // tested solves: spots with no redundancy (an error in one of
                                // them cannot be seen: the test passes whatever it is)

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
  double quantile_[kMaxRows + 1] = {};  // ChiSquareQuantile(gate_probability, dof), dof >= 1
};

// Covariance of the whitened least-squares problem at pose P: (J^T J)^-1 with the truncation
// rule, rows as in Solve (all spots of obs, range, prior). Used to predict precision (design).
// Returns false on invalid input or when a beam misses. singular_values/rank may be null.
bool CovarianceAt(const ModuleGeometry& geometry, const SolverOptions& options,
                  const Observation& obs, const Vector6& P, Matrix6* covariance,
                  Vector6* singular_values, int* rank);

}  // namespace civnav::displacement
