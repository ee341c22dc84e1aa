// Stripe scoring (civnav/eval/stripes.h) on hand-made truths and detections with known answers,
// and the pixel-integrated Cramer-Rao bound against its closed-form limits.
#include "civnav/eval/stripes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

namespace ev = civnav::eval;

TEST(StripeCrb, LimitsAndScaling) {
  // Wide stripe: pixel integration hardly matters, and the sum becomes the integral
  // int (A (t - c) / s^2 exp(-(t - c)^2 / (2 s^2)))^2 dt = A^2 sqrt(pi) / (2 s):
  // sd = n sqrt(2 s / (A^2 sqrt(pi))).
  const double s = 6, a = 100, n = 2;
  EXPECT_NEAR(ev::PixelIntegratedCentreCrb(a, s, n),
              n * std::sqrt(2 * s / (a * a * std::sqrt(M_PI))),
              0.01 * n * std::sqrt(2 * s / (a * a * std::sqrt(M_PI))));
  // Linear in n / A.
  EXPECT_NEAR(ev::PixelIntegratedCentreCrb(2 * a, 2, 3 * n),
              1.5 * ev::PixelIntegratedCentreCrb(a, 2, n), 1e-12);
  // Grows with the width (1, 2, 3 px: the accuracy table's widths).
  const double b1 = ev::PixelIntegratedCentreCrb(204, 1, 5.108),
               b2 = ev::PixelIntegratedCentreCrb(204, 2, 5.108),
               b3 = ev::PixelIntegratedCentreCrb(204, 3, 5.108);
  EXPECT_LT(b1, b2);
  EXPECT_LT(b2, b3);
  // Pixel integration blurs the stripe: a larger bound than the point-sampled Gaussian's at s = 1
  // (0.0266 px for the same amplitude and noise, docs/stripe.md), smaller than at s = 1.2.
  EXPECT_GT(b1, 0.0266);
  EXPECT_NEAR(b1, 0.0283, 0.0005);
  EXPECT_THROW(ev::PixelIntegratedCentreCrb(0, 1, 1), std::invalid_argument);
  EXPECT_THROW(ev::PixelIntegratedCentreCrb(1, 1, 0), std::invalid_argument);
}

ev::StripeTruth T(double v, bool reflection = false, double r = 0.003) {
  ev::StripeTruth t;
  t.v_px = v;
  t.x_m = 0;
  t.z_m = 1;
  t.resolution_m = r;
  t.crb_px = 0.05;
  t.reflection = reflection;
  t.reflection_v_px = v + 30;
  return t;
}

TEST(StripeScorer, KnownAnswers) {
  // Six columns: 0..4 true, column 5 none; columns 1 and 3 carry a reflection.
  ev::StripeTruthFrame f(6);
  f[0] = T(100);
  f[1] = T(101, true);
  f[2] = T(102, false, 0.02);
  f[3] = T(103, true);
  f[4] = T(104);
  ev::StripeOptions o;
  o.resolution_edges_m = {0, 0.01};
  ev::StripeScorer sc(o);
  const std::vector<ev::StripeDetection> d = {
      {0, 100.1, 0, 1.0003},  // right, clean, error +0.1 px (profile error 0.3 mm)
      {1, 101.2, 0, 1},       // right, reflection column
      {2, 101.7, 0, 1.006},   // right, clean, -0.3 px (profile 6 mm at r = 20 mm/px)
      {3, 133, 0, 1},         // wrong: on the reflection
      {5, 50, 0, 1},          // no truth there
      {3.5, 103.5, 0, 1},     // between 3 and 4: the truth interpolated (103.5), right, clean
      {-1, 100, 0, 1},        // outside the image
      {1e300, 100, 0, 1},     // far outside (a corrupt but finite message)
  };
  const auto m = sc.Add(f, d);
  ASSERT_EQ(m.size(), 8u);
  EXPECT_FALSE(m[6].has_truth);
  EXPECT_FALSE(m[7].has_truth);
  EXPECT_NEAR(m[0].error_px, 0.1, 1e-12);
  EXPECT_TRUE(m[0].right);
  EXPECT_FALSE(m[3].right);
  EXPECT_FALSE(m[4].has_truth);
  EXPECT_TRUE(m[5].has_truth);
  EXPECT_NEAR(m[5].error_px, 0, 1e-12);
  EXPECT_EQ(m[5].column, 4);  // lround(3.5)
  const ev::StripeScore& s = sc.score();
  EXPECT_EQ(s.frames, 1u);
  EXPECT_EQ(s.truth_columns, 5u);
  EXPECT_EQ(s.detections, 8u);
  EXPECT_EQ(s.without_truth, 3u);
  EXPECT_EQ(s.right, 4u);
  EXPECT_EQ(s.wrong, 1u);
  EXPECT_EQ(s.clean, 3u);  // columns 0, 2 and the point at 3.5 (nearest column 4)
  EXPECT_NEAR(s.CleanRms(), std::sqrt((0.01 + 0.09 + 0) / 3), 1e-12);
  EXPECT_NEAR(s.CleanCrb(), 0.05, 1e-12);
  EXPECT_NEAR(s.RightRms(), std::sqrt((0.01 + 0.04 + 0.09) / 4), 1e-12);
  EXPECT_EQ(s.reflection_columns, 2u);
  EXPECT_EQ(s.reflection_right, 1u);  // column 1; column 3 only has the wrong point
  EXPECT_EQ(s.reflection_wrong, 1u);
  EXPECT_NEAR(s.RightRegionShare(), 0.5, 1e-12);
  EXPECT_EQ(s.covered, 4u);  // 0, 1, 2, 4
  EXPECT_NEAR(s.Coverage(), 0.8, 1e-12);
  ASSERT_EQ(s.bins.size(), 2u);
  EXPECT_EQ(s.bins[0].n, 3u);
  EXPECT_EQ(s.bins[1].n, 1u);
  EXPECT_NEAR(s.bins[1].RmsM(), 0.006, 1e-9);
  EXPECT_NEAR(s.bins[1].RmsOverR(), 0.3, 1e-7);
  EXPECT_NEAR(s.bins[0].RmsM(), std::sqrt((0.0003 * 0.0003) / 3), 1e-9);
  // A frame without detections: no coverage added.
  sc.Add(f, {});
  EXPECT_EQ(sc.score().truth_columns, 10u);
  EXPECT_NEAR(sc.score().Coverage(), 0.4, 1e-12);
}

TEST(TwoPathScore, KnownAnswers) {
  std::vector<ev::StripeDetection> fast;
  for (int u = 0; u < 10; ++u)
    if (u != 7) fast.push_back({double(u), 100 + 0.1 * u, 0, 0});
  const std::vector<ev::StripeDetection> ref = {
      {2.5, 100.25 + 0.1, 0, 0},  // dv = +0.1
      {4, 100.4 - 0.2, 0, 0},     // integer column: dv = -0.2
      {5.5, 130, 0, 0},           // another region
      {6.5, 100.65, 0, 0},        // fast column 7 missing: unpaired
      {12, 101, 0, 0},            // beyond the fast points: unpaired
      {1e300, 101, 0, 0},         // far outside any image: unpaired
  };
  ev::TwoPathScore t;
  t.Add(fast, ref);
  EXPECT_EQ(t.same, 2u);
  EXPECT_EQ(t.other, 1u);
  EXPECT_EQ(t.unpaired, 3u);
  EXPECT_NEAR(t.Rms(), std::sqrt((0.01 + 0.04) / 2), 1e-9);
  EXPECT_TRUE(std::isnan(ev::TwoPathScore{}.Rms()));
}

}  // namespace
