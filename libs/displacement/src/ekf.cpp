#include "civnav/displacement/ekf.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "civnav/core/chi2.h"
#include "civnav/displacement/solver.h"
#include "kinematics_internal.h"

namespace civnav::displacement {

bool EkfOptions::IsValid(std::string* error) const {
  std::ostringstream m;
  if (!process_noise_density.allFinite() || (process_noise_density.array() < 0.0).any()) {
    m << "EkfOptions::process_noise_density = [" << process_noise_density.transpose()
      << "], must be finite and >= 0";
  } else if (!initial_sigma.allFinite() || (initial_sigma.array() <= 0.0).any()) {
    m << "EkfOptions::initial_sigma = [" << initial_sigma.transpose()
      << "], must be finite and > 0";
  } else if (!SigmaInRange(default_sigma_m)) {
    m << "EkfOptions::default_sigma_m = " << default_sigma_m << ", must be in [" << kMinSigmaM
      << ", " << kMaxSigmaM << "]";
  } else if (!(gate_probability == 0.0 || (gate_probability > 0.0 && gate_probability < 1.0))) {
    m << "EkfOptions::gate_probability = " << gate_probability
      << ", must be in (0, 1) (or 0, which disables the innovation test)";
  } else {
    return true;
  }
  if (error) *error = m.str();
  return false;
}

DisplacementEkf::DisplacementEkf(ModuleGeometry geometry, EkfOptions options)
    : geometry_(std::move(geometry)), options_(options) {
  std::string error;
  if (!geometry_.IsValid(&error))
    throw std::invalid_argument("displacement::DisplacementEkf: invalid geometry: " + error);
  if (!options_.IsValid(&error))
    throw std::invalid_argument("displacement::DisplacementEkf: invalid options: " + error);
  if (options_.gate_probability > 0.0)
    for (int dof = 1; dof <= kMaxRows; ++dof)
      quantile_[dof] = ChiSquareQuantile(options_.gate_probability, dof);
}

const char* ToString(DisplacementEkf::UpdateStatus status) {
  using S = DisplacementEkf::UpdateStatus;
  switch (status) {
    case S::kUpdated:
      return "UPDATED";
    case S::kUpdatedWithoutOutlier:
      return "UPDATED_WITHOUT_OUTLIER";
    case S::kUnresolvedOutlier:
      return "UNRESOLVED_OUTLIER";
    case S::kNoMeasurement:
      return "NO_MEASUREMENT";
    case S::kInvalidInput:
      return "INVALID_INPUT";
    case S::kBackwards:
      return "BACKWARDS";
    case S::kNumericalFailure:
      return "NUMERICAL_FAILURE";
  }
  return "UNKNOWN";
}

void DisplacementEkf::Initialize(const Vector6& x0, const Matrix6& P0, int64_t utime) {
  if (!x0.allFinite() || !P0.allFinite())
    throw std::invalid_argument("displacement::DisplacementEkf::Initialize: non-finite x0 or P0");
  if (!P0.isApprox(P0.transpose(), 1e-9))
    throw std::invalid_argument("displacement::DisplacementEkf::Initialize: P0 not symmetric");
  Eigen::SelfAdjointEigenSolver<Matrix6> eig(P0, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, eig.eigenvalues().maxCoeff()))
    throw std::invalid_argument(
        "displacement::DisplacementEkf::Initialize: P0 not positive semi-definite");
  x_ = x0;
  P_ = 0.5 * (P0 + P0.transpose());
  utime_ = utime;
  initialized_ = true;
}

namespace {

using RowsMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxRows, 6>;
using RowsVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
using SquareMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;

// The linearised rows of one update; spot k owns rows 2k, 2k+1, the range (if any) the last row.
struct Rows {
  int m = 0;
  int n_spots = 0;
  int spot_index[2 * kMaxLasersPerStation];
  Eigen::Matrix<double, kMaxRows, 6> H;
  Eigen::Matrix<double, kMaxRows, 1> y, rvar;

  void RemoveSpot(int k) {
    const int from = 2 * k + 2, len = m - from;
    H.middleRows(2 * k, len) = H.middleRows(from, len).eval();
    y.segment(2 * k, len) = y.segment(from, len).eval();
    rvar.segment(2 * k, len) = rvar.segment(from, len).eval();
    for (int i = k; i + 1 < n_spots; ++i) spot_index[i] = spot_index[i + 1];
    --n_spots;
    m -= 2;
  }
};

// S = H P H^T + R of the rows and its Cholesky factor; false when S is not positive definite.
bool Innovation(const Rows& rows, const Matrix6& P, Eigen::LLT<SquareMatrix>* llt) {
  const RowsMatrix Hm = rows.H.topRows(rows.m);
  SquareMatrix S = Hm * P * Hm.transpose();
  S.diagonal() += rows.rvar.head(rows.m);
  llt->compute(S);
  return llt->info() == Eigen::Success;
}

}  // namespace

DisplacementEkf::UpdateSummary DisplacementEkf::Update(const Observation& obs, int64_t utime) {
  UpdateSummary out;
  // Validate before touching the state.
  if (const char* problem = CheckObservation(geometry_, obs, options_.default_sigma_m)) {
    out.status = UpdateStatus::kInvalidInput;
    out.message = problem;
    return out;
  }
  if (!initialized_) {
    Vector6 x0 = Vector6::Zero();
    x0[kZ] = geometry_.nominal_distance_m;
    Initialize(x0, options_.initial_sigma.cwiseAbs2().asDiagonal().toDenseMatrix(), utime);
  }
  if (utime < utime_) {
    out.status = UpdateStatus::kBackwards;
    out.message = "utime earlier than the filter's";
    return out;
  }

  // Predict: identity model, random-walk noise.
  const double dt = static_cast<double>(utime - utime_) * 1e-6;
  P_.diagonal() += options_.process_noise_density * dt;
  utime_ = utime;

  // Linearise at the prediction.
  internal::PoseFrame f;
  internal::MakePoseFrame(x_, &f);
  Rows rows;
  for (size_t i = 0; i < obs.spots.size(); ++i) {
    const Spot& s = obs.spots[i];
    const Laser& l =
        s.screen == Screen::kA ? geometry_.lasers_b[s.laser] : geometry_.lasers_a[s.laser];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J;
    const bool ok =
        s.screen == Screen::kA
            ? internal::BeamOnScreenA(f, l.origin_m, l.direction, &uv, &J)
            : internal::BeamOnScreenB(f, l.origin_m, l.direction, &uv, nullptr, &J, nullptr);
    if (!ok) {
      ++out.spots_missed;
      continue;
    }
    const double sigma = s.sigma_m > 0.0 ? s.sigma_m : options_.default_sigma_m;
    rows.H.block<2, 6>(rows.m, 0) = J;
    rows.y.segment<2>(rows.m) = s.uv_m - uv;
    rows.rvar.segment<2>(rows.m).setConstant(sigma * sigma);
    rows.spot_index[rows.n_spots++] = static_cast<int>(i);
    rows.m += 2;
  }
  if (obs.range_m) {
    double s = 0.0;
    Eigen::Matrix<double, 2, 6> Juv;
    Eigen::Matrix<double, 1, 6> Js;
    if (internal::BeamOnScreenB(f, geometry_.distance_meter->origin_m,
                                geometry_.distance_meter->direction, nullptr, &s, &Juv, &Js)) {
      const double sigma = obs.range_sigma_m > 0.0 ? obs.range_sigma_m : options_.default_sigma_m;
      rows.H.row(rows.m) = Js;
      rows.y[rows.m] = *obs.range_m - s;
      rows.rvar[rows.m] = sigma * sigma;
      ++rows.m;
    }
  }
  if (rows.m == 0) {
    out.status = UpdateStatus::kNoMeasurement;
    out.message = "no spot meets its screen at the prediction";
    return out;
  }

  Eigen::LLT<SquareMatrix> llt;
  if (!Innovation(rows, P_, &llt)) {
    out.status = UpdateStatus::kNumericalFailure;
    out.message = "innovation covariance not positive definite";
    return out;
  }
  RowsVector a = llt.solve(rows.y.head(rows.m));
  double nis = rows.y.head(rows.m).dot(a);
  out.test_statistic = nis;
  out.status = UpdateStatus::kUpdated;
  out.message = "updated";
  if (options_.gate_probability > 0.0) {
    out.tested = true;
    out.test_threshold = quantile_[rows.m];
    if (!(nis <= out.test_threshold)) {
      // Locate the outlier: w_k = a_k^T [(S^-1)_kk]^-1 a_k, and NIS without spot k = nis - w_k.
      const SquareMatrix Sinv = llt.solve(SquareMatrix::Identity(rows.m, rows.m));
      double w[2 * kMaxLasersPerStation];
      int candidate = -1, n_candidates = 0, best = -1;
      const int rest = rows.m - 2;
      for (int k = 0; k < rows.n_spots; ++k) {
        const Eigen::Matrix2d B = Sinv.block<2, 2>(2 * k, 2 * k);
        const Eigen::Vector2d ak = a.segment<2>(2 * k);
        w[k] = ak.dot(B.ldlt().solve(ak));
        if (best < 0 || w[k] > w[best]) best = k;
        if (rest > 0 && nis - w[k] <= quantile_[rest]) {
          candidate = k;
          ++n_candidates;
        }
      }
      bool tied = false;
      if (n_candidates == 1)
        for (int k = 0; k < rows.n_spots; ++k)
          if (k != candidate && w[k] >= (1.0 - kTieTolerance) * w[candidate]) tied = true;
      if (n_candidates != 1 || tied || candidate != best) {
        out.status = UpdateStatus::kUnresolvedOutlier;
        out.message = n_candidates == 0
                          ? "inconsistent innovation: no single spot explains it"
                          : "inconsistent innovation: the outlier cannot be located (tied)";
        return out;
      }
      out.rejected_spot_indices.push_back(rows.spot_index[candidate]);
      rows.RemoveSpot(candidate);
      if (!Innovation(rows, P_, &llt)) {
        out.status = UpdateStatus::kNumericalFailure;
        out.message = "innovation covariance not positive definite";
        out.rejected_spot_indices.clear();
        return out;
      }
      a = llt.solve(rows.y.head(rows.m));
      nis = rows.y.head(rows.m).dot(a);
      if (!(nis <= quantile_[rows.m])) {  // the linearised test above is exact: a safeguard
        out.status = UpdateStatus::kUnresolvedOutlier;
        out.message = "inconsistent innovation: the rows without the outlier fail the test";
        out.rejected_spot_indices.clear();
        return out;
      }
      out.status = UpdateStatus::kUpdatedWithoutOutlier;
      out.message = "updated without the rejected spot: the rest pass the test";
    }
  }
  const int m = rows.m;
  const RowsMatrix Hm = rows.H.topRows(m);
  const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxRows> PHt = P_ * Hm.transpose();
  // K = P H^T S^-1, computed as (S^-1 H P)^T.
  const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxRows> K =
      llt.solve(PHt.transpose()).transpose();
  const Vector6 dx = K * rows.y.head(m);
  const Matrix6 IKH = Matrix6::Identity() - K * Hm;
  Matrix6 Pn = IKH * P_ * IKH.transpose();
  Pn.noalias() += K * rows.rvar.head(m).asDiagonal() * K.transpose();
  if (!dx.allFinite() || !Pn.allFinite() || !std::isfinite(nis)) {  // commit only a finite state
    out.status = UpdateStatus::kNumericalFailure;
    out.message = "non-finite update";
    out.rejected_spot_indices.clear();
    return out;
  }
  x_ += dx;
  P_ = 0.5 * (Pn + Pn.transpose());
  out.accepted = true;
  out.nis = nis;
  out.dof = m;
  out.spots_used = rows.n_spots;
  out.spots_rejected = static_cast<int>(out.rejected_spot_indices.size());
  return out;
}

}  // namespace civnav::displacement
