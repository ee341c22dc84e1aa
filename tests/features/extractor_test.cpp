#include "civnav/features/extractor.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cstdio>
#include <random>

#include "rooms.h"

namespace civnav::features {
namespace {

using testing::LidarScan;
using testing::Room;
using testing::StripeProfile;
using testing::TrueCorner;
using testing::TrueCorners;

double AngleError(double a, double b) { return std::abs(WrapAngle(a - b)); }

struct Scores {
  double max_position_error = 0, max_angle_error = 0;
  std::vector<double> intersection_errors;
};

// Every true corner detected once (nearest within `radius`), with its wildcards and angles;
// no other corner.
Scores ExpectCorners(const Features& f, const std::vector<TrueCorner>& truth, double radius,
                     double angle_tol) {
  Scores s;
  EXPECT_EQ(f.corners.size(), truth.size());
  size_t next = 0;
  for (const TrueCorner& t : truth) {
    int best = -1;
    double best_d = radius;
    for (size_t i = 0; i < f.corners.size(); ++i) {
      const double d = (f.corners[i].position - t.p).norm();
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    if (best < 0) {
      ADD_FAILURE() << "no corner near (" << t.p.transpose() << ")";
      continue;
    }
    EXPECT_EQ(best, static_cast<int>(next)) << "corners out of column order";
    next = best + 1;
    const Corner& c = f.corners[best];
    EXPECT_EQ(c.wild1, t.wild1) << t.p.transpose();
    EXPECT_EQ(c.wild2, t.wild2) << t.p.transpose();
    EXPECT_EQ(c.kind == Corner::kOcclusion, t.wild1 || t.wild2);
    // An angle within angle_tol, or within 4 of its standard deviations for a short arm.
    const double tol1 = std::max(angle_tol, 4 * std::sqrt(c.covariance(2, 2)));
    const double tol2 = std::max(angle_tol, 4 * std::sqrt(c.covariance(3, 3)));
    if (!t.wild1) {
      EXPECT_LT(AngleError(c.theta1_rad, t.theta1), tol1) << t.p.transpose();
      s.max_angle_error = std::max(s.max_angle_error, AngleError(c.theta1_rad, t.theta1));
    } else {
      EXPECT_EQ(c.theta1_rad, 0.0);
    }
    if (!t.wild2) {
      EXPECT_LT(AngleError(c.theta2_rad, t.theta2), tol2) << t.p.transpose();
      s.max_angle_error = std::max(s.max_angle_error, AngleError(c.theta2_rad, t.theta2));
    } else {
      EXPECT_EQ(c.theta2_rad, 0.0);
    }
    EXPECT_TRUE(c.covariance.allFinite());
    if (c.kind == Corner::kIntersection) s.intersection_errors.push_back(best_d);
    s.max_position_error = std::max(s.max_position_error, best_d);
  }
  return s;
}

ExtractorOptions LidarOptions() {
  ExtractorOptions o;
  o.split_c = 5;
  return o;
}

NoiseModel Sick() { return NoiseModel::Lidar(0.01, 0.0, 0.01); }

// Lidar: the room with its pillar at 1-2 m and at 3-6 m, ten seeds each.
TEST(Extractor, LidarRoomNearAndFar) {
  for (double scale : {1.0, 3.0}) {
    const Room room = Room().Scaled(scale);
    Extractor ex(LidarOptions(), Sick());
    double worst = 0;
    for (uint32_t seed = 1; seed <= 10; ++seed) {
      SCOPED_TRACE("scale " + std::to_string(scale) + " seed " + std::to_string(seed));
      const Features f = ex.Extract(LidarScan(room, Sick(), seed));
      ASSERT_EQ(f.skipped, SkipReason::kNone);
      // Occlusion corners sit on the last point: within a beam spacing of the edge.
      const double radius = 0.03 + 2 * scale * 2.0 * M_PI / 360;
      const Scores s = ExpectCorners(f, TrueCorners(room, true), radius, 3.0 * M_PI / 180);
      worst = std::max(worst, s.max_position_error);
      // Two breakpoints around the pillar.
      EXPECT_EQ(f.breakpoints.size(), 2u);
    }
    std::printf("lidar scale %.0f: worst corner error %.4f m\n", scale, worst);
    EXPECT_EQ(ex.summary().processed, 10);
    EXPECT_EQ(ex.summary().corners, 50);
    EXPECT_EQ(ex.summary().occlusion_corners, 20);
  }
}

// Structured light (f = 600 px, baseline 0.1 m, 0.1 px): the room's back wall at 1 m and at 4 m.
TEST(Extractor, StructuredLightRoomNearAndFar) {
  const NoiseModel m = NoiseModel::StructuredLight(0.1, Eigen::Vector2d::Zero());
  // The room as the 56 deg field of view sees it: side walls at x = +-0.45 d.
  for (double d : {1.0, 2.0, 4.0}) {
    const Room room{0.45 * d, d, 0.5 * d, 0.1 * d};
    ExtractorOptions o;
    Extractor ex(o, m);
    std::vector<double> errors;
    for (uint32_t seed = 1; seed <= 10; ++seed) {
      SCOPED_TRACE("d " + std::to_string(d) + " seed " + std::to_string(seed));
      const Features f = ex.Extract(StripeProfile(room, 0.1, seed));
      ASSERT_EQ(f.skipped, SkipReason::kNone);
      const double radius = 0.02 + 3 * d * d / 60 * 0.1 + 2 * d / 600;
      const Scores s = ExpectCorners(f, TrueCorners(room, false), radius, 3.0 * M_PI / 180);
      errors.insert(errors.end(), s.intersection_errors.begin(), s.intersection_errors.end());
    }
    std::sort(errors.begin(), errors.end());
    if (!errors.empty())
      std::printf("structured light d %.0f m: median intersection-corner error %.4f m\n", d,
                  errors[errors.size() / 2]);
    if (d == 2.0) {
      ASSERT_FALSE(errors.empty());
      EXPECT_LE(errors[errors.size() / 2], 0.01);
    }
  }
}

// The camera centre is a parameter: profiles cast from a camera 0.05 m to the side of the
// profile origin and 0.05 m behind it, extracted with that centre stated, give the room's
// corners (a positive check: at this offset a centre of (0, 0) finds the same corners).
TEST(Extractor, StructuredLightCameraCentreIsAParameter) {
  const Eigen::Vector2d camera(0.05, -0.05);
  const NoiseModel m = NoiseModel::StructuredLight(0.1, camera);
  const double d = 2.0;
  const Room room{0.45 * d, d, 0.5 * d, 0.1 * d};
  Extractor ex(ExtractorOptions(), m);
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Features f = ex.Extract(StripeProfile(room, 0.1, seed, 640, 600, 0.1, camera));
    ASSERT_EQ(f.skipped, SkipReason::kNone);
    EXPECT_EQ(f.breakpoints.size(), 2u);
    const Scores s = ExpectCorners(f, TrueCorners(room, false), 0.03, 3.0 * M_PI / 180);
    for (double e : s.intersection_errors) EXPECT_LT(e, 0.01);
  }
}

// The corner covariance against a Monte Carlo over seeds: the NEES of the position of the
// concave room corner is ~chi-square(2).
TEST(Extractor, CornerCovarianceIsConsistent) {
  const Room room = Room();
  Extractor ex(LidarOptions(), Sick());
  const TrueCorner t = TrueCorners(room, true)[0];
  double nees = 0;
  int n = 0;
  for (uint32_t seed = 100; seed < 400; ++seed) {
    const Features f = ex.Extract(LidarScan(room, NoiseModel::Lidar(0.01, 0, 0), seed));
    for (const Corner& c : f.corners) {
      if (c.kind != Corner::kIntersection || (c.position - t.p).norm() > 0.05) continue;
      const Eigen::Vector2d e = c.position - t.p;
      nees += e.dot(c.covariance.topLeftCorner<2, 2>().inverse() * e);
      ++n;
    }
  }
  ASSERT_GT(n, 290);
  std::printf("corner position NEES %.3f over %d\n", nees / n, n);
  EXPECT_NEAR(nees / n, 2.0, 0.5);
}

// The occlusion corner's covariance covers the gap to the next ray: the NEES of the pillar's
// occluding edge (h, z0 + h) is about chi-square(2) too, not the hundreds a point covariance
// alone would give.
TEST(Extractor, OcclusionCornerCovarianceCoversTheGap) {
  const Room room = Room();
  const NoiseModel m = NoiseModel::Lidar(0.01, 0, 0);
  Extractor ex(LidarOptions(), m);
  const TrueCorner t = TrueCorners(room, true)[1];
  ASSERT_TRUE(t.wild1);
  double nees = 0, nees_point = 0;
  int n = 0;
  for (uint32_t seed = 100; seed < 400; ++seed) {
    const auto scan = LidarScan(room, m, seed);
    for (const Corner& c : ex.Extract(scan).corners) {
      if (c.kind != Corner::kOcclusion || (c.position - t.p).norm() > 0.05) continue;
      const Eigen::Vector2d e = c.position - t.p;
      nees += e.dot(c.covariance.topLeftCorner<2, 2>().inverse() * e);
      ProfilePoint p;
      p.x_m = c.position.x();
      p.z_m = c.position.y();
      nees_point += e.dot(m.Covariance(p).inverse() * e);
      ++n;
    }
  }
  ASSERT_GT(n, 290);
  std::printf("occlusion corner NEES %.3f (point covariance alone %.1f) over %d\n", nees / n,
              nees_point / n, n);
  EXPECT_GT(nees / n, 1.0);
  EXPECT_LT(nees / n, 3.0);
  EXPECT_GT(nees_point / n, 30.0);
}

// A straight wall is one segment and no corner: the merge undoes the over-splitting of a small c.
TEST(Extractor, MergeJoinsOneWall) {
  const Room room{50, 3.0, 40, 1};  // the back wall only, in a 120 deg field of view
  ExtractorOptions o = LidarOptions();
  o.split_c = 1.0;  // splits at noise
  Extractor merged(o, Sick());
  o.merge_probability = 0;
  Extractor unmerged(o, Sick());
  const auto scan = LidarScan(room, Sick(), 5, 241, 2 * M_PI / 3);
  const Features a = merged.Extract(scan), b = unmerged.Extract(scan);
  EXPECT_EQ(a.segments.size(), 1u);
  EXPECT_GT(b.segments.size(), 3u);
  EXPECT_TRUE(a.corners.empty());
}

// The fixed threshold is the same code with c = 0: a 5 cm floor cannot see a 3 cm step-free
// kink far away that the adaptive threshold finds, and both find the room's corners near.
TEST(Extractor, FixedThresholdIsTheSameCodeWithCZero) {
  ExtractorOptions fixed = LidarOptions();
  fixed.split_c = 0;
  fixed.split_floor_m = 0.05;
  Extractor ex(fixed, Sick());
  const Room room = Room();
  const Features f = ex.Extract(LidarScan(room, Sick(), 1));
  ExpectCorners(f, TrueCorners(room, true), 0.05, 3.0 * M_PI / 180);
  // A shallow (10 deg turn) corner at 1 m with arms of 0.3 m: the sagitta is < 5 cm.
  ProfilePoint p;
  std::vector<ProfilePoint> prof;
  for (int k = 0; k <= 60; ++k) {
    const double s = k / 60.0 * 0.6 - 0.3;  // along the polyline
    const double x = s;
    const double z = 1.0 + (s > 0 ? s * std::tan(10 * M_PI / 180) : 0.0);
    p.x_m = -x;  // lidar columns run towards -x
    p.z_m = z;
    p.column = k;
    prof.push_back(p);
  }
  ExtractorOptions adaptive = LidarOptions();
  adaptive.min_corner_angle_rad = 5 * M_PI / 180;
  fixed.min_corner_angle_rad = 5 * M_PI / 180;
  EXPECT_EQ(Extractor(adaptive, NoiseModel::Lidar(0.001, 0, 0)).Extract(prof).corners.size(), 1u);
  EXPECT_EQ(Extractor(fixed, NoiseModel::Lidar(0.001, 0, 0)).Extract(prof).corners.size(), 0u);
}

// Breakpoints on a constructed two-wall profile: the near side is recorded, its end is a
// one-line corner, the far side is not.
TEST(Extractor, BreakpointNearSideIsTheOcclusionCorner) {
  std::vector<ProfilePoint> prof;
  int beam = 0;
  for (int k = 0; k < 40; ++k) {  // near wall z = 1, x from 0.4 down to 0.01
    const double a = std::atan2(-(0.4 - 0.01 * k), 1.0);
    prof.push_back(LidarPoint(1.0 / std::cos(a), a, beam++));
  }
  for (int k = 0; k < 40; ++k) {  // far wall z = 3, x from -0.05 down
    const double x = -0.05 - 0.03 * k;
    const double a = std::atan2(-x, 3.0);
    prof.push_back(LidarPoint(std::hypot(x, 3.0), a, beam++));
  }
  Extractor ex(LidarOptions(), NoiseModel::Lidar(0.005, 0, 0));
  const Features f = ex.Extract(prof);
  ASSERT_EQ(f.breakpoints.size(), 1u);
  EXPECT_EQ(f.breakpoints[0].before, 39);
  EXPECT_EQ(f.breakpoints[0].after, 40);
  EXPECT_TRUE(f.breakpoints[0].near_before);
  ASSERT_EQ(f.corners.size(), 1u);
  const Corner& c = f.corners[0];
  EXPECT_EQ(c.kind, Corner::kOcclusion);
  EXPECT_FALSE(c.wild1);
  EXPECT_TRUE(c.wild2);
  // On the wall, half a column (0.005 m here) past the last point: the edge lies between that
  // point's ray and the next column's.
  EXPECT_NEAR(c.position.x(), prof[39].x_m - 0.005, 1e-4);
  EXPECT_NEAR(c.position.y(), 1.0, 1e-9);
  EXPECT_NEAR(AngleError(c.theta1_rad, 0.0), 0.0, 1e-6);  // back along the wall, towards +x
  EXPECT_EQ(c.segment1, 0);
  EXPECT_EQ(c.segment2, -1);
  // Reversed columns: the near side is after the jump and the wildcard is theta1.
  std::vector<ProfilePoint> rev(prof.rbegin(), prof.rend());
  for (size_t i = 0; i < rev.size(); ++i) rev[i].column = static_cast<int>(i);
  const Features g = ex.Extract(rev);
  ASSERT_EQ(g.breakpoints.size(), 1u);
  EXPECT_FALSE(g.breakpoints[0].near_before);
  ASSERT_EQ(g.corners.size(), 1u);
  EXPECT_TRUE(g.corners[0].wild1);
  EXPECT_FALSE(g.corners[0].wild2);
  EXPECT_NEAR(AngleError(g.corners[0].theta2_rad, 0.0), 0.0, 1e-6);
}

// The adaptive breakpoint bound grows with range: a 20 cm jump between neighbours is a
// breakpoint at 1 m (D_max = 0.12 m) and not at 10 m (D_max = 1.12 m; beam spacing 1 deg).
TEST(Extractor, AdaptiveBreakpointScalesWithRange) {
  auto profile = [](double range) {
    std::vector<ProfilePoint> p;
    for (int k = 0; k < 20; ++k) {
      const double a = (k - 10) * M_PI / 180;
      p.push_back(LidarPoint(range + (k >= 10 ? 0.2 : 0.0), a, k));
    }
    return p;
  };
  Extractor ex(LidarOptions(), NoiseModel::Lidar(0.002, 0, 0));
  EXPECT_EQ(ex.Extract(profile(1.0)).breakpoints.size(), 1u);
  EXPECT_EQ(ex.Extract(profile(10.0)).breakpoints.size(), 0u);
}

TEST(Extractor, BadProfilesAreCountedAndSkipped) {
  Extractor ex(LidarOptions(), Sick());
  const auto good = LidarScan(Room(), Sick(), 1);
  EXPECT_EQ(ex.Extract({}).skipped, SkipReason::kTooFewPoints);
  auto unsorted = good;
  std::swap(unsorted[3].column, unsorted[4].column);
  EXPECT_EQ(ex.Extract(unsorted).skipped, SkipReason::kUnsortedColumns);
  auto nan = good;
  nan[100].z_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ex.Extract(nan).skipped, SkipReason::kNonFinite);
  auto invalid = good;
  for (auto& p : invalid) p.valid = false;
  EXPECT_EQ(ex.Extract(invalid).skipped, SkipReason::kAllInvalid);
  // An invalid point's NaN is ignored.
  auto masked = nan;
  masked[100].valid = false;
  EXPECT_EQ(ex.Extract(masked).skipped, SkipReason::kNone);
  const auto few = std::vector<ProfilePoint>(good.begin(), good.begin() + 3);
  EXPECT_EQ(ex.Extract(few).skipped, SkipReason::kTooFewPoints);
  // Structured light needs a resolution.
  Extractor sl(ExtractorOptions(), NoiseModel::StructuredLight(0.1, Eigen::Vector2d::Zero()));
  EXPECT_EQ(sl.Extract(good).skipped, SkipReason::kNonFinite);
  const ExtractorSummary& s = ex.summary();
  EXPECT_EQ(s.profiles, 6);
  EXPECT_EQ(s.processed, 1);
  EXPECT_EQ(s.too_few_points, 2);
  EXPECT_EQ(s.unsorted_columns, 1);
  EXPECT_EQ(s.non_finite, 1);
  EXPECT_EQ(s.all_invalid, 1);
  EXPECT_NE(s.BriefReport().find("too few points 2"), std::string::npos) << s.BriefReport();
}

TEST(ExtractorOptions, IsValidNamesTheOption) {
  std::string error;
  ExtractorOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.split_c = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("split_c and split_floor_m"), std::string::npos) << error;
  o = ExtractorOptions();
  o.merge_probability = 1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("merge_probability = 1"), std::string::npos) << error;
  o = ExtractorOptions();
  o.min_segment_points = 1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(Extractor(o, Sick()), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::features

namespace civnav::features {
namespace {

// Coincident points (a sensor reporting one spot for many beams) give no line: the piece is
// dropped and counted, and nothing non-finite comes out.
TEST(Extractor, CoincidentPointsAreDroppedNotNaN) {
  std::vector<ProfilePoint> prof;
  for (int k = 0; k < 20; ++k) {
    ProfilePoint p;
    p.x_m = 0.5;
    p.z_m = 2.0;
    p.column = k;
    prof.push_back(p);
  }
  Extractor ex(LidarOptions(), Sick());
  const Features f = ex.Extract(prof);
  EXPECT_EQ(f.skipped, SkipReason::kNone);
  EXPECT_TRUE(f.segments.empty());
  EXPECT_TRUE(f.corners.empty());
  EXPECT_GE(ex.summary().degenerate, 1);
}

// A run of columns without a return (beyond range) between two points of one straight wall:
// with break_column_gap the gap is a breakpoint, and the nearer side's end an occlusion corner
// when the far side is farther; without it the wall is one run.
TEST(Extractor, ColumnGapIsABreakpoint) {
  std::vector<ProfilePoint> prof;
  for (int k = 0; k < 60; ++k) {  // a wall z = 1 + 0.02 x seen by beams 0..59, then 70..129
    const int beam = k < 30 ? k : k + 40;
    const double x = 0.6 - 0.01 * beam;
    prof.push_back(LidarPoint(std::hypot(x, 1 + 0.4 * x), std::atan2(-x, 1 + 0.4 * x), beam));
  }
  ExtractorOptions o = LidarOptions();
  o.breakpoint_lambda_rad = 45 * M_PI / 180;  // the gap is no breakpoint by the angle rule
  const NoiseModel m = NoiseModel::Lidar(0.002, 0, 0);
  EXPECT_EQ(Extractor(o, m).Extract(prof).breakpoints.size(), 0u);
  o.break_column_gap = 1;
  const Features f = Extractor(o, m).Extract(prof);
  ASSERT_EQ(f.breakpoints.size(), 1u);
  EXPECT_EQ(f.breakpoints[0].before, 29);
  EXPECT_EQ(f.breakpoints[0].after, 30);
  // z grows with x: the points before the gap (x > 0.3) are farther, the near side is after.
  EXPECT_FALSE(f.breakpoints[0].near_before);
  // A gap of 40 missing columns is within break_column_gap = 40: no breakpoint.
  o.break_column_gap = 40;
  EXPECT_EQ(Extractor(o, m).Extract(prof).breakpoints.size(), 0u);
}

// A wall seen nearly along its rays is cut into pieces by the breakpoint rule; with
// occlusion_min_incidence those pieces' ends are no occlusion corners. A jump of less than
// occlusion_jump_sigma sigma in range is no occlusion corner either.
TEST(Extractor, GrazingWallAndSmallJumpGiveNoOcclusionCorner) {
  std::vector<ProfilePoint> prof;
  int beam = 0;
  for (int k = 0; k < 30; ++k) {  // a wall x = 0.3 + 0.05 (z - 1) from z = 1 to 4: grazing
    const double z = 1.0 + 0.1 * k, x = 0.3 + 0.05 * (z - 1);
    prof.push_back(LidarPoint(std::hypot(x, z), std::atan2(-x, z), beam++));
  }
  const NoiseModel m = NoiseModel::Lidar(0.001, 0, 0);
  ExtractorOptions o = LidarOptions();
  o.min_segment_points = 3;
  o.min_arm_length_m = 0.05;
  const Features cut = Extractor(o, m).Extract(prof);
  ASSERT_GT(cut.breakpoints.size(), 0u);
  int occlusion = 0;
  for (const Corner& c : cut.corners) occlusion += c.kind == Corner::kOcclusion;
  EXPECT_GT(occlusion, 0);  // the pieces' ends, without the test
  o.occlusion_min_incidence_rad = 10 * M_PI / 180;
  const Features f = Extractor(o, m).Extract(prof);
  for (const Corner& c : f.corners) EXPECT_NE(c.kind, Corner::kOcclusion) << c.position.transpose();

  // Two parallel walls 3 cm apart in depth at 2 m (sigma 1 cm): a breakpoint by the geometric
  // rule with k_sigma = 0, but a jump of about 2 sigma of the difference (sqrt 2 cm).
  std::vector<ProfilePoint> step;
  for (int k = 0; k < 40; ++k) {
    const double x = 0.4 - 0.02 * k, z = k < 20 ? 2.0 : 2.03;
    step.push_back(LidarPoint(std::hypot(x, z), std::atan2(-x, z), k));
  }
  ExtractorOptions s = LidarOptions();
  s.breakpoint_sigma_factor = 0;
  s.breakpoint_lambda_rad = 60 * M_PI / 180;  // D_max 2.3 cm: the 3.6 cm step breaks
  const NoiseModel sick = NoiseModel::Lidar(0.01, 0, 0);
  const Features a = Extractor(s, sick).Extract(step);
  ASSERT_EQ(a.breakpoints.size(), 1u);
  ASSERT_EQ(a.corners.size(), 1u);
  EXPECT_EQ(a.corners[0].kind, Corner::kOcclusion);
  s.occlusion_jump_sigma = 3;  // 3 cm < 3 sqrt(2) cm
  EXPECT_EQ(Extractor(s, sick).Extract(step).corners.size(), 0u);
  s.occlusion_jump_sigma = 1;  // 3 cm > sqrt(2) cm
  EXPECT_EQ(Extractor(s, sick).Extract(step).corners.size(), 1u);
}

// A piece shorter than min_arm_length_m between two long ones keeps them from making their
// corner; drop_short_inner_pieces gives its points to them and the corner appears.
TEST(Extractor, ShortInnerPieceIsDropped) {
  std::vector<ProfilePoint> prof;
  int beam = 0;
  auto add = [&](double x, double z) {
    prof.push_back(LidarPoint(std::hypot(x, z), std::atan2(-x, z), beam++));
  };
  for (int k = 0; k < 40; ++k) add(0.8 - 0.02 * k, 1.0);  // z = 1, x 0.8 .. 0.02
  const Eigen::Vector2d d = 0.005 * Eigen::Vector2d(-1, 0.4).normalized();
  for (int k = 0; k < 8; ++k) add(k * d.x(), 1.0 + k * d.y());  // a 3.5 cm chamfer
  const Eigen::Vector2d e(7 * d.x(), 1.0 + 7 * d.y());
  for (int k = 1; k <= 40; ++k) add(e.x() - 0.0141 * k, e.y() + 0.0141 * k);  // 45 deg, back
  ExtractorOptions o = LidarOptions();
  o.split_c = 0;
  o.split_floor_m = 0.002;  // splits at both ends of the kink
  o.min_segment_points = 3;
  o.merge_probability = 0;
  o.min_arm_length_m = 0.05;
  const NoiseModel m = NoiseModel::Lidar(0.0005, 0, 0);
  const Features a = Extractor(o, m).Extract(prof);
  o.drop_short_inner_pieces = true;
  const Features b = Extractor(o, m).Extract(prof);
  EXPECT_EQ(a.segments.size(), 3u);
  EXPECT_EQ(a.corners.size(), 0u);
  ASSERT_EQ(b.segments.size(), 2u);
  ASSERT_EQ(b.corners.size(), 1u);
  EXPECT_LT((b.corners[0].position - Eigen::Vector2d(0, 1)).norm(), 0.05);
}

// min_segment_length_m keeps a piece of fewer than min_segment_points points when its chord is
// long enough: an arm seen at a slant by few beams.
TEST(Extractor, LongPieceOfFewPointsIsKept) {
  std::vector<ProfilePoint> prof;
  int beam = 0;
  for (int k = 0; k < 30; ++k) {  // z = 2, x from 0.6 to 0.02
    const double x = 0.6 - 0.02 * k;
    prof.push_back(LidarPoint(std::hypot(x, 2.0), std::atan2(-x, 2.0), beam++));
  }
  for (int k = 1; k <= 4; ++k) {  // then 4 points 0.12 m apart going back to z = 2.6
    const double x = 0.02 - 0.04 * k, z = 2.0 + 0.15 * k;
    prof.push_back(LidarPoint(std::hypot(x, z), std::atan2(-x, z), beam++));
  }
  ExtractorOptions o = LidarOptions();
  o.breakpoint_lambda_rad = 5 * M_PI / 180;
  const NoiseModel m = NoiseModel::Lidar(0.002, 0, 0);
  const Features a = Extractor(o, m).Extract(prof);
  o.min_segment_length_m = 0.3;
  const Features b = Extractor(o, m).Extract(prof);
  EXPECT_EQ(a.segments.size(), 1u);  // the slanted arm's piece (4 points) was dropped
  ASSERT_EQ(b.segments.size(), 2u);
  ASSERT_EQ(b.corners.size(), 1u);
  EXPECT_LT((b.corners[0].position - Eigen::Vector2d(0.02, 2.0)).norm(), 0.01);
}

// The extractor keeps its working buffers between profiles (nothing allocated per profile once
// they have grown): one extractor reused over profiles of different sizes and kinds gives
// exactly (bit for bit) what a fresh extractor gives for each profile.
TEST(Extractor, ReusedBuffersGiveTheSameFeatures) {
  auto same = [](const Features& a, const Features& b) {
    if (a.skipped != b.skipped || a.breakpoints.size() != b.breakpoints.size() ||
        a.segments.size() != b.segments.size() || a.corners.size() != b.corners.size())
      return false;
    for (size_t i = 0; i < a.breakpoints.size(); ++i) {
      if (a.breakpoints[i].before != b.breakpoints[i].before ||
          a.breakpoints[i].after != b.breakpoints[i].after ||
          a.breakpoints[i].near_before != b.breakpoints[i].near_before)
        return false;
    }
    for (size_t i = 0; i < a.segments.size(); ++i) {
      const Segment &x = a.segments[i], &y = b.segments[i];
      if (x.first != y.first || x.last != y.last || x.points != y.points ||
          x.line.alpha_rad != y.line.alpha_rad || x.line.rho_m != y.line.rho_m ||
          x.line.covariance != y.line.covariance || x.start != y.start || x.end != y.end)
        return false;
    }
    for (size_t i = 0; i < a.corners.size(); ++i) {
      const Corner &x = a.corners[i], &y = b.corners[i];
      if (x.kind != y.kind || x.position != y.position || x.theta1_rad != y.theta1_rad ||
          x.theta2_rad != y.theta2_rad || x.wild1 != y.wild1 || x.wild2 != y.wild2 ||
          x.covariance != y.covariance || x.segment1 != y.segment1 || x.segment2 != y.segment2)
        return false;
    }
    return true;
  };
  ExtractorOptions o = LidarOptions();
  o.break_column_gap = 1;
  o.occlusion_jump_sigma = 2;
  o.occlusion_min_incidence_rad = 10 * M_PI / 180;
  o.drop_short_inner_pieces = true;
  const NoiseModel sl = NoiseModel::StructuredLight(0.1, Eigen::Vector2d::Zero());
  Extractor reused_sl(o, sl), reused_lidar(o, Sick());
  int corners = 0;
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    for (const double d : {1.0, 4.0, 2.0}) {  // sizes change between calls
      const Room room{0.45 * d, d, 0.5 * d, 0.1 * d};
      const std::vector<ProfilePoint> p = StripeProfile(room, 0.1, seed);
      const Features a = reused_sl.Extract(p);
      EXPECT_TRUE(same(a, Extractor(o, sl).Extract(p))) << "seed " << seed << " d " << d;
      corners += static_cast<int>(a.corners.size());
    }
    const std::vector<ProfilePoint> q = LidarScan(Room(), Sick(), seed);
    const Features b = reused_lidar.Extract(q);
    EXPECT_TRUE(same(b, Extractor(o, Sick()).Extract(q))) << "seed " << seed;
    corners += static_cast<int>(b.corners.size());
  }
  EXPECT_GT(corners, 50);
}

}  // namespace
}  // namespace civnav::features
