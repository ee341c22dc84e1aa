// Corner matching and scoring on hand-made lists.
#include "civnav/eval/corners.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using civnav::eval::CornerScorer;
using civnav::eval::EvalCorner;
using civnav::eval::MatchCorners;
using civnav::eval::MatchOptions;

EvalCorner C(double x, double z, double sigma = 0, bool w1 = false, bool w2 = false) {
  EvalCorner c;
  c.x_m = x;
  c.z_m = z;
  c.sigma_m = sigma;
  c.wild1 = w1;
  c.wild2 = w2;
  return c;
}

TEST(MatchCorners, OneToOneClosestFirst) {
  // Two detections near one truth: only the closer matches; the other truth takes nothing
  // farther than the radius.
  const std::vector<EvalCorner> truth{C(0, 2), C(1, 2)};
  const std::vector<EvalCorner> det{C(0.03, 2), C(0.01, 2), C(1.2, 2)};
  const auto m = MatchCorners(truth, det, MatchOptions());
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].truth, 0u);
  EXPECT_EQ(m[0].detection, 1u);
  EXPECT_NEAR(m[0].distance_m, 0.01, 1e-12);
  // Closest pair first (greedy, not a maximum matching): t1-d0 at 0.01 m goes first, then
  // t0's only candidate d0 and d1's only candidate t1 are taken, so one match, not two.
  const std::vector<EvalCorner> t2{C(0, 0.5), C(0.05, 0.5)};
  const std::vector<EvalCorner> d2{C(0.04, 0.5), C(0.095, 0.5)};
  const auto m2 = MatchCorners(t2, d2, MatchOptions());
  ASSERT_EQ(m2.size(), 1u);
  EXPECT_EQ(m2[0].truth, 1u);
  EXPECT_EQ(m2[0].detection, 0u);
}

TEST(MatchCorners, RadiusIsFiveCentimetresOrTwoSigma) {
  const std::vector<EvalCorner> truth{C(0, 3)};
  EXPECT_EQ(MatchCorners(truth, {C(0.049, 3)}, MatchOptions()).size(), 1u);
  EXPECT_EQ(MatchCorners(truth, {C(0.051, 3)}, MatchOptions()).size(), 0u);
  // sigma 4 cm: radius 8 cm.
  EXPECT_EQ(MatchCorners(truth, {C(0.079, 3, 0.04)}, MatchOptions()).size(), 1u);
  EXPECT_EQ(MatchCorners(truth, {C(0.081, 3, 0.04)}, MatchOptions()).size(), 0u);
  // a small sigma does not shrink the 5 cm floor
  EXPECT_EQ(MatchCorners(truth, {C(0.045, 3, 0.001)}, MatchOptions()).size(), 1u);
}

TEST(MatchCorners, RangeCapLeavesOutBothSides) {
  MatchOptions o;
  o.max_range_m = 3;
  EXPECT_EQ(MatchCorners({C(0, 3.01)}, {C(0, 3.0)}, o).size(), 0u);
  EXPECT_EQ(MatchCorners({C(0, 2.99)}, {C(0, 2.98)}, o).size(), 1u);
  CornerScorer s(o, {0, 1, 3, 1e9});
  s.Add({C(0, 3.5), C(0, 2.0)}, {C(0, 3.5), C(0, 0.5)});
  EXPECT_EQ(s.Total().truths, 1u);
  EXPECT_EQ(s.Total().detections, 1u);
  EXPECT_EQ(s.Total().matched_truths, 0u);
  EXPECT_DOUBLE_EQ(s.Total().Recall(), 0.0);
  EXPECT_DOUBLE_EQ(s.Total().F1(), 0.0);
}

TEST(CornerScorer, PrecisionRecallBandsAnglesAndWildcards) {
  CornerScorer s(MatchOptions(), {0, 1, 3, 1e9});
  EvalCorner t0 = C(0, 0.8), t1 = C(0, 2, 0, true, false), t2 = C(0, 4);
  t0.theta1_rad = 0.1;
  t0.theta2_rad = M_PI - 0.01;
  t1.theta2_rad = 1.0;
  EvalCorner d0 = C(0.01, 0.8), d1 = C(0, 2.02, 0, true, false), d_false = C(1, 1.5);
  d0.theta1_rad = 0.12;
  d0.theta2_rad = -M_PI + 0.01;  // 0.02 rad from the truth across the wrap
  d1.theta2_rad = 1.03;
  s.Add({t0, t1, t2}, {d0, d1, d_false});
  // A second profile: t1's occlusion found with the wrong wildcard side.
  EvalCorner d1b = C(0, 2.01, 0, false, true);
  s.Add({t1}, {d1b});
  EXPECT_EQ(s.Total().truths, 4u);
  EXPECT_EQ(s.Total().detections, 4u);
  EXPECT_EQ(s.Total().matched_truths, 3u);
  EXPECT_DOUBLE_EQ(s.Total().Precision(), 0.75);
  EXPECT_DOUBLE_EQ(s.Total().Recall(), 0.75);
  ASSERT_EQ(s.bands().size(), 3u);
  EXPECT_DOUBLE_EQ(s.bands()[0].F1(), 1.0);             // t0 / d0
  EXPECT_DOUBLE_EQ(s.bands()[1].Precision(), 2.0 / 3);  // d1, d1b matched, d_false not
  EXPECT_DOUBLE_EQ(s.bands()[1].Recall(), 1.0);
  EXPECT_DOUBLE_EQ(s.bands()[2].Recall(), 0.0);  // t2 at 4 m missed
  EXPECT_TRUE(std::isnan(s.bands()[2].Precision()));
  EXPECT_EQ(s.occluded_truths(), 2u);
  EXPECT_EQ(s.occluded_matched(), 2u);
  EXPECT_EQ(s.occluded_flags_right(), 1u);
  EXPECT_EQ(s.two_line_flags_right(), 1u);
  // angles: t0's two (0.02, 0.02), t1's theta2 (0.03); d1b's theta1 meets t1's wildcard: none.
  EXPECT_EQ(s.angle_samples(), 3u);
  EXPECT_NEAR(s.MedianAngleError(), 0.02, 1e-9);
  EXPECT_NEAR(s.MedianPositionError(), 0.01, 1e-12);  // 0.01, 0.02, 0.01
  EXPECT_NEAR(s.MedianPositionError(1, 3), 0.015, 1e-12);
}

TEST(CornerScorer, RejectsBadBands) {
  EXPECT_THROW(CornerScorer(MatchOptions(), {0}), std::invalid_argument);
  EXPECT_THROW(CornerScorer(MatchOptions(), {0, 2, 1}), std::invalid_argument);
  MatchOptions o;
  o.min_radius_m = -1;
  EXPECT_THROW(CornerScorer(o, {0, 1}), std::invalid_argument);
}

TEST(PositionSigma, LargestEigenvalue) {
  EXPECT_NEAR(civnav::eval::PositionSigma(4e-4, 0, 1e-4), 0.02, 1e-12);
  EXPECT_NEAR(civnav::eval::PositionSigma(1, 1, 1), std::sqrt(2.0), 1e-12);
  EXPECT_EQ(civnav::eval::PositionSigma(NAN, 0, 0), 0.0);
}

}  // namespace
