#include "civnav/displacement/solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "kinematics_internal.h"

namespace civnav::displacement {
namespace {

constexpr int kMaxSpots = 2 * kMaxLasersPerStation;
// Smallest pivot of the column-scaled normal matrix (unit diagonal) for which a Gauss-Newton step
// is taken by Cholesky; below it the step comes from the truncated SVD.
constexpr double kMinScaledPivot = 1e-10;
constexpr double kMaxLambda = 1e16;

// The rows of one solve, in the documented order.
struct Problem {
  int n_spots = 0;
  int spot_index[kMaxSpots];  // into Observation::spots
  Screen screen[kMaxSpots];
  const Laser* laser[kMaxSpots];
  Eigen::Vector2d meas[kMaxSpots];
  double inv_sigma[kMaxSpots];
  const DistanceMeter* meter = nullptr;
  bool has_range = false;
  double range = 0.0;
  double range_inv_sigma = 0.0;
  bool has_prior = false;
  double prior_z = 0.0;
  double prior_inv_sigma = 0.0;

  int rows() const { return 2 * n_spots + (has_range ? 1 : 0) + (has_prior ? 1 : 0); }

  void RemoveSpot(int k) {
    for (int i = k; i + 1 < n_spots; ++i) {
      spot_index[i] = spot_index[i + 1];
      screen[i] = screen[i + 1];
      laser[i] = laser[i + 1];
      meas[i] = meas[i + 1];
      inv_sigma[i] = inv_sigma[i + 1];
    }
    --n_spots;
  }
};

// The whitened system at one pose.
struct Linearization {
  int rows = 0;
  Eigen::Matrix<double, kMaxRows, 6> J;  // d(predicted)/dP / sigma
  Eigen::Matrix<double, kMaxRows, 1> r;  // (measured - predicted) / sigma
  Matrix6 H;                             // J^T J
  Vector6 g;                             // J^T r
  double cost = 0.0;                     // 0.5 |r|^2
};

// Evaluates residuals (and the Jacobian, H and g when `jacobian`). False if a beam misses its
// screen or a value is not finite.
bool Evaluate(const Problem& p, const Vector6& P, bool jacobian, Linearization* lin) {
  internal::PoseFrame f;
  internal::MakePoseFrame(P, &f);
  if (jacobian) {
    lin->H.setZero();
    lin->g.setZero();
  }
  int row = 0;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 6> Js;
  for (int k = 0; k < p.n_spots; ++k) {
    const Laser& l = *p.laser[k];
    const bool ok =
        p.screen[k] == Screen::kA
            ? internal::BeamOnScreenA(f, l.origin_m, l.direction, &uv, jacobian ? &Js : nullptr)
            : internal::BeamOnScreenB(f, l.origin_m, l.direction, &uv, nullptr,
                                      jacobian ? &Js : nullptr, nullptr);
    if (!ok) return false;
    const Eigen::Vector2d rk = (p.meas[k] - uv) * p.inv_sigma[k];
    lin->r.segment<2>(row) = rk;
    if (jacobian) {
      const Eigen::Matrix<double, 2, 6> Jw = Js * p.inv_sigma[k];
      lin->J.block<2, 6>(row, 0) = Jw;
      lin->H.noalias() += Jw.transpose() * Jw;
      lin->g.noalias() += Jw.transpose() * rk;
    }
    row += 2;
  }
  if (p.has_range) {
    double s = 0.0;
    Eigen::Matrix<double, 1, 6> Jr;
    if (!internal::BeamOnScreenB(f, p.meter->origin_m, p.meter->direction, nullptr, &s,
                                 jacobian ? &Js : nullptr, jacobian ? &Jr : nullptr))
      return false;
    const double rr = (p.range - s) * p.range_inv_sigma;
    lin->r[row] = rr;
    if (jacobian) {
      const Eigen::Matrix<double, 1, 6> Jw = Jr * p.range_inv_sigma;
      lin->J.row(row) = Jw;
      lin->H.noalias() += Jw.transpose() * Jw;
      lin->g.noalias() += Jw.transpose() * rr;
    }
    ++row;
  }
  if (p.has_prior) {
    const double rp = (p.prior_z - P[kZ]) * p.prior_inv_sigma;
    lin->r[row] = rp;
    if (jacobian) {
      lin->J.row(row).setZero();
      lin->J(row, kZ) = p.prior_inv_sigma;
      lin->H(kZ, kZ) += p.prior_inv_sigma * p.prior_inv_sigma;
      lin->g[kZ] += p.prior_inv_sigma * rp;
    }
    ++row;
  }
  lin->rows = row;
  lin->cost = 0.5 * lin->r.head(row).squaredNorm();
  if (!std::isfinite(lin->cost)) return false;
  if (jacobian && !lin->H.allFinite()) return false;
  return true;
}

// Singular values and right singular vectors of the whitened Jacobian J, by one of two routes:
//  - well conditioned (lambda_min >= kEigenTrust * lambda_max of H = J^T J, so every singular
//    value is far above rcond * s_max and known to ~1e-6 relative accuracy): the symmetric
//    eigendecomposition of H, s = sqrt(lambda). This is the common, fast path.
//  - otherwise: a Householder QR of [J r] (J = Q [R; 0]) and a Jacobi SVD R = U S V^T, accurate
//    down to the smallest singular values, so the truncation rule is applied faithfully.
struct Decomposition {
  Vector6 s = Vector6::Zero();  // descending
  Matrix6 U = Matrix6::Identity();
  Matrix6 V = Matrix6::Identity();
  Vector6 qtr = Vector6::Zero();  // (Q^T r)[0:6], QR route
  Vector6 g = Vector6::Zero();    // J^T r, eigen route
  bool from_normal_equations = false;
  double threshold = 0.0;  // rcond * s_max
  int rank = 0;

  // Truncated pseudo-inverse step J+ r.
  Vector6 Step() const {
    Vector6 c;
    if (from_normal_equations) {
      c = V.transpose() * g;
      for (int i = 0; i < 6; ++i) c[i] = (i < rank) ? c[i] / (s[i] * s[i]) : 0.0;
    } else {
      c = U.transpose() * qtr;
      for (int i = 0; i < 6; ++i) c[i] = (i < rank) ? c[i] / s[i] : 0.0;
    }
    return V * c;
  }

  // (J^T J)^-1 with singular values clamped up to the threshold.
  Matrix6 Covariance() const {
    if (!(s[0] > 0.0) || !(threshold > 0.0)) return Matrix6::Identity() * kUnknownVariance;
    Vector6 w;
    for (int i = 0; i < 6; ++i) {
      const double si = std::max(s[i], threshold);
      w[i] = std::min(1.0 / (si * si), kUnknownVariance);
    }
    Matrix6 C = V * w.asDiagonal() * V.transpose();
    return 0.5 * (C + C.transpose());
  }
};

// Smallest lambda_min / lambda_max of J^T J for which its eigendecomposition is used.
constexpr double kEigenTrust = 1e-10;

void Decompose(const Linearization& lin, double rcond, Decomposition* d) {
  {
    Eigen::SelfAdjointEigenSolver<Matrix6> es(lin.H);  // ascending eigenvalues
    const Vector6& lambda = es.eigenvalues();
    const double lmax = lambda[5], lmin = lambda[0];
    if (es.info() == Eigen::Success && lmax > 0.0 &&
        lmin >= std::max(kEigenTrust, 100.0 * rcond * rcond) * lmax) {
      for (int i = 0; i < 6; ++i) {
        d->s[i] = std::sqrt(lambda[5 - i]);
        d->V.col(i) = es.eigenvectors().col(5 - i);
      }
      d->g = lin.g;
      d->from_normal_equations = true;
      d->threshold = rcond * d->s[0];
      d->rank = 6;
      return;
    }
  }
  d->from_normal_equations = false;
  const int m = lin.rows;
  Eigen::Matrix<double, kMaxRows, 7> A;
  A.topLeftCorner(m, 6) = lin.J.topRows(m);
  A.col(6).head(m) = lin.r.head(m);
  const int kmax = std::min(m, 6);
  for (int k = 0; k < kmax; ++k) {
    const int len = m - k;
    auto x = A.col(k).segment(k, len);
    double alpha = x.norm();
    if (alpha == 0.0) continue;
    if (x[0] > 0.0) alpha = -alpha;
    Eigen::Matrix<double, kMaxRows, 1> v;
    v.head(len) = x;
    v[0] -= alpha;
    const double vv = v.head(len).squaredNorm();
    if (vv == 0.0) continue;
    for (int j = k; j < 7; ++j) {
      auto col = A.col(j).segment(k, len);
      const double tau = 2.0 * v.head(len).dot(col) / vv;
      col -= tau * v.head(len);
    }
  }
  Matrix6 R = Matrix6::Zero();
  for (int i = 0; i < kmax; ++i)
    for (int j = i; j < 6; ++j) R(i, j) = A(i, j);
  d->qtr.setZero();
  d->qtr.head(kmax) = A.col(6).head(kmax);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // false positive inside Eigen's JacobiSVD
#endif
  Eigen::JacobiSVD<Matrix6, Eigen::NoQRPreconditioner> svd(
      R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  d->s = svd.singularValues();
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  d->U = svd.matrixU();
  d->V = svd.matrixV();
  d->threshold = rcond * d->s[0];
  d->rank = 0;
  for (int i = 0; i < 6; ++i)
    if (d->s[i] > 0.0 && d->s[i] >= d->threshold) ++d->rank;
}

// Cholesky (LDL^T, no pivoting) solve of the 6x6 normal equations A x = b. False when a pivot is
// below kMinScaledPivot times its diagonal entry: a pivot of the column-scaled matrix
// D^-1 A D^-1 (unit diagonal) is d_i / A_ii, so this is a scale-free test of near-singularity.
inline bool SolveNormalEquations(const Matrix6& A, const Vector6& b, Vector6* x) {
  double L[6][6];
  double d[6];
  for (int j = 0; j < 6; ++j) {
    double dj = A(j, j);
    for (int k = 0; k < j; ++k) dj -= L[j][k] * L[j][k] * d[k];
    if (!(dj >= kMinScaledPivot * A(j, j)) || !(dj > 0.0)) return false;
    d[j] = dj;
    for (int i = j + 1; i < 6; ++i) {
      double v = A(i, j);
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k] * d[k];
      L[i][j] = v / dj;
    }
  }
  double y[6];
  for (int i = 0; i < 6; ++i) {
    double v = b[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v;
  }
  for (int i = 5; i >= 0; --i) {
    double v = y[i] / d[i];
    for (int k = i + 1; k < 6; ++k) v -= L[k][i] * (*x)[k];
    (*x)[i] = v;
  }
  return true;
}

inline Vector6 ColumnNorms(const Matrix6& H) { return H.diagonal().cwiseMax(0.0).cwiseSqrt(); }

// Builds the rows of a solve from an observation. Returns kConverged when fine, else the error.
SolveStatus BuildProblem(const ModuleGeometry& g, const SolverOptions& o, const Observation& obs,
                         Problem* p, const char** message) {
  const int n_b = static_cast<int>(g.lasers_b.size());  // lasers seen on screen A
  const int n_a = static_cast<int>(g.lasers_a.size());  // lasers seen on screen B
  int slot[2][kMaxLasersPerStation];
  for (auto& s : slot)
    for (int& v : s) v = -1;
  if (obs.spots.size() > static_cast<size_t>(kMaxSpots)) {
    *message = "more spots than lasers";
    return SolveStatus::kInvalidInput;
  }
  for (size_t i = 0; i < obs.spots.size(); ++i) {
    const Spot& s = obs.spots[i];
    const int screen = static_cast<int>(s.screen);
    if (screen != 0 && screen != 1) {
      *message = "spot with an unknown screen";
      return SolveStatus::kInvalidInput;
    }
    const int n = screen == 0 ? n_b : n_a;
    if (s.laser < 0 || s.laser >= n) {
      *message = "spot with a laser index out of range";
      return SolveStatus::kInvalidInput;
    }
    if (!s.uv_m.allFinite() || !ObservedSigmaValid(s.sigma_m, o.default_sigma_m)) {
      *message = "spot with a non-finite coordinate or a sigma out of range";
      return SolveStatus::kInvalidInput;
    }
    if (slot[screen][s.laser] >= 0) {
      *message = "two spots of the same laser on the same screen";
      return SolveStatus::kInvalidInput;
    }
    slot[screen][s.laser] = static_cast<int>(i);
  }
  p->n_spots = 0;
  for (int screen = 0; screen < 2; ++screen) {
    const int n = screen == 0 ? n_b : n_a;
    for (int l = 0; l < n; ++l) {
      const int i = slot[screen][l];
      if (i < 0) continue;
      const Spot& s = obs.spots[i];
      const int k = p->n_spots++;
      p->spot_index[k] = i;
      p->screen[k] = s.screen;
      p->laser[k] = screen == 0 ? &g.lasers_b[l] : &g.lasers_a[l];
      p->meas[k] = s.uv_m;
      p->inv_sigma[k] = 1.0 / (s.sigma_m > 0.0 ? s.sigma_m : o.default_sigma_m);
    }
  }
  p->has_range = false;
  if (obs.range_m) {
    if (!g.distance_meter) {
      *message = "a range but no distance meter in the geometry";
      return SolveStatus::kInvalidInput;
    }
    if (!std::isfinite(*obs.range_m) || !ObservedSigmaValid(obs.range_sigma_m, o.default_sigma_m)) {
      *message = "non-finite range or a range sigma out of range";
      return SolveStatus::kInvalidInput;
    }
    p->has_range = true;
    p->meter = &*g.distance_meter;
    p->range = *obs.range_m;
    p->range_inv_sigma = 1.0 / (obs.range_sigma_m > 0.0 ? obs.range_sigma_m : o.default_sigma_m);
  }
  p->has_prior = o.z_prior_sigma_m > 0.0;
  p->prior_z = g.nominal_distance_m;
  p->prior_inv_sigma = p->has_prior ? 1.0 / o.z_prior_sigma_m : 0.0;
  if (p->n_spots == 0 && !p->has_range) {
    *message = "no spot and no range";
    return SolveStatus::kTooFewSpots;
  }
  return SolveStatus::kConverged;
}

// Iterates from *P, where *lin has been evaluated (with the Jacobian). On return *lin is the
// linearisation at *P and *dec its decomposition (unless kDiverged).
SolveStatus IterateImpl(const Problem& prob, const SolverOptions& o, Vector6* P,
                        Linearization** current, Linearization** spare, Decomposition* dec,
                        int* iterations, const char** message, std::vector<Vector6>* trace) {
  Linearization* lin = *current;
  Linearization* trial = *spare;
  const bool lm = o.method == SolverOptions::Method::kLevenbergMarquardt;
  double lambda = o.lm_initial_lambda;
  for (int k = 0; k < o.max_iterations;) {
    const Vector6 dc = ColumnNorms(lin->H);
    Vector6 step;
    bool decomposed = false;
    bool solved;
    if (lm) {
      // Marquardt: damp each parameter in proportion to its diagonal (scale-free); a parameter
      // the rows do not touch gets a unit diagonal and a zero step.
      Matrix6 A = lin->H;
      for (int i = 0; i < 6; ++i) A(i, i) = A(i, i) > 0.0 ? A(i, i) * (1.0 + lambda) : 1.0;
      solved = SolveNormalEquations(A, lin->g, &step);
    } else {
      solved = SolveNormalEquations(lin->H, lin->g, &step);
    }
    if (!solved || !step.allFinite()) {
      Decompose(*lin, o.rcond, dec);
      decomposed = true;
      step = dec->Step();
    }
    ++k;
    ++*iterations;
    const double step_norm = dc.cwiseProduct(step).norm();
    const double ref = dc.cwiseProduct(*P).norm();
    if (step_norm <= o.step_tolerance * (ref + o.step_tolerance)) {
      if (!decomposed) Decompose(*lin, o.rcond, dec);
      *message = "step below tolerance";
      return dec->rank < 6 ? SolveStatus::kRankDeficient : SolveStatus::kConverged;
    }
    const Vector6 next = *P + step;
    if (!lm) {
      if (!next.allFinite() || !Evaluate(prob, next, true, lin)) {
        *message = "a beam missed its screen or the cost became non-finite";
        return SolveStatus::kDiverged;
      }
      *P = next;
      if (trace) trace->push_back(*P);
      continue;
    }
    if (Evaluate(prob, next, true, trial) && trial->cost <= lin->cost) {
      std::swap(lin, trial);
      *current = lin;
      *spare = trial;
      *P = next;
      if (trace) trace->push_back(*P);
      lambda = std::max(lambda * 0.1, 1e-15);
    } else {
      lambda *= 10.0;
      if (lambda > kMaxLambda) {
        Decompose(*lin, o.rcond, dec);
        *message = "LM: no step decreases the cost";
        return dec->rank < 6 ? SolveStatus::kRankDeficient : SolveStatus::kConverged;
      }
    }
  }
  Decompose(*lin, o.rcond, dec);
  *message = "max_iterations reached";
  return SolveStatus::kMaxIterations;
}

SolveStatus Iterate(const Problem& prob, const SolverOptions& o, Vector6* P, Linearization* lin,
                    Linearization* trial, Decomposition* dec, int* iterations, const char** message,
                    std::vector<Vector6>* trace) {
  Linearization* current = lin;
  Linearization* spare = trial;
  const SolveStatus status =
      IterateImpl(prob, o, P, &current, &spare, dec, iterations, message, trace);
  if (current != lin) *lin = *current;  // LM accepted into the spare buffer
  return status;
}

bool AllFinite(const Vector6& v) { return v.allFinite(); }

}  // namespace

bool SolverOptions::IsValid(std::string* error) const {
  std::ostringstream m;
  if (method != Method::kGaussNewton && method != Method::kLevenbergMarquardt) {
    m << "SolverOptions::method = " << static_cast<int>(method) << " is not a known method";
  } else if (max_iterations < 1) {
    m << "SolverOptions::max_iterations = " << max_iterations << ", must be >= 1";
  } else if (!std::isfinite(step_tolerance) || step_tolerance < 0.0) {
    m << "SolverOptions::step_tolerance = " << step_tolerance << ", must be finite and >= 0";
  } else if (!std::isfinite(rcond) || rcond <= 0.0 || rcond >= 1.0) {
    m << "SolverOptions::rcond = " << rcond << ", must be in (0, 1)";
  } else if (!std::isfinite(z_prior_sigma_m)) {
    m << "SolverOptions::z_prior_sigma_m = " << z_prior_sigma_m
      << ", must be finite (> 0 enables the prior, <= 0 disables it)";
  } else if (!SigmaInRange(default_sigma_m)) {
    m << "SolverOptions::default_sigma_m = " << default_sigma_m << ", must be in [" << kMinSigmaM
      << ", " << kMaxSigmaM << "]";
  } else if (!std::isfinite(gate_chi2)) {
    m << "SolverOptions::gate_chi2 = " << gate_chi2
      << ", must be finite (> 0 enables the gate, <= 0 disables it)";
  } else if (!std::isfinite(lm_initial_lambda) || lm_initial_lambda <= 0.0) {
    m << "SolverOptions::lm_initial_lambda = " << lm_initial_lambda << ", must be finite and > 0";
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

const char* ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged:
      return "CONVERGED";
    case SolveStatus::kRankDeficient:
      return "RANK_DEFICIENT";
    case SolveStatus::kMaxIterations:
      return "MAX_ITERATIONS";
    case SolveStatus::kDiverged:
      return "DIVERGED";
    case SolveStatus::kTooFewSpots:
      return "TOO_FEW_SPOTS";
    case SolveStatus::kInvalidInput:
      return "INVALID_INPUT";
  }
  return "UNKNOWN";
}

std::string SolveSummary::BriefReport() const {
  std::ostringstream m;
  m << "displacement solve: " << ToString(status) << " (" << message << "), iterations "
    << iterations << ", cost " << initial_cost << " -> " << final_cost << ", residual rms "
    << residual_rms << " m, rank " << rank << "/6, spots used " << spots_used << ", rejected "
    << spots_rejected;
  return m.str();
}

Solver::Solver(ModuleGeometry geometry, SolverOptions options)
    : geometry_(std::move(geometry)), options_(options) {
  std::string error;
  if (!geometry_.IsValid(&error))
    throw std::invalid_argument("displacement::Solver: invalid geometry: " + error);
  if (!options_.IsValid(&error))
    throw std::invalid_argument("displacement::Solver: invalid options: " + error);
  if (options_.z_prior_sigma_m <= 0.0 && !geometry_.distance_meter &&
      geometry_.AllBeamsParallel()) {
    std::ostringstream m;
    m << "displacement::Solver: SolverOptions::z_prior_sigma_m = " << options_.z_prior_sigma_m
      << " disables the z prior, but z is unobservable (parallel beams, no distance meter)";
    throw std::invalid_argument(m.str());
  }
}

SolveSummary Solver::Solve(const Observation& obs, const Vector6& start, Vector6* estimate,
                           std::vector<Vector6>* trace) const {
  if (!estimate) throw std::invalid_argument("displacement::Solver::Solve: estimate is null");
  SolveSummary summary;
  *estimate = start;
  if (trace) {
    trace->clear();
    trace->push_back(start);
  }
  if (!AllFinite(start)) {
    summary.status = SolveStatus::kInvalidInput;
    summary.message = "non-finite start";
    return summary;
  }
  Problem prob;
  summary.status = BuildProblem(geometry_, options_, obs, &prob, &summary.message);
  if (summary.status != SolveStatus::kConverged) return summary;

  Linearization lin, trial;
  Decomposition dec;
  Vector6 P = start;
  if (!Evaluate(prob, P, true, &lin)) {
    summary.status = SolveStatus::kDiverged;
    summary.message = "a beam misses its screen at the start";
    return summary;
  }
  summary.initial_cost = lin.cost;
  SolveStatus status;
  while (true) {
    status = Iterate(prob, options_, &P, &lin, &trial, &dec, &summary.iterations, &summary.message,
                     trace);
    if (status == SolveStatus::kDiverged) {
      summary.status = status;
      return summary;
    }
    if (status == SolveStatus::kMaxIterations || options_.gate_chi2 <= 0.0) break;
    if (lin.rows - dec.rank < 2 || prob.n_spots < 2) break;
    int worst = -1;
    double worst_d2 = options_.gate_chi2;
    for (int k = 0; k < prob.n_spots; ++k) {
      const double d2 = lin.r.segment<2>(2 * k).squaredNorm();
      if (d2 > worst_d2) {
        worst_d2 = d2;
        worst = k;
      }
    }
    if (worst < 0) break;
    summary.rejected_spot_indices.push_back(prob.spot_index[worst]);
    prob.RemoveSpot(worst);
    if (!Evaluate(prob, P, true, &lin)) {
      summary.status = SolveStatus::kDiverged;
      summary.message = "a beam misses its screen after a gate rejection";
      return summary;
    }
  }
  summary.status = status;
  *estimate = P;
  summary.final_cost = lin.cost;
  double ss = 0.0;
  for (int k = 0; k < prob.n_spots; ++k)
    ss += lin.r.segment<2>(2 * k).squaredNorm() / (prob.inv_sigma[k] * prob.inv_sigma[k]);
  summary.residual_rms = prob.n_spots > 0 ? std::sqrt(ss / (2.0 * prob.n_spots)) : 0.0;
  summary.singular_values = dec.s;
  summary.rank = dec.rank;
  summary.covariance = dec.Covariance();
  summary.spots_used = prob.n_spots;
  summary.spots_rejected = static_cast<int>(summary.rejected_spot_indices.size());
  return summary;
}

bool CovarianceAt(const ModuleGeometry& geometry, const SolverOptions& options,
                  const Observation& obs, const Vector6& P, Matrix6* covariance,
                  Vector6* singular_values, int* rank) {
  if (!AllFinite(P)) return false;
  Problem prob;
  const char* message = "";
  if (BuildProblem(geometry, options, obs, &prob, &message) != SolveStatus::kConverged)
    return false;
  Linearization lin;
  if (!Evaluate(prob, P, true, &lin)) return false;
  Decomposition dec;
  Decompose(lin, options.rcond, &dec);
  if (covariance) *covariance = dec.Covariance();
  if (singular_values) *singular_values = dec.s;
  if (rank) *rank = dec.rank;
  return true;
}

}  // namespace civnav::displacement
