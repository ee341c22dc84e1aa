#include "civnav/displacement/solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "civnav/core/chi2.h"
#include "kinematics_internal.h"

namespace civnav::displacement {
namespace {

constexpr int kMaxSpots = 2 * kMaxLasersPerStation;
// Smallest pivot of the column-scaled normal matrix (unit diagonal) for which a Gauss-Newton step
// is taken by Cholesky; below it the step comes from the truncated SVD.
constexpr double kMinScaledPivot = 1e-10;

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

// Column scaling of the whitened Jacobian (see solver.h): D = column norms, 1 for a zero column.
constexpr double kMinColumnNorm = 1e-100;
inline Vector6 ColumnScale(const Matrix6& H) {
  Vector6 d = H.diagonal().cwiseMax(0.0).cwiseSqrt();
  for (int i = 0; i < 6; ++i)
    if (!(d[i] >= kMinColumnNorm)) d[i] = 1.0;
  return d;
}

// LDL^T (no pivoting) of a 6x6 symmetric matrix with unit diagonal (scaled normal equations).
// False when a pivot is below kMinScaledPivot (near-singular).
struct Ldlt {
  double L[6][6];
  double d[6];
  double inv_d[6];

  bool Factor(const Matrix6& A) {
    for (int j = 0; j < 6; ++j) {
      double dj = A(j, j);
      for (int k = 0; k < j; ++k) dj -= L[j][k] * L[j][k] * d[k];
      if (!(dj >= kMinScaledPivot * A(j, j)) || !(dj > 0.0)) return false;
      d[j] = dj;
      inv_d[j] = 1.0 / dj;
      for (int i = j + 1; i < 6; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k] * d[k];
        L[i][j] = v * inv_d[j];
      }
    }
    return true;
  }

  void Solve(const Vector6& b, Vector6* x) const {
    double y[6];
    for (int i = 0; i < 6; ++i) {
      double v = b[i];
      for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
      y[i] = v;
    }
    for (int i = 5; i >= 0; --i) {
      double v = y[i] * inv_d[i];
      for (int k = i + 1; k < 6; ++k) v -= L[k][i] * (*x)[k];
      (*x)[i] = v;
    }
  }

  // True when lambda_min(A) >= bound is proven, A having unit diagonal (so lambda_max <= 6):
  // first by the cheap lambda_min >= det(A) / lambda_max^5 = prod(d) / 6^5, else by
  // lambda_min >= 1 / trace(A^-1).
  bool ProvesMinEigenvalue(double bound) const {
    double det = 1.0;
    for (double di : d) det *= di;
    return det >= bound * 7776.0 || 1.0 / TraceOfInverse() >= bound;
  }

  // trace(A^-1) = sum_i |row i of L^-1|^2 / d_i, since A^-1 = L^-T D^-1 L^-1.
  double TraceOfInverse() const {
    double M[6][6] = {};  // L^-1, unit lower triangular
    for (int i = 0; i < 6; ++i) {
      M[i][i] = 1.0;
      for (int j = 0; j < i; ++j) {
        double v = 0.0;
        for (int k = j; k < i; ++k) v -= L[i][k] * M[k][j];
        M[i][j] = v;
      }
    }
    double t = 0.0;
    for (int j = 0; j < 6; ++j)
      for (int i = j; i < 6; ++i) t += M[i][j] * M[i][j] / d[i];
    return t;
  }
};

// Largest scaled variance given to a truncated direction (keeps the covariance finite).
constexpr double kMaxTruncatedVariance = 1e30;

// Singular values and right singular vectors of the scaled whitened Jacobian Js = J D^-1, by one
// of two routes:
//  - well conditioned (lambda_min >= kEigenTrust * lambda_max of Hs = Js^T Js, so every singular
//    value is far above rcond * s_max and known to ~1e-6 relative accuracy): the symmetric
//    eigendecomposition of Hs, s = sqrt(lambda). This is the common, fast path.
//  - otherwise: a Householder QR of [Js r] (Js = Q [R; 0]) and a Jacobi SVD R = U S V^T, accurate
//    down to the smallest singular values, so the truncation rule is applied faithfully.
struct Decomposition {
  Vector6 D = Vector6::Ones();  // column scale
  Vector6 s = Vector6::Zero();  // of Js, descending (eigen and QR routes; 0 in the Cholesky one)
  Vector6 reported = Vector6::Zero();  // of the unscaled whitened J, descending (every route)
  Matrix6 U = Matrix6::Identity();
  Matrix6 V = Matrix6::Identity();
  Vector6 qtr = Vector6::Zero();  // (Q^T r)[0:6], QR route
  Vector6 gs = Vector6::Zero();   // Js^T r, eigen and Cholesky routes
  bool from_normal_equations = false;
  bool from_cholesky = false;  // rank 6 proven: Hs_inv = (Js^T Js)^-1 by LDL^T
  Matrix6 Hs = Matrix6::Zero();
  Matrix6 Hs_inv = Matrix6::Zero();
  double threshold = 0.0;  // rcond * s_max
  int rank = 0;

  // Truncated (and, with lambda > 0, Levenberg-Marquardt damped) pseudo-inverse step, unscaled:
  // D^-1 sum over kept k of v_k s_k (u_k^T r) / (s_k^2 + lambda).
  Vector6 Step(double lambda) const {
    if (from_cholesky) {
      Matrix6 A = Hs;
      A.diagonal().array() += lambda;
      Ldlt f;
      if (!f.Factor(A)) return Vector6::Constant(NAN);
      Vector6 x;
      f.Solve(gs, &x);
      return x.cwiseQuotient(D);
    }
    Vector6 c;
    if (from_normal_equations) {
      c = V.transpose() * gs;
      for (int i = 0; i < 6; ++i) c[i] = (i < rank) ? c[i] / (s[i] * s[i] + lambda) : 0.0;
    } else {
      c = U.transpose() * qtr;
      for (int i = 0; i < 6; ++i) c[i] = (i < rank) ? c[i] * s[i] / (s[i] * s[i] + lambda) : 0.0;
    }
    return (V * c).cwiseQuotient(D);
  }

  // D^-1 (Js^T Js)^+ D^-1 with the truncated directions' variance of the rule in solver.h.
  Matrix6 Covariance() const {
    const Vector6 Dinv = D.cwiseInverse();
    if (from_cholesky) {
      const Matrix6 C = Dinv.asDiagonal() * Hs_inv * Dinv.asDiagonal();
      return 0.5 * (C + C.transpose());
    }
    if (!(s[0] > 0.0) || !(threshold > 0.0)) return Matrix6::Identity() * kUnknownVariance;
    const double truncated =
        std::min(std::max(kUnknownVariance, 1.0 / (threshold * threshold)), kMaxTruncatedVariance);
    Vector6 w;
    for (int i = 0; i < 6; ++i) w[i] = i < rank ? 1.0 / (s[i] * s[i]) : truncated;
    Matrix6 C = Dinv.asDiagonal() * (V * w.asDiagonal() * V.transpose()) * Dinv.asDiagonal();
    return 0.5 * (C + C.transpose());
  }

  // (Js^T Js)^+ over the kept directions (scaled): V_kept S_kept^-2 V_kept^T.
  Matrix6 KeptInverse() const {
    if (from_cholesky) return Hs_inv;
    Vector6 w;
    for (int i = 0; i < 6; ++i) w[i] = i < rank ? 1.0 / (s[i] * s[i]) : 0.0;
    return V * w.asDiagonal() * V.transpose();
  }
};

// Singular values of the unscaled whitened J from the eigenvalues of H = J^T J (descending), as
// SolveSummary::singular_values reports them.
inline Vector6 UnscaledSingularValues(const Matrix6& H) {
  const Vector6 lambda =
      Eigen::SelfAdjointEigenSolver<Matrix6>(H, Eigen::EigenvaluesOnly).eigenvalues();
  Vector6 s;
  for (int i = 0; i < 6; ++i) s[i] = std::sqrt(std::max(lambda[5 - i], 0.0));
  return s;
}

// Smallest lambda_min / lambda_max of Js^T Js for which its eigendecomposition is used.
constexpr double kEigenTrust = 1e-10;

void Decompose(const Linearization& lin, double rcond, Decomposition* d) {
  d->D = ColumnScale(lin.H);
  const Vector6 Dinv = d->D.cwiseInverse();
  d->from_cholesky = false;
  {
    const Matrix6 Hs = lin.H.cwiseProduct(Dinv * Dinv.transpose());
    // Rank 6 proven (lambda_min >= 1 / trace(Hs^-1), lambda_max <= 6) with every eigenvalue far
    // above the accuracy of a symmetric eigensolver: the inverse by LDL^T, the singular values
    // from the eigenvalues alone.
    Ldlt f;
    if (f.Factor(Hs) && f.ProvesMinEigenvalue(6.0 * std::max(kEigenTrust, rcond * rcond))) {
      for (int j = 0; j < 6; ++j) {
        Vector6 x;
        f.Solve(Vector6::Unit(j), &x);
        d->Hs_inv.col(j) = x;
      }
      d->s.setZero();
      d->reported = UnscaledSingularValues(lin.H);
      d->Hs = Hs;
      d->gs = lin.g.cwiseProduct(Dinv);
      d->from_cholesky = true;
      d->from_normal_equations = false;
      d->threshold = rcond * d->s[0];
      d->rank = 6;
      return;
    }
    Eigen::SelfAdjointEigenSolver<Matrix6> es(Hs);  // ascending eigenvalues
    const Vector6& lambda = es.eigenvalues();
    const double lmax = lambda[5], lmin = lambda[0];
    if (es.info() == Eigen::Success && lmax > 0.0 &&
        lmin >= std::max(kEigenTrust, 100.0 * rcond * rcond) * lmax) {
      for (int i = 0; i < 6; ++i) {
        d->s[i] = std::sqrt(lambda[5 - i]);
        d->V.col(i) = es.eigenvectors().col(5 - i);
      }
      d->reported = UnscaledSingularValues(lin.H);
      d->gs = lin.g.cwiseProduct(Dinv);
      d->from_normal_equations = true;
      d->threshold = rcond * d->s[0];
      d->rank = 6;
      return;
    }
  }
  d->from_normal_equations = false;
  const int m = lin.rows;
  Eigen::Matrix<double, kMaxRows, 7> A;
  A.topLeftCorner(m, 6) = lin.J.topRows(m) * Dinv.asDiagonal();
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
  // J = Q [R; 0] D, so J's singular values are those of R D.
  d->reported =
      Eigen::JacobiSVD<Matrix6, Eigen::NoQRPreconditioner>(R * d->D.asDiagonal()).singularValues();
  d->threshold = rcond * d->s[0];
  d->rank = 0;
  for (int i = 0; i < 6; ++i)
    if (d->s[i] > 0.0 && d->s[i] >= d->threshold) ++d->rank;
}

// Builds the rows of a solve from an observation. Returns kConverged when fine, else the error.
SolveStatus BuildProblem(const ModuleGeometry& g, const SolverOptions& o, const Observation& obs,
                         Problem* p, const char** message) {
  if (const char* problem = CheckObservation(g, obs, o.default_sigma_m)) {
    *message = problem;
    return SolveStatus::kInvalidInput;
  }
  const int n_b = static_cast<int>(g.lasers_b.size());  // lasers seen on screen A
  const int n_a = static_cast<int>(g.lasers_a.size());  // lasers seen on screen B
  int slot[2][kMaxLasersPerStation];
  for (auto& s : slot)
    for (int& v : s) v = -1;
  for (size_t i = 0; i < obs.spots.size(); ++i)
    slot[static_cast<int>(obs.spots[i].screen)][obs.spots[i].laser] = static_cast<int>(i);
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

// The step at *lin with damping lambda (0: Gauss-Newton), in the rank of the truncation rule:
// by Cholesky of the scaled normal equations (D = ColumnScale(lin.H)) when they provably have
// rank 6, else from the
// decomposition (then *decomposed = true and *dec holds it).
Vector6 ComputeStep(const Linearization& lin, const Vector6& D, double rcond, double lambda,
                    Decomposition* dec, bool* decomposed) {
  if (!*decomposed) {
    const Vector6 Dinv = D.cwiseInverse();
    const Matrix6 Hs = lin.H.cwiseProduct(Dinv * Dinv.transpose());
    const Vector6 gs = lin.g.cwiseProduct(Dinv);
    Ldlt f;
    // lambda_min(Hs) >= 1 / trace(Hs^-1) and lambda_max(Hs) <= trace(Hs) <= 6 (unit diagonal):
    // then every singular value of Js is >= rcond * s_max and nothing is truncated.
    if (f.Factor(Hs) && f.ProvesMinEigenvalue(6.0 * rcond * rcond)) {
      Vector6 xs;
      if (lambda > 0.0) {
        Matrix6 A = Hs;
        A.diagonal().array() += lambda;
        Ldlt fa;
        if (!fa.Factor(A)) return Vector6::Constant(NAN);
        fa.Solve(gs, &xs);
      } else {
        f.Solve(gs, &xs);
      }
      return xs.cwiseProduct(Dinv);
    }
    Decompose(lin, rcond, dec);
    *decomposed = true;
  }
  return dec->Step(lambda);
}

// Iterates from *P, where *lin has been evaluated (with the Jacobian). On return *lin is the
// linearisation at *P and *dec its decomposition (unless kDiverged).
SolveStatus IterateImpl(const Problem& prob, const SolverOptions& o, Vector6* P,
                        Linearization** current, Linearization** spare, Decomposition* dec,
                        int* iterations, const char** message, std::vector<Vector6>* trace) {
  Linearization* lin = *current;
  Linearization* trial = *spare;
  const bool lm = o.method == SolverOptions::Method::kLevenbergMarquardt;
  double lambda = lm ? o.lm_initial_lambda : 0.0;
  bool decomposed = false;  // *dec belongs to *lin
  for (int k = 0; k < o.max_iterations;) {
    const Vector6 dc = ColumnScale(lin->H);
    Vector6 step = ComputeStep(*lin, dc, o.rcond, lambda, dec, &decomposed);
    if (!step.allFinite()) {
      if (!decomposed) Decompose(*lin, o.rcond, dec);
      decomposed = true;
      step = dec->Step(lambda);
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
      decomposed = false;
      *P = next;
      if (trace) trace->push_back(*P);
      continue;
    }
    if (next.allFinite() && Evaluate(prob, next, true, trial) && trial->cost <= lin->cost) {
      std::swap(lin, trial);
      *current = lin;
      *spare = trial;
      decomposed = false;
      *P = next;
      if (trace) trace->push_back(*P);
      lambda = std::max(lambda * 0.1, 1e-15);
    } else {
      lambda *= 10.0;
      if (lambda > o.lm_max_lambda) {
        if (!decomposed) Decompose(*lin, o.rcond, dec);
        *message = "LM at its damping limit: no step decreases the cost";
        return SolveStatus::kStuck;
      }
    }
  }
  if (!decomposed) Decompose(*lin, o.rcond, dec);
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

// The standardised statistic of each spot of a converged solve (rule in solver.h): w[k] and the
// rank dof[k] of its 2x2 block of (I - Hat).
void SpotStatistics(const Problem& prob, const Linearization& lin, const Decomposition& dec,
                    double* w, int* dof) {
  const Vector6 Dinv = dec.D.cwiseInverse();
  const Matrix6 K = dec.KeptInverse();  // Hat = Js K Js^T
  for (int k = 0; k < prob.n_spots; ++k) {
    const Eigen::Matrix<double, 2, 6> Js = lin.J.block<2, 6>(2 * k, 0) * Dinv.asDiagonal();
    const Eigen::Matrix2d B = Eigen::Matrix2d::Identity() - Js * K * Js.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;
    es.computeDirect(0.5 * (B + B.transpose()));
    const Eigen::Vector2d rk = lin.r.segment<2>(2 * k);
    w[k] = 0.0;
    dof[k] = 0;
    for (int j = 0; j < 2; ++j) {
      const double lambda = es.eigenvalues()[j];
      if (!(lambda > kMinSpotRedundancy)) continue;
      const double e = es.eigenvectors().col(j).dot(rk);
      w[k] += e * e / lambda;
      ++dof[k];
    }
  }
}

}  // namespace

const char* CheckObservation(const ModuleGeometry& g, const Observation& obs,
                             double default_sigma_m, int* spot_index) {
  const int n_b = static_cast<int>(g.lasers_b.size());  // lasers seen on screen A
  const int n_a = static_cast<int>(g.lasers_a.size());  // lasers seen on screen B
  if (obs.spots.size() > static_cast<size_t>(n_a + n_b)) return "more spots than lasers";
  bool seen[2][kMaxLasersPerStation] = {};
  for (size_t i = 0; i < obs.spots.size(); ++i) {
    const Spot& s = obs.spots[i];
    if (spot_index) *spot_index = static_cast<int>(i);
    const int screen = static_cast<int>(s.screen);
    if (screen != 0 && screen != 1) return "spot with an unknown screen";
    if (s.laser < 0 || s.laser >= (screen == 0 ? n_b : n_a))
      return "spot with a laser index out of range";
    if (!s.uv_m.allFinite()) return "spot with a non-finite coordinate";
    if (!ObservedSigmaValid(s.sigma_m, default_sigma_m)) return "spot with a sigma out of range";
    if (seen[screen][s.laser]) return "two spots of the same laser on the same screen";
    seen[screen][s.laser] = true;
  }
  if (spot_index) *spot_index = -1;
  if (obs.range_m) {
    if (!g.distance_meter) return "a range but no distance meter in the geometry";
    if (!std::isfinite(*obs.range_m) || !(*obs.range_m > 0.0))
      return "non-finite or non-positive range";
    if (!ObservedSigmaValid(obs.range_sigma_m, default_sigma_m))
      return "a range sigma out of range";
  }
  return nullptr;
}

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
  } else if (!(gate_probability == 0.0 || (gate_probability > 0.0 && gate_probability < 1.0))) {
    m << "SolverOptions::gate_probability = " << gate_probability
      << ", must be in (0, 1) (or 0, which disables the consistency test)";
  } else if (!std::isfinite(lm_initial_lambda) || lm_initial_lambda <= 0.0) {
    m << "SolverOptions::lm_initial_lambda = " << lm_initial_lambda << ", must be finite and > 0";
  } else if (!std::isfinite(lm_max_lambda) || !(lm_max_lambda > lm_initial_lambda)) {
    m << "SolverOptions::lm_max_lambda = " << lm_max_lambda
      << ", must be finite and > lm_initial_lambda (" << lm_initial_lambda << ")";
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
    case SolveStatus::kUnresolvedOutlier:
      return "UNRESOLVED_OUTLIER";
    case SolveStatus::kStuck:
      return "STUCK";
  }
  return "UNKNOWN";
}

std::string SolveSummary::BriefReport() const {
  std::ostringstream m;
  m << "displacement solve: " << ToString(status) << " (" << message << "), iterations "
    << iterations << ", cost " << initial_cost << " -> " << final_cost << ", residual rms "
    << residual_rms << " m, rank " << rank << "/6, spots used " << spots_used << ", rejected "
    << spots_rejected;
  if (!rejected_spot_indices.empty()) {
    m << " [";
    for (size_t i = 0; i < rejected_spot_indices.size(); ++i)
      m << (i ? " " : "") << rejected_spot_indices[i];
    m << "]";
  }
  if (tested)
    m << ", test " << test_statistic << " vs " << test_threshold << " (" << redundancy << " dof)";
  else
    m << ", untested (redundancy " << redundancy << ")";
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
  if (options_.gate_probability > 0.0)
    for (int dof = 1; dof <= kMaxRows; ++dof)
      quantile_[dof] = ChiSquareQuantile(options_.gate_probability, dof);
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
  if (!start.allFinite()) {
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
  SolveStatus status =
      Iterate(prob, options_, &P, &lin, &trial, &dec, &summary.iterations, &summary.message, trace);
  if (status == SolveStatus::kDiverged) {
    summary.status = status;
    return summary;
  }
  // The consistency test, and outliers located where they can be (rule in solver.h).
  Vector6 all_spots_estimate = P;
  std::optional<Linearization> all_spots_lin;  // kept only when a frame fails its test
  std::optional<Decomposition> all_spots_dec;
  bool removed = false;
  while (IsUsable(status) && options_.gate_probability > 0.0) {
    summary.redundancy = lin.rows - dec.rank;
    summary.test_statistic = 2.0 * lin.cost;
    summary.tested = summary.redundancy > 0;
    if (!summary.tested) {
      summary.test_threshold = 0.0;
      if (removed) {
        status = SolveStatus::kUnresolvedOutlier;
        summary.message = "the subset left without the outlier has no redundancy to check it";
      } else {
        summary.message = "step below tolerance; no redundancy: consistency not tested";
      }
      break;
    }
    summary.test_threshold = quantile_[summary.redundancy];
    if (summary.test_statistic <= summary.test_threshold) {
      if (removed) summary.message = "solved without the rejected spots: the rest pass the test";
      break;
    }
    if (!removed) {
      all_spots_estimate = P;
      all_spots_lin.emplace(lin);
      all_spots_dec.emplace(dec);
    }
    double w[kMaxSpots];
    int dof[kMaxSpots];
    SpotStatistics(prob, lin, dec, w, dof);
    int candidate = -1, n_candidates = 0, best = -1;
    summary.untestable_spots = 0;
    for (int k = 0; k < prob.n_spots; ++k) {
      if (dof[k] == 0) {
        ++summary.untestable_spots;
        continue;
      }
      if (best < 0 || w[k] > w[best]) best = k;
      const int rest = summary.redundancy - dof[k];
      if (rest > 0 && summary.test_statistic - w[k] <= quantile_[rest]) {
        candidate = k;
        ++n_candidates;
      }
    }
    bool tied = false;
    if (n_candidates == 1) {
      for (int k = 0; k < prob.n_spots; ++k)
        if (k != candidate && dof[k] > 0 && w[k] >= (1.0 - kTieTolerance) * w[candidate])
          tied = true;
    }
    if (n_candidates != 1 || tied || candidate != best) {
      status = SolveStatus::kUnresolvedOutlier;
      summary.message = n_candidates == 0
                            ? "inconsistent frame: no single spot explains it"
                            : "inconsistent frame: the outlier cannot be located (tied candidates)";
      break;
    }
    summary.rejected_spot_indices.push_back(prob.spot_index[candidate]);
    prob.RemoveSpot(candidate);
    removed = true;
    if (prob.n_spots == 0 && !prob.has_range) {
      status = SolveStatus::kUnresolvedOutlier;
      summary.message = "no spot left after removing the outlier";
      break;
    }
    if (!Evaluate(prob, P, true, &lin)) {
      status = SolveStatus::kUnresolvedOutlier;
      summary.message = "a beam misses its screen after removing the outlier";
      break;
    }
    status = Iterate(prob, options_, &P, &lin, &trial, &dec, &summary.iterations, &summary.message,
                     trace);
    if (status == SolveStatus::kDiverged) {
      status = SolveStatus::kUnresolvedOutlier;
      summary.message = "the subset without the outlier diverged";
      break;
    }
  }
  if (removed && !IsUsable(status)) {
    // Report the all-spot solution (for diagnosis), and the spots it used.
    if (status != SolveStatus::kUnresolvedOutlier) {
      summary.message = "the subset without the outlier did not converge";
      status = SolveStatus::kUnresolvedOutlier;
    }
    P = all_spots_estimate;
    lin = *all_spots_lin;
    dec = *all_spots_dec;
    summary.rejected_spot_indices.clear();
    const char* unused = "";
    BuildProblem(geometry_, options_, obs, &prob, &unused);
    summary.redundancy = lin.rows - dec.rank;
    summary.test_statistic = 2.0 * lin.cost;
    summary.tested = summary.redundancy > 0;
    summary.test_threshold = summary.tested ? quantile_[summary.redundancy] : 0.0;
  }
  summary.status = status;
  *estimate = P;
  summary.final_cost = lin.cost;
  double ss = 0.0;
  for (int k = 0; k < prob.n_spots; ++k)
    ss += lin.r.segment<2>(2 * k).squaredNorm() / (prob.inv_sigma[k] * prob.inv_sigma[k]);
  summary.residual_rms = prob.n_spots > 0 ? std::sqrt(ss / (2.0 * prob.n_spots)) : 0.0;
  if (summary.tested && IsUsable(status)) {
    // Say which used spots the test cannot see (no redundancy): errors there pass unnoticed.
    double w[kMaxSpots];
    int dof[kMaxSpots];
    SpotStatistics(prob, lin, dec, w, dof);
    summary.untestable_spots = 0;
    for (int k = 0; k < prob.n_spots; ++k)
      if (dof[k] == 0) ++summary.untestable_spots;
  }
  summary.singular_values = dec.reported;
  summary.rank = dec.rank;
  if (!summary.tested) summary.redundancy = std::max(0, lin.rows - dec.rank);
  summary.covariance = dec.Covariance();
  summary.spots_used = prob.n_spots;
  summary.spots_rejected = static_cast<int>(summary.rejected_spot_indices.size());
  return summary;
}

bool CovarianceAt(const ModuleGeometry& geometry, const SolverOptions& options,
                  const Observation& obs, const Vector6& P, Matrix6* covariance,
                  Vector6* singular_values, int* rank) {
  if (!P.allFinite()) return false;
  Problem prob;
  const char* message = "";
  if (BuildProblem(geometry, options, obs, &prob, &message) != SolveStatus::kConverged)
    return false;
  Linearization lin;
  if (!Evaluate(prob, P, true, &lin)) return false;
  Decomposition dec;
  Decompose(lin, options.rcond, &dec);
  if (covariance) *covariance = dec.Covariance();
  if (singular_values) *singular_values = dec.reported;
  if (rank) *rank = dec.rank;
  return true;
}

}  // namespace civnav::displacement
