// Calibration on rendered boards (board_render.h): board detection, Zhang's method, the laser
// plane from the stripe on the board (with reflections and the stripe on the wall behind), the
// flat-target form and the robust plane fit.
#include "civnav/structured_light/calibrate.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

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
const sl::testing::RayMap& Rays() { return sl::testing::DistortedCameraRays(); }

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

namespace {

// The laser of the laser tests: above the camera, tilted down 15 deg, slightly rolled.
const Eigen::Vector4d kLaser(0.05, std::cos(15 * M_PI / 180), -std::sin(15 * M_PI / 180), 0.08);

double NormalAngleDeg(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  const double c = std::abs(a.head<3>().normalized().dot(b.head<3>().normalized()));
  return std::acos(std::min(1.0, c)) * 180 / M_PI;
}
// Signed offset D of the plane normalised with D >= 0.
double Offset(const Eigen::Vector4d& p) { return std::abs(p[3]) / p.head<3>().norm(); }

struct LaserViews {
  std::vector<sl::IntensityImage> board, stripe;
  std::vector<sl::BoardPose> poses;
};

// Five board poses across the stripe; views 1 and 3 carry a bright reflection over half the
// board, and the laser also lights the wall 1.5 m away beside the board.
LaserViews RenderLaserViews(const sl::BoardSpec& b) {
  struct P {
    double x, z, rx, ry, rz;
  };
  const P ps[] = {{0, 0.5, 10, -25, 0},
                  {0.03, 0.6, -15, 0, 10},
                  {-0.03, 0.7, 5, 25, -5},
                  {0, 0.55, 20, 15, 0},
                  {0.02, 0.65, -10, -15, 5}};
  LaserViews out;
  unsigned seed = 100;
  int k = 0;
  for (const P& p : ps) {
    const auto pose = sl::testing::PoseOnPlane(b, kLaser, p.x, p.z, p.rx, p.ry, p.rz);
    auto pair = sl::testing::RenderLaserPair(Rays(), b, pose, kLaser, seed, k == 1 || k == 3);
    seed += 2;
    out.board.push_back(std::move(pair.board));
    out.stripe.push_back(std::move(pair.stripe));
    out.poses.push_back(pose);
    ++k;
  }
  return out;
}

sl::DetectorSettings LaserDetector() {
  sl::DetectorSettings d;
  d.threshold = 20;  // the stripe on black squares is 45 above the laser-off image
  d.expected_width_px = 4;
  return d;
}

}  // namespace

TEST(LaserPlane, FromTheStripeOnBoards) {
  const sl::BoardSpec b = Board(sl::BoardSpec::Type::kChessboard);
  const sl::Camera cam(TestCamera());
  const LaserViews lv = RenderLaserViews(b);
  std::vector<std::vector<Eigen::Vector3d>> views;
  int off_target = 0;
  for (size_t k = 0; k < lv.stripe.size(); ++k) {
    const auto pts = sl::DetectBoard(View(lv.board[k]), b);
    ASSERT_TRUE(pts) << k;
    const auto pose = sl::EstimateBoardPose(cam, b, *pts);
    ASSERT_TRUE(pose) << k;
    // The pose is the rendered one (a board seen from either end gives the same plane).
    EXPECT_LT(std::abs(pose->R.col(2).dot(lv.poses[k].R.col(2))), 1.0 + 1e-12);
    EXPECT_GT(std::abs(pose->R.col(2).dot(lv.poses[k].R.col(2))), std::cos(0.2 * M_PI / 180));
    const sl::ImageView bv = View(lv.board[k]);
    const auto I = sl::StripeIntensity(View(lv.stripe[k]), &bv, sl::LaserColour{});
    const auto s =
        sl::StripePointsOnTarget(cam, I, LaserDetector(), sl::BoardTarget(*pose, b, b.spacing_m));
    EXPECT_GT(s.points.size(), 100u) << k;
    off_target += s.off_target;
    views.push_back(s.points);
  }
  std::printf("stripe points off the board: %d\n", off_target);
  EXPECT_GT(off_target, 500);  // the stripe on the wall beside the board, every view
  const sl::PlaneFit fit = sl::FitLaserPlane(views);
  const double angle = NormalAngleDeg(fit.abcd, kLaser);
  std::printf(
      "normal error %.4f deg, offset error %.4f mm, rms %.4f mm, inliers %d, outliers %d "
      "(views: %d %d %d %d %d)\n",
      angle, (Offset(fit.abcd) - Offset(kLaser)) * 1e3, fit.rms_m * 1e3, fit.inliers, fit.outliers,
      fit.view_outliers[0], fit.view_outliers[1], fit.view_outliers[2], fit.view_outliers[3],
      fit.view_outliers[4]);
  EXPECT_LT(angle, 1.0);
  EXPECT_LT(angle, 0.2);
  EXPECT_NEAR(Offset(fit.abcd), Offset(kLaser), 0.5e-3);
  EXPECT_GE(fit.abcd[3], 0);
  EXPECT_NEAR(fit.abcd.head<3>().norm(), 1, 1e-12);
  EXPECT_LT(fit.rms_m, 0.7e-3);
  EXPECT_EQ(fit.views_used, 5);
  // The reflection views lose points to the fit, the clean views (almost) none.
  EXPECT_GT(fit.view_outliers[1] + fit.view_outliers[3], 20);
  EXPECT_LT(fit.view_outliers[0] + fit.view_outliers[2] + fit.view_outliers[4], 10);
  // Without the robust step the reflection pulls the plane away.
  std::vector<Eigen::Vector3d> all;
  for (const auto& v : views) all.insert(all.end(), v.begin(), v.end());
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : all) c += x;
  c /= all.size();
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& x : all) S += (x - c) * (x - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  Eigen::Vector4d plain;
  plain << es.eigenvectors().col(0), -es.eigenvectors().col(0).dot(c);
  std::printf("plain least squares: normal error %.4f deg\n", NormalAngleDeg(plain, kLaser));
  EXPECT_GT(NormalAngleDeg(plain, kLaser), 3 * angle);
}

TEST(LaserPlane, FromAFlatTargetAtKnownDistances) {
  const sl::Camera cam(TestCamera());
  std::vector<std::vector<Eigen::Vector3d>> views;
  unsigned seed = 300;
  for (double z : {0.5, 0.7, 0.9}) {
    sl::testing::Scene s;
    s.wall_z_m = z;  // the target fills the view
    s.laser = kLaser;
    s.seed = seed++;
    const auto im = RenderScene(Rays(), s);
    sl::DetectorSettings d = LaserDetector();
    d.threshold = 120;  // the wall is at 90
    const auto pts = sl::StripePointsOnTarget(cam, im, d, sl::FlatTarget(z));
    EXPECT_GT(pts.points.size(), 600u);
    EXPECT_EQ(pts.off_target, 0);
    views.push_back(pts.points);
  }
  const sl::PlaneFit fit = sl::FitLaserPlane(views);
  std::printf("flat target: normal error %.4f deg, offset error %.4f mm, rms %.4f mm\n",
              NormalAngleDeg(fit.abcd, kLaser), (Offset(fit.abcd) - Offset(kLaser)) * 1e3,
              fit.rms_m * 1e3);
  EXPECT_LT(NormalAngleDeg(fit.abcd, kLaser), 0.2);
  EXPECT_NEAR(Offset(fit.abcd), Offset(kLaser), 0.5e-3);
  EXPECT_THROW(sl::FlatTarget(0), std::invalid_argument);
}

TEST(LaserPlane, RobustFitRejectsOutliersAndRefusesOneLine) {
  // Points on four lines of a known plane, 0.2 mm noise, and 25% outliers up to 5 cm off it.
  const Eigen::Vector4d truth =
      Eigen::Vector4d(0.1, 0.9, -0.3, 0.07) / Eigen::Vector3d(0.1, 0.9, -0.3).norm();
  const Eigen::Vector3d n = truth.head<3>();
  const Eigen::Vector3d o = -truth[3] * n;
  const Eigen::Vector3d e1 = n.cross(Eigen::Vector3d::UnitZ()).normalized(), e2 = n.cross(e1);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 2e-4);
  std::uniform_real_distribution<double> off(-0.05, 0.05), along(-0.15, 0.15);
  std::vector<std::vector<Eigen::Vector3d>> views(4);
  int injected = 0;
  for (int v = 0; v < 4; ++v) {
    const double a = v * 0.5;
    const Eigen::Vector3d dir = std::cos(a) * e1 + std::sin(a) * e2;
    const Eigen::Vector3d base = o + (0.4 + 0.1 * v) * e2;
    for (int i = 0; i < 200; ++i) {
      Eigen::Vector3d X = base + along(rng) * dir + noise(rng) * n;
      if (i % 4 == 0) {
        double d = off(rng);
        if (std::abs(d) < 0.005) d = 0.01;
        X += d * n;
        ++injected;
      }
      views[v].push_back(X);
    }
  }
  const sl::PlaneFit fit = sl::FitLaserPlane(views);
  EXPECT_LT(NormalAngleDeg(fit.abcd, truth), 0.1);
  EXPECT_NEAR(fit.abcd[3], truth[3], 2e-4);
  EXPECT_EQ(fit.outliers, injected);
  EXPECT_NEAR(fit.rms_m, 2e-4, 5e-5);
  // The same seed gives the same plane.
  EXPECT_EQ(sl::FitLaserPlane(views).abcd, fit.abcd);
  // One view: one line, no plane.
  EXPECT_THROW(sl::FitLaserPlane({views[0]}), sl::CalibrationError);
  // Two views on the same line: still one line.
  EXPECT_THROW(sl::FitLaserPlane({views[0], views[0]}), sl::CalibrationError);
  EXPECT_THROW(sl::FitLaserPlane({{}}), sl::CalibrationError);
}
