// A seeded Monte-Carlo of the solver's and the EKF's consistency test and outlier handling, shared
// by bench/displacement/outlier_montecarlo.cpp (the measured table in docs/displacement.md) and
// tests/displacement/outlier_test.cpp (the same run, fewer frames, with assertions).
//
// Spots are made here with the kinematics directly (PredictAll), not by civnav-sim: the truth is a
// pose drawn around the paper's (x, y +-5 cm, angles +-2 mrad, z at the nominal distance), the
// noise is uniform on +-1 mm per coordinate (sigma = 0.577 mm, given to the solver as the spots'
// sigma). An outlier frame has one coordinate of one spot (both drawn uniformly) moved by
// 10..50 mm with a random sign.
//
// "Bad" estimate: the error on the directions the measurements determine exceeds the 99.9%
// chi-square bound of its own covariance. With parallel beams z is determined only by the prior,
// so the error is conditioned on z: e_c = e_r - C_rz C_zz^-1 e_z over r = (x y theta phi psi),
// against C_rr - C_rz C_zz^-1 C_zr, with ChiSquareQuantile(0.999, 5).
#pragma once

#include <cmath>

#include <random>

#include <Eigen/Cholesky>

#include "civnav/core/chi2.h"
#include "civnav/displacement/ekf.h"
#include "civnav/displacement/solver.h"

namespace civnav::displacement::montecarlo {

enum class Layout { kPaper, kThreePerStation };

inline const char* Name(Layout layout) {
  return layout == Layout::kPaper ? "paper (2+2 lasers)" : "3+3 lasers";
}

inline ModuleGeometry MakeGeometry(Layout layout) {
  ModuleGeometry g = ModuleGeometry::Paper();
  if (layout == Layout::kThreePerStation) {
    g.lasers_a.push_back(Laser{{0.3, 0.8, 0}, {0, 0, 1}});
    g.lasers_b.push_back(Laser{{-0.3, 0.8, 0}, {0, 0, -1}});
  }
  return g;
}

constexpr double kNoiseHalfWidth = 0.001;  // uniform +-1 mm
inline double NoiseSigma() { return kNoiseHalfWidth / std::sqrt(3.0); }

// Conditioned-on-z NEES of an estimate (rule above).
inline double DeterminedNees(const Vector6& error, const Matrix6& C) {
  const int r[5] = {kX, kY, kTheta, kPhi, kPsi};
  Eigen::Matrix<double, 5, 5> Crr;
  Eigen::Matrix<double, 5, 1> Crz, er;
  for (int i = 0; i < 5; ++i) {
    er[i] = error[r[i]];
    Crz[i] = C(r[i], kZ);
    for (int j = 0; j < 5; ++j) Crr(i, j) = C(r[i], r[j]);
  }
  const Eigen::Matrix<double, 5, 1> ec = er - Crz * (error[kZ] / C(kZ, kZ));
  const Eigen::Matrix<double, 5, 5> Cc = Crr - Crz * Crz.transpose() / C(kZ, kZ);
  return ec.dot(Cc.ldlt().solve(ec));
}

struct Counts {
  int frames = 0;
  int flagged = 0;     // clean frames: not usable, or a spot rejected (false alarm)
  int usable = 0;      // reported usable (solver: IsUsable; EKF: accepted)
  int resolved = 0;    // usable with exactly the bad spot rejected (outlier frames)
  int wrong_spot = 0;  // usable with some other spot rejected
  int missed = 0;      // usable with nothing rejected (outlier frames)
  int unresolved = 0;  // kUnresolvedOutlier
  int other = 0;       // any other non-usable status
  int bad = 0;         // usable, and the determined-direction NEES beyond the 99.9% bound
};

struct Frame {
  Vector6 truth;
  Observation obs;
  int bad_spot = -1;  // index into obs.spots, -1 for a clean frame
};

enum class Noise { kUniform, kGaussian };  // same sigma; Gaussian checks the test's size

class Generator {
 public:
  Generator(const ModuleGeometry& g, unsigned seed, Noise noise = Noise::kUniform)
      : g_(g), rng_(seed), noise_(noise) {}

  // An outlier frame moves one coordinate by a size uniform in [lo, hi] metres.
  Frame Make(bool outlier, double lo = 0.010, double hi = 0.050) {
    std::uniform_real_distribution<double> dt(-0.05, 0.05), da(-0.002, 0.002);
    std::uniform_real_distribution<double> noise(-kNoiseHalfWidth, kNoiseHalfWidth);
    std::uniform_real_distribution<double> size(lo, hi);
    Frame f;
    f.truth << 0.1 + dt(rng_), 1.02 + dt(rng_), g_.nominal_distance_m, 0.001 + da(rng_),
        0.002 + da(rng_), 0.003 + da(rng_);
    f.obs = PredictAll(g_, f.truth, NoiseSigma());
    std::normal_distribution<double> gauss(0.0, NoiseSigma());
    auto draw = [&] { return noise_ == Noise::kUniform ? noise(rng_) : gauss(rng_); };
    for (Spot& s : f.obs.spots) {
      const double u = draw();
      s.uv_m += Eigen::Vector2d(u, draw());
    }
    if (outlier) {
      std::uniform_int_distribution<int> spot(0, static_cast<int>(f.obs.spots.size()) - 1);
      std::uniform_int_distribution<int> coord(0, 1), sign(0, 1);
      f.bad_spot = spot(rng_);
      f.obs.spots[f.bad_spot].uv_m[coord(rng_)] += (sign(rng_) ? 1.0 : -1.0) * size(rng_);
    }
    return f;
  }

  std::mt19937& rng() { return rng_; }

 private:
  ModuleGeometry g_;
  std::mt19937 rng_;
  Noise noise_;
};

inline void Classify(const Frame& f, bool usable, bool unresolved, const std::vector<int>& rejected,
                     const Vector6& estimate, const Matrix6& covariance, double bound, Counts* c) {
  ++c->frames;
  if (f.bad_spot < 0 && (!usable || !rejected.empty())) ++c->flagged;
  if (!usable) {
    ++(unresolved ? c->unresolved : c->other);
    return;
  }
  ++c->usable;
  if (f.bad_spot >= 0) {
    if (rejected.empty())
      ++c->missed;
    else if (rejected.size() == 1 && rejected[0] == f.bad_spot)
      ++c->resolved;
    else
      ++c->wrong_spot;
  }
  if (DeterminedNees(estimate - f.truth, covariance) > bound) ++c->bad;
}

// Single-frame solves from the paper's start.
inline Counts RunSolver(Layout layout, bool outliers, int frames, unsigned seed,
                        Noise noise = Noise::kUniform, double lo = 0.010, double hi = 0.050) {
  const ModuleGeometry g = MakeGeometry(layout);
  const Solver solver(g, SolverOptions{});
  Generator gen(g, seed, noise);
  const double bound = ChiSquareQuantile(0.999, 5);
  Vector6 start;
  start << 0, 0, g.nominal_distance_m, 0, 0, 0;
  Counts c;
  for (int i = 0; i < frames; ++i) {
    const Frame f = gen.Make(outliers, lo, hi);
    Vector6 est;
    const SolveSummary s = solver.Solve(f.obs, start, &est);
    Classify(f, IsUsable(s.status), s.status == SolveStatus::kUnresolvedOutlier,
             s.rejected_spot_indices, est, s.covariance, bound, &c);
  }
  return c;
}

// One EKF update per frame, from a prior drawn consistently: the filter starts at
// truth + e, e ~ N(0, P0), P0 = the covariance of a clean frame's solve at the truth (rcond rule),
// and takes the frame at dt = 0.
inline Counts RunEkf(Layout layout, bool outliers, int frames, unsigned seed,
                     Noise noise = Noise::kUniform, double lo = 0.010, double hi = 0.050) {
  const ModuleGeometry g = MakeGeometry(layout);
  Generator gen(g, seed, noise);
  const double bound = ChiSquareQuantile(0.999, 5);
  std::normal_distribution<double> n01(0.0, 1.0);
  Counts c;
  for (int i = 0; i < frames; ++i) {
    const Frame f = gen.Make(outliers, lo, hi);
    Matrix6 P0;
    CovarianceAt(g, SolverOptions{}, PredictAll(g, f.truth, NoiseSigma()), f.truth, &P0, nullptr,
                 nullptr);
    const Matrix6 L = Eigen::LLT<Matrix6>(P0).matrixL();
    Vector6 z;
    for (int k = 0; k < 6; ++k) z[k] = n01(gen.rng());
    DisplacementEkf ekf(g, EkfOptions{});
    ekf.Initialize(f.truth + L * z, P0, 0);
    const DisplacementEkf::UpdateSummary u = ekf.Update(f.obs, 0);
    Classify(f, u.accepted, u.status == DisplacementEkf::UpdateStatus::kUnresolvedOutlier,
             u.rejected_spot_indices, ekf.state(), ekf.covariance(), bound, &c);
  }
  return c;
}

}  // namespace civnav::displacement::montecarlo
