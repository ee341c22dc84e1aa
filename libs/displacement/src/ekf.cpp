#include "civnav/displacement/ekf.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>
#include <stdexcept>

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
  } else if (!std::isfinite(gate_chi2)) {
    m << "EkfOptions::gate_chi2 = " << gate_chi2
      << ", must be finite (> 0 enables the gate, <= 0 disables it)";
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

DisplacementEkf::UpdateSummary DisplacementEkf::Update(const Observation& obs, int64_t utime) {
  UpdateSummary out;
  // Validate before touching the state.
  for (const Spot& s : obs.spots) {
    const int screen = static_cast<int>(s.screen);
    if (screen != 0 && screen != 1) return out;
    const size_t n = screen == 0 ? geometry_.lasers_b.size() : geometry_.lasers_a.size();
    if (s.laser < 0 || static_cast<size_t>(s.laser) >= n) return out;
    if (!s.uv_m.allFinite() || !ObservedSigmaValid(s.sigma_m, options_.default_sigma_m)) return out;
  }
  if (obs.range_m && (!geometry_.distance_meter || !std::isfinite(*obs.range_m) ||
                      !ObservedSigmaValid(obs.range_sigma_m, options_.default_sigma_m)))
    return out;
  if (obs.spots.size() > static_cast<size_t>(2 * kMaxLasersPerStation)) return out;
  if (!initialized_) {
    Vector6 x0 = Vector6::Zero();
    x0[kZ] = geometry_.nominal_distance_m;
    Initialize(x0, options_.initial_sigma.cwiseAbs2().asDiagonal().toDenseMatrix(), utime);
  }
  if (utime < utime_) return out;

  // Predict: identity model, random-walk noise.
  const double dt = static_cast<double>(utime - utime_) * 1e-6;
  P_.diagonal() += options_.process_noise_density * dt;
  utime_ = utime;

  // Linearise at the prediction; gate each spot on its own innovation.
  internal::PoseFrame f;
  internal::MakePoseFrame(x_, &f);
  using RowsMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxRows, 6>;
  using RowsVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
  Eigen::Matrix<double, kMaxRows, 6> H;
  Eigen::Matrix<double, kMaxRows, 1> y, rvar;
  int m = 0;
  for (const Spot& s : obs.spots) {
    const Laser& l =
        s.screen == Screen::kA ? geometry_.lasers_b[s.laser] : geometry_.lasers_a[s.laser];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J;
    const bool ok =
        s.screen == Screen::kA
            ? internal::BeamOnScreenA(f, l.origin_m, l.direction, &uv, &J)
            : internal::BeamOnScreenB(f, l.origin_m, l.direction, &uv, nullptr, &J, nullptr);
    if (!ok) {
      ++out.spots_rejected;
      continue;
    }
    const double sigma = s.sigma_m > 0.0 ? s.sigma_m : options_.default_sigma_m;
    const Eigen::Vector2d yi = s.uv_m - uv;
    if (options_.gate_chi2 > 0.0) {
      Eigen::Matrix2d Si = J * P_ * J.transpose();
      Si.diagonal().array() += sigma * sigma;
      const double d2 = yi.dot(Si.ldlt().solve(yi));
      if (!(d2 <= options_.gate_chi2)) {
        ++out.spots_rejected;
        continue;
      }
    }
    H.block<2, 6>(m, 0) = J;
    y.segment<2>(m) = yi;
    rvar.segment<2>(m).setConstant(sigma * sigma);
    m += 2;
    ++out.spots_used;
  }
  if (obs.range_m) {
    double s = 0.0;
    Eigen::Matrix<double, 2, 6> Juv;
    Eigen::Matrix<double, 1, 6> Js;
    if (internal::BeamOnScreenB(f, geometry_.distance_meter->origin_m,
                                geometry_.distance_meter->direction, nullptr, &s, &Juv, &Js)) {
      const double sigma = obs.range_sigma_m > 0.0 ? obs.range_sigma_m : options_.default_sigma_m;
      H.row(m) = Js;
      y[m] = *obs.range_m - s;
      rvar[m] = sigma * sigma;
      ++m;
    }
  }
  out.dof = m;
  if (m == 0) return out;

  const RowsMatrix Hm = H.topRows(m);
  const RowsVector ym = y.head(m);
  Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxRows> PHt = P_ * Hm.transpose();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows> S = Hm * PHt;
  S.diagonal() += rvar.head(m);
  Eigen::LLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>> llt(S);
  if (llt.info() != Eigen::Success) {
    out.dof = 0;
    return out;
  }
  // K = P H^T S^-1, computed as (S^-1 H P)^T.
  const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxRows> K =
      llt.solve(PHt.transpose()).transpose();
  const RowsVector Sinv_y = llt.solve(ym);
  out.nis = ym.dot(Sinv_y);
  const Vector6 dx = K * ym;
  if (!dx.allFinite()) {
    out.dof = 0;
    return out;
  }
  const Matrix6 IKH = Matrix6::Identity() - K * Hm;
  Matrix6 Pn = IKH * P_ * IKH.transpose();
  Pn.noalias() += K * rvar.head(m).asDiagonal() * K.transpose();
  if (!Pn.allFinite() || !std::isfinite(out.nis)) {  // commit only a finite state
    out.dof = 0;
    return out;
  }
  x_ += dx;
  P_ = 0.5 * (Pn + Pn.transpose());
  out.accepted = true;
  return out;
}

}  // namespace civnav::displacement
