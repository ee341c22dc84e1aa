// Render spots on a realistic screen, detect them and map them back to metres.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

// A 0.6 m x 0.4 m screen (u in [-0.3, 0.3], v in [-0.2, 0.2]) seen by a pinhole camera (f = 700
// px, 640 x 480) behind it, 0.75 m away, yawed 8 degrees and pitched 5: a real perspective.
// The camera looks along the station's +z through the translucent screen from z = -0.75.
struct Scene {
  std::array<Eigen::Vector2d, 4> corners_px, corners_m;
};

Scene MakeScene() {
  const double kPi = 3.14159265358979323846;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(8.0 * kPi / 180, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(5.0 * kPi / 180, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();  // camera_R_station
  const Eigen::Vector3d t(0.0, 0.0, 0.75);            // station origin in the camera frame
  Scene s;
  s.corners_m = {Eigen::Vector2d(-0.3, -0.2), Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(0.3, 0.2),
                 Eigen::Vector2d(-0.3, 0.2)};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p = R * Eigen::Vector3d(s.corners_m[i].x(), s.corners_m[i].y(), 0) + t;
    s.corners_px[i] = Eigen::Vector2d(320 + 700 * p.x() / p.z(), 240 + 700 * p.y() / p.z());
  }
  return s;
}

TEST(EndToEnd, TwoSpotsBackToMetresWithinTwoTenthsOfAMillimetre) {
  const Scene scene = MakeScene();
  for (const auto& c : scene.corners_px) {  // the screen fills the image but is inside it
    ASSERT_GT(c.x(), 5.0);
    ASSERT_LT(c.x(), 634.0);
    ASSERT_GT(c.y(), 5.0);
    ASSERT_LT(c.y(), 474.0);
  }
  const Homography h = Homography::FromCorners(scene.corners_px, scene.corners_m);
  const std::vector<Eigen::Vector2d> lasers = {{-0.10, -0.02}, {-0.10, -0.12}};  // nominal

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);  // the module moves
  RenderOptions r;
  DetectorOptions o;
  double sum2 = 0.0, sigma_sum = 0.0;
  int n = 0;
  const int kFrames = 100;
  for (int f = 0; f < kFrames; ++f) {
    const Eigen::Vector2d shift(jitter(rng), jitter(rng));
    const std::vector<Eigen::Vector2d> truth = {lasers[0] + shift, lasers[1] + shift};
    r.seed = 500 + f;
    const auto img = RenderSpots(truth, h, r);
    const auto spots = DetectSpots(Gray8View(img, r.width, r.height), h, o);
    ASSERT_EQ(spots.size(), 2u) << "frame " << f;
    // Predicted from the nominal pose; the gate allows the module's motion.
    const Assignment a = AssignSpots(lasers, spots, 0.08);
    ASSERT_EQ(a.pairs.size(), 2u) << "frame " << f;
    for (const auto& [laser, det] : a.pairs) {
      sum2 += (spots[det].uv_m - truth[laser]).squaredNorm();
      sigma_sum += spots[det].sigma_m;
      ++n;
    }
  }
  const double rms_m = std::sqrt(sum2 / n);
  const Eigen::Matrix2d J = h.JacobianAt(Eigen::Vector2d(320, 240));
  std::printf(
      "[ measured ] end-to-end RMS error on the screen over %d spots: %.4f mm "
      "(%.3f mm/px at the image centre; reported sigma_m mean %.4f mm per axis)\n",
      n, 1e3 * rms_m, 1e3 * std::sqrt(std::abs(J.determinant())), 1e3 * sigma_sum / n);
  RecordProperty("rms_mm", std::to_string(1e3 * rms_m));
  EXPECT_LT(rms_m, 0.2e-3);
}

}  // namespace
}  // namespace civnav::screen
