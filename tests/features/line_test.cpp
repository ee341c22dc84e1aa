#include "civnav/features/line.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>

#include "civnav/core/chi2.h"
#include "civnav/features/noise.h"

namespace civnav::features {
namespace {

// A wall x cos(a) + z sin(a) = rho seen by a structured-light model from the camera centre at
// the origin: 200 columns between two points, r(k) = z^2 / 60 (f = 600 px, baseline 0.1 m).
struct Wall {
  Eigen::Vector2d p0{-0.4, 1.6}, p1{0.5, 2.3};
  int n = 200;
  double sigma_px = 0.1;
  std::vector<Eigen::Vector2d> truth() const {
    std::vector<Eigen::Vector2d> t;
    for (int i = 0; i < n; ++i) t.push_back(p0 + (p1 - p0) * i / (n - 1.0));
    return t;
  }
};

void Sample(const Wall& w, std::mt19937* rng, std::vector<Eigen::Vector2d>* pts,
            std::vector<Eigen::Matrix2d>* covs) {
  const NoiseModel m = NoiseModel::StructuredLight(w.sigma_px, Eigen::Vector2d::Zero());
  std::normal_distribution<double> g(0, 1);
  pts->clear();
  covs->clear();
  for (const Eigen::Vector2d& t : w.truth()) {
    ProfilePoint p;
    p.x_m = t.x();
    p.z_m = t.y();
    p.resolution_m = t.y() * t.y() / 60.0;
    const Eigen::Vector2d ray = t.normalized();
    pts->push_back(t + m.Sigma(p) * g(*rng) * ray);
    covs->push_back(m.Covariance(p));
  }
}

TEST(FitLine, ExactPointsGiveTheLine) {
  const Wall w;
  const std::vector<Eigen::Vector2d> pts = w.truth();
  std::vector<Eigen::Matrix2d> covs(pts.size(), Eigen::Matrix2d::Identity() * 1e-6);
  const Line l = FitLine(pts, covs);
  for (const Eigen::Vector2d& p : pts) EXPECT_NEAR(l.Distance(p), 0.0, 1e-12);
  EXPECT_GE(l.rho_m, 0.0);
  EXPECT_NEAR(l.chi2, 0.0, 1e-12);
}

// The structure-of-arrays form (the extractor's) is the same computation: the same line to the
// bit; a looser stop moves it by less than its own standard deviations allow.
TEST(FitLine, ArraysFormMatchesPointsFormAndLooserStopStaysClose) {
  std::mt19937 rng(11);
  std::vector<Eigen::Vector2d> pts;
  std::vector<Eigen::Matrix2d> covs;
  std::vector<double> x, z, cxx, cxz, czz;
  Sample(Wall(), &rng, &pts, &covs);
  for (size_t i = 0; i < pts.size(); ++i) {
    x.push_back(pts[i].x());
    z.push_back(pts[i].y());
    cxx.push_back(covs[i](0, 0));
    cxz.push_back(covs[i](0, 1));
    czz.push_back(covs[i](1, 1));
  }
  Line start = FitLine(pts, covs);
  start.alpha_rad += 0.3 * std::sqrt(start.covariance(0, 0));  // a trial line's offset
  const Line a = FitLineFrom(start, pts.data(), covs.data(), pts.size());
  const Line b =
      FitLineFrom(start, x.data(), z.data(), cxx.data(), cxz.data(), czz.data(), x.size());
  EXPECT_EQ(a.alpha_rad, b.alpha_rad);
  EXPECT_EQ(a.rho_m, b.rho_m);
  EXPECT_EQ(a.chi2, b.chi2);
  EXPECT_TRUE(a.covariance == b.covariance);
  const Line c =
      FitLineFrom(start, x.data(), z.data(), cxx.data(), cxz.data(), czz.data(), x.size(), 0.3);
  EXPECT_LT(std::abs(c.alpha_rad - a.alpha_rad), 0.3 * std::sqrt(a.covariance(0, 0)));
  EXPECT_LT(std::abs(c.rho_m - a.rho_m), 0.3 * std::sqrt(a.covariance(1, 1)));
  EXPECT_NEAR(c.covariance(0, 0), a.covariance(0, 0), 0.05 * a.covariance(0, 0));
}

// Intersect with the normals given is Intersect.
TEST(Intersect, GivenNormalsGiveTheSameCorner) {
  auto line = [](double alpha, double rho) {
    Line l;
    l.alpha_rad = alpha;
    l.rho_m = rho;
    return l;
  };
  const Line l1 = line(0.4, 2.0), l2 = line(2.1, 1.5);
  Eigen::Vector2d p, q;
  Eigen::Matrix<double, 2, 4> jp, jq;
  ASSERT_TRUE(Intersect(l1, l2, &p, &jp));
  ASSERT_TRUE(Intersect(l1, l2, l1.Normal(), l2.Normal(), &q, &jq));
  EXPECT_TRUE(p == q);
  EXPECT_TRUE(jp == jq);
  EXPECT_NEAR(l1.Distance(p), 0.0, 1e-12);
  EXPECT_NEAR(l2.Distance(p), 0.0, 1e-12);
}

TEST(FitLine, NormalFormConventions) {
  double a = 0.3, r = -2;
  Normalise(&a, &r);
  EXPECT_NEAR(a, 0.3 - M_PI, 1e-12);
  EXPECT_NEAR(r, 2.0, 1e-12);
  EXPECT_NEAR(WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);
}

// The (alpha, rho) covariance against a seeded Monte Carlo with noise along the camera rays.
TEST(FitLine, CovarianceMatchesMonteCarloWithAnisotropicNoise) {
  const Wall w;
  std::mt19937 rng(42);
  std::vector<Eigen::Vector2d> pts;
  std::vector<Eigen::Matrix2d> covs;
  Sample(w, &rng, &pts, &covs);
  const Line truth_fit = FitLine(w.truth(), covs);
  const int trials = 4000;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d predicted = Eigen::Matrix2d::Zero();
  double nees = 0;
  std::vector<Eigen::Vector2d> errs;
  for (int t = 0; t < trials; ++t) {
    Sample(w, &rng, &pts, &covs);
    const Line l = FitLine(pts, covs);
    const Eigen::Vector2d e(WrapAngle(l.alpha_rad - truth_fit.alpha_rad),
                            l.rho_m - truth_fit.rho_m);
    errs.push_back(e);
    mean += e;
    predicted += l.covariance;
    nees += e.dot(l.covariance.inverse() * e);
  }
  mean /= trials;
  predicted /= trials;
  for (const auto& e : errs) scatter += (e - mean) * (e - mean).transpose();
  scatter /= trials - 1;
  // Standard deviations within 5% (the sampling error of 4000 trials is ~1.1%), correlation
  // within 0.03, a bias below 0.1 standard deviations (the fit is nonlinear: its bias is
  // second order in the noise), and mean NEES near 2.
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(std::sqrt(scatter(i, i) / predicted(i, i)), 1.0, 0.05) << i;
    EXPECT_LT(std::abs(mean(i)), 0.1 * std::sqrt(predicted(i, i))) << i;
    std::printf("param %d: sd MC %.4g predicted %.4g bias %.3g sd\n", i, std::sqrt(scatter(i, i)),
                std::sqrt(predicted(i, i)), mean(i) / std::sqrt(predicted(i, i)));
  }
  const double rho_mc = scatter(0, 1) / std::sqrt(scatter(0, 0) * scatter(1, 1));
  const double rho_pr = predicted(0, 1) / std::sqrt(predicted(0, 0) * predicted(1, 1));
  EXPECT_NEAR(rho_mc, rho_pr, 0.03);
  EXPECT_NEAR(nees / trials, 2.0, 0.15);
}

// Isotropic weights would be wrong here: the anisotropic fit is the better estimator and its
// covariance is the one that matches.
TEST(FitLine, AnisotropicWeightsBeatIsotropicOnes) {
  Wall w;
  w.p0 = {-0.9, 1.0};
  w.p1 = {0.9, 3.5};  // ranges 1.3 .. 3.6 m: r(k) varies ~8x
  std::mt19937 rng(7);
  std::vector<Eigen::Vector2d> pts;
  std::vector<Eigen::Matrix2d> covs;
  Sample(w, &rng, &pts, &covs);
  const Line truth = FitLine(w.truth(), covs);
  double se_aniso = 0, se_iso = 0;
  for (int t = 0; t < 1000; ++t) {
    Sample(w, &rng, &pts, &covs);
    std::vector<Eigen::Matrix2d> iso(pts.size(), Eigen::Matrix2d::Identity());
    se_aniso += std::pow(FitLine(pts, covs).rho_m - truth.rho_m, 2);
    se_iso += std::pow(FitLine(pts, iso).rho_m - truth.rho_m, 2);
  }
  EXPECT_LT(se_aniso, 0.7 * se_iso);
}

// The same-line statistic of two independent halves of one wall is chi-square(2): its rejection
// rate at p = 0.99 is ~1%.
TEST(SameLineChi2, IsChiSquareTwoForTheSameLine) {
  Wall a, b;
  a.p1 = {0.05, 1.95};
  b.p0 = {0.05, 1.95};
  a.n = b.n = 100;
  std::mt19937 rng(3);
  std::vector<Eigen::Vector2d> pa, pb;
  std::vector<Eigen::Matrix2d> ca, cb;
  const double q = ChiSquareQuantile(0.99, 2);
  int rejected = 0;
  const int trials = 3000;
  for (int t = 0; t < trials; ++t) {
    Sample(a, &rng, &pa, &ca);
    Sample(b, &rng, &pb, &cb);
    if (SameLineChi2(FitLine(pa, ca), FitLine(pb, cb)) > q) ++rejected;
  }
  EXPECT_NEAR(rejected / double(trials), 0.01, 0.006);
  // A 1 deg kink is rejected every time.
  Wall c = b;
  const Eigen::Vector2d d = b.p1 - b.p0;
  c.p1 = b.p0 + Eigen::Rotation2Dd(M_PI / 180) * d;
  Sample(a, &rng, &pa, &ca);
  Sample(c, &rng, &pb, &cb);
  EXPECT_GT(SameLineChi2(FitLine(pa, ca), FitLine(pb, cb)), q);
}

TEST(Intersect, JacobianMatchesNumericalDerivative) {
  Line l1, l2;
  l1.alpha_rad = 0.4;
  l1.rho_m = 2.0;
  l2.alpha_rad = 2.1;
  l2.rho_m = 1.3;
  Eigen::Vector2d p;
  Eigen::Matrix<double, 2, 4> j;
  ASSERT_TRUE(Intersect(l1, l2, &p, &j));
  EXPECT_NEAR(l1.Distance(p), 0, 1e-12);
  EXPECT_NEAR(l2.Distance(p), 0, 1e-12);
  const double h = 1e-6;
  for (int k = 0; k < 4; ++k) {
    Line a1 = l1, a2 = l2, b1 = l1, b2 = l2;
    double* pa[] = {&a1.alpha_rad, &a1.rho_m, &a2.alpha_rad, &a2.rho_m};
    double* pb[] = {&b1.alpha_rad, &b1.rho_m, &b2.alpha_rad, &b2.rho_m};
    *pa[k] += h;
    *pb[k] -= h;
    Eigen::Vector2d qa, qb;
    ASSERT_TRUE(Intersect(a1, a2, &qa));
    ASSERT_TRUE(Intersect(b1, b2, &qb));
    const Eigen::Vector2d num = (qa - qb) / (2 * h);
    EXPECT_NEAR((num - j.col(k)).norm(), 0.0, 1e-7) << k;
  }
  Line par = l1;
  par.rho_m = 3;
  EXPECT_FALSE(Intersect(l1, par, &p));
}

}  // namespace
}  // namespace civnav::features
