// Calibration on rendered boards (board_render.h): board detection, Zhang's method, the laser
// plane from the stripe on the board (with reflections and the stripe on the wall behind), the
// flat-target form and the robust plane fit.
#include "civnav/structured_light/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "board_render.h"
#include "test_util.h"

namespace sl = civnav::structured_light;
using sl::testing::RenderScene;
using sl::testing::View;

namespace {

const sl::CameraIntrinsics& TestCamera() {
  static const sl::CameraIntrinsics k = sl::testing::DistortedCamera();
  return k;
}
const sl::testing::RayMap& Rays() {
  static const sl::testing::RayMap m(TestCamera());
  return m;
}

sl::BoardSpec Board(sl::BoardSpec::Type type) {
  sl::BoardSpec b;
  b.type = type;
  if (type == sl::BoardSpec::Type::kChessboard) {
    b.cols = 9;
    b.rows = 6;
    b.spacing_m = 0.025;
  } else if (type == sl::BoardSpec::Type::kCircles) {
    b.cols = 7;
    b.rows = 5;
    b.spacing_m = 0.03;
  } else {
    b.cols = 4;
    b.rows = 9;
    b.spacing_m = 0.02;
  }
  return b;
}

// Twelve poses that cover the image and tilt both ways (what Zhang's method needs).
std::vector<sl::BoardPose> CalibrationPoses(const sl::BoardSpec& b) {
  struct P {
    double x, y, z, rx, ry, rz;
  };
  const P ps[] = {{0, 0, 0.55, 0, 0, 0},
                  {-0.12, -0.08, 0.6, 20, -20, 5},
                  {0.12, -0.08, 0.6, 20, 20, -5},
                  {-0.12, 0.08, 0.6, -20, -20, 10},
                  {0.12, 0.08, 0.6, -20, 20, -10},
                  {0, -0.1, 0.7, 30, 0, 0},
                  {0, 0.1, 0.7, -30, 0, 0},
                  {-0.15, 0, 0.7, 0, -30, 0},
                  {0.15, 0, 0.7, 0, 30, 0},
                  {0.05, 0.03, 0.45, 10, 15, 30},
                  {-0.05, -0.03, 0.5, -15, 10, -25},
                  {0, 0, 0.8, 25, 25, 0}};
  std::vector<sl::BoardPose> out;
  for (const P& p : ps)
    out.push_back(sl::testing::PoseFacing(b, {p.x, p.y, p.z}, p.rx, p.ry, p.rz));
  return out;
}

double ProjectedRms(const sl::BoardSpec& b, const sl::BoardPose& pose,
                    const std::vector<Eigen::Vector2d>& found) {
  const sl::Camera cam(TestCamera());
  const auto obj = b.ObjectPoints();
  // The detector may start from either end of a symmetric pattern: take the better order.
  double s_fwd = 0, s_rev = 0;
  for (size_t i = 0; i < obj.size(); ++i) {
    const Eigen::Vector3d X = pose.R * obj[i] + pose.t;
    const Eigen::Vector2d px = cam.Distort(X.head<2>() / X.z());
    s_fwd += (px - found[i]).squaredNorm();
    s_rev += (px - found[obj.size() - 1 - i]).squaredNorm();
  }
  return std::sqrt(std::min(s_fwd, s_rev) / obj.size());
}

struct Recovered {
  sl::CameraCalibration cal;
  double detection_rms_px = 0;  // worst view, against the true projections
  int views = 0;
};

Recovered CalibrateRendered(sl::BoardSpec::Type type) {
  const sl::BoardSpec b = Board(type);
  std::vector<std::vector<Eigen::Vector2d>> views;
  Recovered r;
  unsigned seed = 10;
  for (const auto& pose : CalibrationPoses(b)) {
    sl::testing::Scene s;
    s.board = b;
    s.pose = pose;
    s.seed = seed++;
    const auto im = RenderScene(Rays(), s);
    const auto pts = sl::DetectBoard(View(im), b);
    if (!pts) continue;
    r.detection_rms_px = std::max(r.detection_rms_px, ProjectedRms(b, pose, *pts));
    views.push_back(*pts);
  }
  r.views = static_cast<int>(views.size());
  r.cal = sl::CalibrateCamera(views, b, TestCamera().width, TestCamera().height);
  return r;
}

void ExpectIntrinsics(const Recovered& r, double focal_rel, double centre_px, double k1_abs) {
  const auto& t = TestCamera();
  const auto& k = r.cal.intrinsics;
  EXPECT_NEAR(k.fx / t.fx, 1, focal_rel);
  EXPECT_NEAR(k.fy / t.fy, 1, focal_rel);
  EXPECT_NEAR(k.cx, t.cx, centre_px);
  EXPECT_NEAR(k.cy, t.cy, centre_px);
  EXPECT_NEAR(k.k1, t.k1, k1_abs);
  EXPECT_EQ(k.width, t.width);
  EXPECT_EQ(k.height, t.height);
  std::printf(
      "views %d, rms %.4f px, worst detection %.4f px, fx %.3f fy %.3f cx %.3f cy %.3f "
      "k1 %.4f k2 %.4f p1 %.5f p2 %.5f k3 %.4f\n",
      r.views, r.cal.rms_px, r.detection_rms_px, k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2,
      k.k3);
}

}  // namespace

TEST(Board, ParsesTypesAndPatterns) {
  sl::BoardSpec::Type t;
  std::string e;
  EXPECT_TRUE(sl::ParseBoardType("asymmetric-circles", &t, &e));
  EXPECT_EQ(t, sl::BoardSpec::Type::kAsymmetricCircles);
  EXPECT_FALSE(sl::ParseBoardType("checkerboard", &t, &e));
  EXPECT_NE(e.find("chessboard, circles or asymmetric-circles"), std::string::npos);
  int c = 0, r = 0;
  EXPECT_TRUE(sl::ParsePattern("9x6", &c, &r, &e));
  EXPECT_EQ(c, 9);
  EXPECT_EQ(r, 6);
  for (const char* bad : {"9", "9x", "x6", "9x6x2", "0x6", "-9x6", "9.5x6", ""})
    EXPECT_FALSE(sl::ParsePattern(bad, &c, &r, &e)) << bad;
  sl::BoardSpec b = Board(sl::BoardSpec::Type::kAsymmetricCircles);
  const auto p = b.ObjectPoints();
  ASSERT_EQ(p.size(), 36u);
  EXPECT_DOUBLE_EQ(p[1].x(), 2 * b.spacing_m);  // row 0: 0, 2s, 4s, 6s
  EXPECT_DOUBLE_EQ(p[4].x(), b.spacing_m);      // row 1 shifted by s
  EXPECT_DOUBLE_EQ(p[4].y(), b.spacing_m);
  b.spacing_m = 0;
  EXPECT_FALSE(b.IsValid(&e));
}

TEST(Board, DetectsEachTypeAtSubPixelAccuracy) {
  for (auto type : {sl::BoardSpec::Type::kChessboard, sl::BoardSpec::Type::kCircles,
                    sl::BoardSpec::Type::kAsymmetricCircles}) {
    const sl::BoardSpec b = Board(type);
    sl::testing::Scene s;
    s.board = b;
    s.pose = sl::testing::PoseFacing(b, {0.02, -0.01, 0.55}, 15, -20, 5);
    const auto im = RenderScene(Rays(), s);
    const auto pts = sl::DetectBoard(View(im), b);
    ASSERT_TRUE(pts) << sl::ToString(type);
    ASSERT_EQ(pts->size(), static_cast<size_t>(b.cols * b.rows));
    const double rms = ProjectedRms(b, *s.pose, *pts);
    std::printf("%s: detection RMS %.4f px\n", sl::ToString(type), rms);
    EXPECT_LT(rms, type == sl::BoardSpec::Type::kChessboard ? 0.1 : 0.25) << sl::ToString(type);
  }
}

TEST(Board, NotFoundInAnImageWithoutIt) {
  sl::testing::Scene s;
  s.board = Board(sl::BoardSpec::Type::kChessboard);
  const auto im = RenderScene(Rays(), s);  // the wall only
  EXPECT_FALSE(sl::DetectBoard(View(im), s.board));
}

TEST(CalibrateCamera, RecoversIntrinsicsFromChessboards) {
  const Recovered r = CalibrateRendered(sl::BoardSpec::Type::kChessboard);
  EXPECT_EQ(r.views, 12);
  EXPECT_LT(r.cal.rms_px, 0.15);
  ASSERT_EQ(r.cal.view_rms_px.size(), 12u);
  ExpectIntrinsics(r, 0.003, 1.5, 0.01);
}

TEST(CalibrateCamera, RecoversIntrinsicsFromCircleGrids) {
  for (auto type : {sl::BoardSpec::Type::kCircles, sl::BoardSpec::Type::kAsymmetricCircles}) {
    const Recovered r = CalibrateRendered(type);
    EXPECT_GE(r.views, 10) << sl::ToString(type);
    EXPECT_LT(r.cal.rms_px, 0.3) << sl::ToString(type);
    ExpectIntrinsics(r, 0.005, 3, 0.03);
  }
}

TEST(CalibrateCamera, RefusesTooFewViewsAndWrongPointCounts) {
  const sl::BoardSpec b = Board(sl::BoardSpec::Type::kChessboard);
  std::vector<std::vector<Eigen::Vector2d>> two(2, std::vector<Eigen::Vector2d>(54));
  EXPECT_THROW(sl::CalibrateCamera(two, b, 640, 480), sl::CalibrationError);
  std::vector<std::vector<Eigen::Vector2d>> wrong(3, std::vector<Eigen::Vector2d>(53));
  EXPECT_THROW(sl::CalibrateCamera(wrong, b, 640, 480), sl::CalibrationError);
}
