#include "civnav/screen/config_io.h"

#include <gtest/gtest.h>

namespace civnav::screen {
namespace {

const char* const kCamera =
    "[camera_a]\n"
    "source = cam\n"
    "corners_px = 0 0  100 0  100 50  0 50\n"
    "corners_m = 0 0  1 0  1 0.5  0 0.5\n";

std::string ErrorOf(const std::string& text) {
  try {
    const Config c = Config::FromString(text, "c.ini");
    LoadCameraSettings(c, "camera_a");
    c.CheckAllUsed();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(CameraConfig, AbsentSectionIsNoCamera) {
  const Config c = Config::FromString("[other]\n", "c.ini");
  EXPECT_FALSE(LoadCameraSettings(c, "camera_b").has_value());
}

TEST(CameraConfig, CornersGiveTheHomographyAndDefaultsApply) {
  const Config c = Config::FromString(kCamera, "c.ini");
  const auto cam = LoadCameraSettings(c, "camera_a");
  ASSERT_TRUE(cam.has_value());
  EXPECT_EQ(cam->source, "cam");
  const Eigen::Vector2d uv = cam->homography.PixelToScreen({50, 25});
  EXPECT_NEAR(uv.x(), 0.5, 1e-12);
  EXPECT_NEAR(uv.y(), 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(cam->gate_m, 0.05);
  EXPECT_DOUBLE_EQ(cam->detector.threshold, DetectorOptions{}.threshold);
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(CameraConfig, MistakesNameFileSectionAndKey) {
  const std::string base = kCamera;
  EXPECT_NE(ErrorOf("[camera_a]\ncorners_px = 0 0 1 0 1 1 0 1\ncorners_m = 0 0 1 0 1 1 0 1\n")
                .find("c.ini: [camera_a] source: missing required key"),
            std::string::npos);
  // Collinear marks: no homography.
  EXPECT_NE(ErrorOf("[camera_a]\nsource = cam\ncorners_px = 0 0  1 1  2 2  3 3\n"
                    "corners_m = 0 0  1 0  1 1  0 1\n")
                .find("c.ini: [camera_a] corners_px:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "threshold = 1.5\n").find("c.ini: [camera_a] threshold:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "gate_m = 0\n").find("c.ini: [camera_a] gate_m:"), std::string::npos);
  EXPECT_NE(ErrorOf(base + "treshold = 0.4\n").find("c.ini: [camera_a] treshold: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "min_area_px = 50\nmax_area_px = 10\n").find("c.ini: [camera_a]"),
            std::string::npos);
}

}  // namespace
}  // namespace civnav::screen
