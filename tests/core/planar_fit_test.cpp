#include "civnav/core/planar_fit.h"

#include <gtest/gtest.h>

#include <cmath>

namespace civnav::core {
namespace {

// A square and a point inside it, moved by a known similarity, far from the origin (a site grid):
// the two-pass moments keep the fit exact to a micrometre.
TEST(PlanarFit, RecoversAKnownSimilarityFarFromTheOrigin) {
  const PlanarTransform truth{-2.2, 1.07, 5.0e5, 4.2e6};
  PlanarFit fit;
  const double pts[][2] = {{0, 0}, {30, 0}, {30, 20}, {0, 20}, {12, 7}};
  for (const auto& p : pts) {
    double x, y;
    truth.Apply(p[0] + 3.0e5, p[1] - 1.0e5, &x, &y);
    fit.Add(p[0] + 3.0e5, p[1] - 1.0e5, x, y);
  }
  const PlanarTransform s = fit.Similarity();
  EXPECT_NEAR(s.theta, -2.2, 1e-10);
  EXPECT_NEAR(s.scale, 1.07, 1e-10);
  EXPECT_LT(fit.Rms(s), 1e-6);
  // The rigid fit cannot take the scale: its residual shows it.
  const PlanarTransform r = fit.Rigid();
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_NEAR(r.theta, -2.2, 1e-10);
  EXPECT_GT(fit.Rms(r), 0.5);
}

TEST(PlanarFit, DegenerateSetsGiveTranslationOrIdentity) {
  PlanarFit none;
  const PlanarTransform id = none.Rigid();
  EXPECT_EQ(id.theta, 0.0);
  EXPECT_EQ(id.tx, 0.0);
  EXPECT_EQ(none.Rms(id), 0.0);
  PlanarFit one;
  one.Add(1, 2, 4, -1);
  EXPECT_EQ(one.Spread(), 0.0);
  const PlanarTransform t = one.Similarity();
  EXPECT_EQ(t.scale, 1.0);
  EXPECT_EQ(t.theta, 0.0);
  EXPECT_DOUBLE_EQ(t.tx, 3.0);
  EXPECT_DOUBLE_EQ(t.ty, -3.0);
}

TEST(PlanarFit, CovarianceTurnsAndScalesWithTheMap) {
  const PlanarTransform t{0.6, 2.0, 0, 0};
  double sxx = 4.0, sxy = 0.0, syy = 1.0;
  t.Transform(&sxx, &sxy, &syy);
  EXPECT_NEAR(sxx + syy, 4.0 * 5.0, 1e-12);              // trace times scale^2
  EXPECT_NEAR(sxx * syy - sxy * sxy, 16.0 * 4.0, 1e-9);  // det times scale^4
  EXPECT_NEAR(sxy, 4.0 * std::cos(0.6) * std::sin(0.6) * 3.0, 1e-12);
}

}  // namespace
}  // namespace civnav::core
