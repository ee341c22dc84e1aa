#include "civnav/structured_light/profile.h"

#include "civnav/structured_light/camera_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <utility>
#include <vector>

#include "test_util.h"

namespace civnav::structured_light {
namespace {

using testing::Line;
using testing::StripeRow;

constexpr int kW = 640, kH = 480;

// The paper's form: laser 0.1 m above the camera, tilted down 20 deg.
LaserPlane Plane() { return LaserPlane::Paper(20 * M_PI / 180, 0.1); }

IntensityImage WallImage(const Camera& cam, const LaserPlane& plane, double wall_z,
                         std::vector<double>* rows, int width = kW, int height = kH) {
  rows->resize(width);
  for (int u = 0; u < width; ++u) (*rows)[u] = StripeRow(cam, plane, wall_z, u);
  return testing::Render(
      width, height, 20,
      [&](int u) {
        const double v = (*rows)[u];
        return std::isfinite(v) ? std::vector<Line>{{v, 1.5, 180}} : std::vector<Line>{};
      },
      4.0, 31);
}

ImageView View(const IntensityImage& im) {
  return ImageView{im.width, im.height, im.width, ImageView::Format::kGray8, im.data.data()};
}

ProfileSettings Settings() {
  ProfileSettings s;
  s.detector.expected_width_px = 3.5;
  return s;
}

TEST(Profile, AFlatWallGivesItsRangeWithinAFractionOfR) {
  const Camera cam(testing::DistortedCamera());
  ProfileBuilder b(cam, Plane(), Settings());
  for (double wall_z : {0.5, 1.0, 2.0}) {
    std::vector<double> rows;
    const IntensityImage im = WallImage(cam, Plane(), wall_z, &rows);
    Profile p;
    std::string e;
    ASSERT_TRUE(b.Build(View(im), &p, &e)) << e;
    EXPECT_EQ(p.columns, kW);
    int visible = 0;
    for (double v : rows) visible += std::isfinite(v) && v > 2 && v < kH - 3;
    EXPECT_GE(static_cast<int>(p.points.size()), visible - 2) << "wall " << wall_z;
    EXPECT_EQ(p.masked, 0);
    double sum2 = 0;
    for (const ProfilePoint& q : p.points) {
      ASSERT_TRUE(q.camera.allFinite());
      EXPECT_GT(q.resolution_m, 0);
      // A 0.2 px centre error moves the point by 0.2 r.
      EXPECT_NEAR(q.z_m, wall_z, 0.25 * q.resolution_m) << "u " << q.column;
      EXPECT_NEAR(q.v_px, rows[q.column], 0.25);
      EXPECT_NEAR(Plane().ToProfile(q.camera).y(), 0, 1e-9);
      sum2 += std::pow((q.z_m - wall_z) / q.resolution_m, 2);
    }
    EXPECT_LT(std::sqrt(sum2 / p.points.size()), 0.1);  // RMS in pixels of stripe shift
    EXPECT_EQ(p.columns,
              static_cast<int64_t>(p.points.size()) + p.empty + p.gated + p.masked + p.rejected);
  }
}

TEST(Profile, TheReferencePathGivesTheSameWallInRawColumns) {
  const Camera cam(testing::DistortedCamera());
  ProfileBuilder b(cam, Plane(), Settings());
  ReferenceSettings ref;
  ref.kernel_rows = 5;
  for (double wall_z : {0.5, 1.0}) {
    std::vector<double> rows;
    const IntensityImage im = WallImage(cam, Plane(), wall_z, &rows);
    Profile p;
    std::string e;
    ASSERT_TRUE(b.BuildReference(View(im), ref, &p, &e)) << e;
    EXPECT_EQ(p.columns, kW);
    EXPECT_GE(static_cast<int64_t>(p.points.size()), kW * 8 / 10) << "wall " << wall_z;
    double last_u = -1;
    for (const ProfilePoint& q : p.points) {
      EXPECT_EQ(q.column, std::lround(q.u_px));  // the raw column nearest u_px
      EXPECT_GE(q.u_px, last_u);                 // in order of u_px
      last_u = q.u_px;
      ASSERT_TRUE(q.camera.allFinite());
      // The paper's path is coarser (bilinear undistortion, box filter): within 1.5 r.
      EXPECT_NEAR(q.z_m, wall_z, 1.5 * q.resolution_m) << "u " << q.u_px;
      EXPECT_GT(q.width_px, 0);
    }
    EXPECT_EQ(p.columns,
              static_cast<int64_t>(p.points.size()) + p.empty + p.gated + p.masked + p.rejected);
  }
  ReferenceSettings bad;
  bad.kernel_rows = 4;  // even
  Profile p;
  std::string e;
  std::vector<double> rows;
  EXPECT_FALSE(b.BuildReference(View(WallImage(cam, Plane(), 1.0, &rows)), bad, &p, &e));
  EXPECT_FALSE(e.empty());
}

TEST(Profile, TheFirstImageSetsAnUnknownSizeAndAnotherSizeIsRefused) {
  CameraIntrinsics k = testing::DistortedCamera();
  k.width = k.height = 0;
  ProfileBuilder b(Camera(k), Plane(), Settings());
  EXPECT_TRUE(b.mask().valid.empty());
  std::vector<double> rows;
  const Camera sized(testing::DistortedCamera());
  const IntensityImage im = WallImage(sized, Plane(), 1.0, &rows);
  Profile p;
  std::string e;
  ASSERT_TRUE(b.Build(View(im), &p, &e)) << e;
  EXPECT_EQ(b.mask().valid.size(), static_cast<size_t>(kW) * kH);
  EXPECT_GT(p.points.size(), 500u);
  const IntensityImage small = testing::Render(
      320, 240, 20, [](int) { return std::vector<Line>{}; }, 0, 1);
  p.columns = -7;
  EXPECT_FALSE(b.Build(View(small), &p, &e));
  EXPECT_NE(e.find("differs from the camera's 640 x 480"), std::string::npos) << e;
  EXPECT_EQ(p.columns, -7);  // untouched
  ImageView bad = View(im);
  bad.data = nullptr;
  EXPECT_FALSE(b.Build(bad, &p, &e));
}

TEST(Profile, NoPointFromAFoldedPixel) {
  // A strong k3 folds the model: the image corners are masked.
  CameraIntrinsics k = testing::DistortedCamera();
  k.k1 = -0.2;
  k.k2 = 0;
  k.k3 = -0.5;
  k.p1 = k.p2 = 0;
  const Camera cam(k);
  ProfileBuilder b(cam, Plane(), Settings());
  ASSERT_GT(b.mask().masked, 0);
  // A stripe along row 30, across the masked top corners.
  const IntensityImage im = testing::Render(
      kW, kH, 20,
      [](int) {
        return std::vector<Line>{{30, 1.5, 180}};
      },
      0, 1);
  Profile p;
  std::string e;
  ASSERT_TRUE(b.Build(View(im), &p, &e)) << e;
  EXPECT_GT(p.masked, 0);
  for (const ProfilePoint& q : p.points) {
    EXPECT_TRUE(b.mask().at(q.column, static_cast<int>(std::lround(q.v_px))));
    EXPECT_TRUE(q.camera.allFinite());
  }
  int masked_columns = 0;
  for (int u = 0; u < kW; ++u) masked_columns += !b.mask().at(u, 30);
  EXPECT_EQ(p.masked, masked_columns);
}

TEST(Profile, TheRangeGateDropsAWallTooFar) {
  const Camera cam(testing::DistortedCamera());
  ProfileSettings s = Settings();
  s.max_range_m = 1.0;
  ProfileBuilder b(cam, Plane(), s);
  std::vector<double> rows;
  Profile p;
  std::string e;
  ASSERT_TRUE(b.Build(View(WallImage(cam, Plane(), 2.0, &rows)), &p, &e)) << e;
  EXPECT_TRUE(p.points.empty());
  EXPECT_GT(p.gated, 500);
  ASSERT_TRUE(b.Build(View(WallImage(cam, Plane(), 0.6, &rows)), &p, &e)) << e;
  EXPECT_GT(p.points.size(), 500u);
}

TEST(Profile, InvalidSettingsAreRefused) {
  ProfileSettings s;
  s.max_range_m = s.min_range_m;
  std::string e;
  EXPECT_FALSE(s.IsValid(&e));
  EXPECT_NE(e.find("range gate"), std::string::npos) << e;
  EXPECT_THROW(ProfileBuilder(Camera(testing::DistortedCamera()), Plane(), s),
               std::invalid_argument);
}

std::string ConfigError(const std::string& text) {
  try {
    const Config c = Config::FromString(text, "s.ini");
    LoadStripeSettings(c);
    c.CheckAllUsed();
  } catch (const civnav::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(StripeSettings, ReadsEverySectionStrictly) {
  const Config c = Config::FromString(
      "[detector]\nthreshold = 35\nexpected_width_px = 5\ncentre = gaussian\ncolour = red-green\n"
      "continuity_columns = 4\ncontinuity = path\nbreak_cost = 0.7\ngap_score = "
      "0.1\n[range]\nmin_m = 0.1\nmax_m = 8\n[reference]\nkernel_rows = 7\n"
      "[camera]\nfile = cam.yaml\n[laser]\nplane = 0.003,1,-0.018,-2.65e-02\n",
      "s.ini");
  const StripeSettings s = LoadStripeSettings(c);
  c.CheckAllUsed();
  EXPECT_EQ(s.profile.detector.threshold, 35);
  EXPECT_EQ(s.profile.detector.expected_width_px, 5);
  EXPECT_EQ(s.profile.detector.centre, DetectorSettings::Centre::kGaussian);
  EXPECT_EQ(s.profile.detector.colour.g, -1);
  EXPECT_EQ(s.profile.detector.continuity_columns, 4);
  EXPECT_EQ(s.profile.detector.continuity, DetectorSettings::Continuity::kPath);
  EXPECT_EQ(s.profile.detector.break_cost, 0.7);
  EXPECT_EQ(s.profile.detector.gap_score, 0.1);
  EXPECT_EQ(s.profile.min_range_m, 0.1);
  EXPECT_EQ(s.profile.max_range_m, 8);
  EXPECT_EQ(s.reference.kernel_rows, 7);
  EXPECT_EQ(s.camera.value_or(""), "cam.yaml");
  ASSERT_TRUE(s.plane);
  EXPECT_EQ(*s.plane, Eigen::Vector4d(0.003, 1, -0.018, -2.65e-02));
  // Nothing given: the defaults, no camera, no plane.
  const StripeSettings d = LoadStripeSettings(Config::FromString("", "e.ini"));
  EXPECT_EQ(d.profile.detector.threshold, DetectorSettings{}.threshold);
  EXPECT_FALSE(d.camera);
  EXPECT_FALSE(d.plane);
}

TEST(StripeSettings, ErrorsNameFileSectionAndKey) {
  EXPECT_NE(ConfigError("[detector]\nthreshhold = 3\n").find("s.ini: [detector] threshhold"),
            std::string::npos);
  EXPECT_NE(ConfigError("[detector]\ncentre = mean\n").find("s.ini: [detector] centre"),
            std::string::npos);
  EXPECT_NE(ConfigError("[detector]\ncolour = purple\n").find("[detector] colour"),
            std::string::npos);
  EXPECT_NE(ConfigError("[detector]\nthreshold = 300\n").find("[detector] threshold"),
            std::string::npos);
  EXPECT_NE(ConfigError("[range]\nmin_m = 2\nmax_m = 1\n").find("[range] max_m"),
            std::string::npos);
  EXPECT_NE(ConfigError("[reference]\nkernel_rows = 4\n").find("[reference] kernel_rows"),
            std::string::npos);
  EXPECT_NE(ConfigError("[laser]\nplane = 1,2,3\n").find("s.ini: [laser] plane: \"1,2,3\""),
            std::string::npos);
  EXPECT_NE(ConfigError("[laser]\nplane = 0,1,0,0\n").find("through the camera centre"),
            std::string::npos);
  EXPECT_NE(ConfigError("[camera]\nfiel = x\n").find("[camera] fiel"), std::string::npos);
  EXPECT_EQ(ConfigError("[detector]\nthreshold = 30\n"), "");
}

}  // namespace
}  // namespace civnav::structured_light

namespace civnav::structured_light {
namespace {

// The real Khera images through the transcribed calibration: the floor line is found in most
// columns, every point is finite, no pixel is masked.
TEST(Profile, RealKheraImagesGiveTheFloorLine) {
  const std::string dir = std::string(CIVNAV_DATA_DIR) + "/stripe/khera";
  if (!std::ifstream(dir + "/calib_transcribed.yaml"))
    GTEST_SKIP() << "real images absent: " << dir;
  ProfileSettings ps;
  ps.detector.threshold = 40;
  ps.detector.expected_width_px = 3;
  ps.detector.colour = *LaserColour::Parse("red-green", nullptr);
  ps.max_range_m = 5;
  // laser_plane_ABCD of calib_transcribed.yaml.
  ProfileBuilder b(Camera(LoadCamera(dir + "/calib_transcribed.yaml")),
                   LaserPlane(Eigen::Vector4d(0.04493705, -0.93709475, 0.3461706, -0.16562456)),
                   ps);
  // The least share of columns on the floor line: img0040 has blocks hiding the stripe, img0086
  // a red hose reel the detector takes in ~30 columns (docs/stripe.md), img0002 a few of those.
  for (const auto& [name, least] : std::vector<std::pair<const char*, double>>{
           {"img0002", 0.95}, {"img0040", 0.80}, {"img0086", 0.90}}) {
    const cv::Mat im = cv::imread(dir + "/" + name + ".jpg", cv::IMREAD_COLOR);
    ASSERT_FALSE(im.empty()) << name;
    const ImageView view{im.cols, im.rows, static_cast<int>(im.step), ImageView::Format::kBgr8,
                         im.data};
    Profile p;
    std::string e;
    ASSERT_TRUE(b.Build(view, &p, &e)) << e;
    EXPECT_EQ(p.masked, 0);
    int floor = 0;
    for (const ProfilePoint& q : p.points) {
      ASSERT_TRUE(q.camera.allFinite() && std::isfinite(q.resolution_m));
      floor += q.z_m > 0.45 && q.z_m < 0.62;
    }
    std::printf("%s: %d of %lld columns on the floor line\n", name, floor,
                static_cast<long long>(p.columns));
    EXPECT_GT(floor, least * p.columns) << name;
  }
}

}  // namespace
}  // namespace civnav::structured_light
