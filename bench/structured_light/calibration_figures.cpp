// The figure of docs/stripe.md, "Calibration": a rendered laser-calibration view (a chessboard on
// the stripe, a reflection over half the board, the stripe on the wall beside it) with what
// sl-calibrate's steps make of it: the board's corners, the stripe points on the board that the
// plane fit keeps (green) and drops (red: the reflection), and those off the board (yellow).
//   civnav_calibration_figures DIR   writes DIR/calibration_laser_view.png
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "board_render.h"

namespace sl = civnav::structured_light;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: civnav_calibration_figures DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const auto& rays = sl::testing::DistortedCameraRays();
  const sl::Camera cam(sl::testing::DistortedCamera());
  sl::BoardSpec b;
  b.cols = 9;
  b.rows = 6;
  b.spacing_m = 0.025;
  const Eigen::Vector4d laser(0.05, std::cos(15 * M_PI / 180), -std::sin(15 * M_PI / 180), 0.08);
  // Two poses (a plane needs two), the first drawn; the same scenes as the tests.
  struct P {
    double x, z, rx, ry, rz;
    bool reflection;
  };
  const P ps[] = {{0.03, 0.6, -15, 0, 10, true}, {0, 0.5, 10, -25, 0, false}};
  std::vector<std::vector<Eigen::Vector3d>> views;
  std::vector<sl::StripeOnTarget> stripes;
  std::vector<sl::IntensityImage> shown;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  unsigned seed = 7;
  for (const P& p : ps) {
    const auto pair = sl::testing::RenderLaserPair(
        rays, b, sl::testing::PoseOnPlane(b, laser, p.x, p.z, p.rx, p.ry, p.rz), laser, seed,
        p.reflection);
    seed += 2;
    const sl::IntensityImage& off = pair.board;
    const sl::IntensityImage& on = pair.stripe;
    const auto pts = sl::DetectBoard(sl::testing::View(off), b);
    if (!pts) return 1;
    const auto pose = sl::EstimateBoardPose(cam, b, *pts);
    if (!pose) return 1;
    const sl::ImageView bv = sl::testing::View(off);
    sl::DetectorSettings d;
    d.threshold = 20;
    const auto I = sl::StripeIntensity(sl::testing::View(on), &bv, sl::LaserColour{});
    stripes.push_back(sl::StripePointsOnTarget(cam, I, d, sl::BoardTarget(*pose, b, b.spacing_m)));
    views.push_back(stripes.back().points);
    shown.push_back(on);
    corners.push_back(*pts);
  }
  const sl::PlaneFit fit = sl::FitLaserPlane(views);
  const sl::IntensityImage& im = shown[0];
  cv::Mat grey(im.height, im.width, CV_8UC1, const_cast<uint8_t*>(im.data.data())), out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  for (const auto& c : corners[0]) cv::circle(out, cv::Point2d(c.x(), c.y()), 3, {255, 128, 0}, 1);
  // Every detected centre of the first view: on the board (inlier or outlier) or off it.
  const Eigen::Vector3d n = fit.abcd.head<3>();
  for (size_t i = 0; i < stripes[0].points.size(); ++i) {
    const bool in = std::abs(n.dot(stripes[0].points[i]) + fit.abcd[3]) <= 0.002;
    const auto& px = stripes[0].pixels[i];
    cv::circle(out, cv::Point2d(px.x(), px.y()), 1,
               in ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 255), -1);
  }
  for (const auto& px : stripes[0].off_target_pixels)
    cv::circle(out, cv::Point2d(px.x(), px.y()), 1, {0, 220, 220}, -1);
  const std::string path = dir + "/calibration_laser_view.png";
  if (!cv::imwrite(path, out)) return 1;
  std::printf(
      "wrote %s: %zu points on the board (%d outliers of the fit in this view), %d off it; "
      "plane %.6f,%.6f,%.6f,%.6f rms %.3f mm\n",
      path.c_str(), stripes[0].points.size(), fit.view_outliers[0], stripes[0].off_target,
      fit.abcd[0], fit.abcd[1], fit.abcd[2], fit.abcd[3], fit.rms_m * 1e3);
  return 0;
}
