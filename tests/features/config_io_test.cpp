#include "civnav/features/config_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace civnav::features {
namespace {

std::string Error(const std::string& text) {
  try {
    const Config c = Config::FromString(text, "corners.ini");
    LoadCornerSettings(c);
    c.CheckAllUsed();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LoadCornerSettings, LidarAdaptive) {
  const Config c = Config::FromString(
      "[noise]\nmodel = lidar\na_m = 0.01\nquantisation_m = 0.01\n"
      "[corners]\nthreshold = adaptive\nsplit_c = 4\nmin_corner_angle_deg = 45\n",
      "corners.ini");
  const CornerSettings s = LoadCornerSettings(c);
  c.CheckAllUsed();
  EXPECT_EQ(s.noise.kind, NoiseModel::Kind::kLidar);
  EXPECT_EQ(s.noise.a_m, 0.01);
  EXPECT_EQ(s.noise.quantisation_m, 0.01);
  EXPECT_TRUE(s.adaptive);
  EXPECT_EQ(s.options.split_c, 4);
  EXPECT_NEAR(s.options.min_corner_angle_rad, M_PI / 4, 1e-15);
  EXPECT_NEAR(s.options.breakpoint_lambda_rad, 10 * M_PI / 180, 1e-15);
}

TEST(LoadCornerSettings, StructuredLightFixed) {
  const Config c = Config::FromString(
      "[noise]\nmodel = structured_light\nsigma_px = 0.1\ncamera_centre_m = 0.1 0\n"
      "[corners]\nthreshold = fixed\nsplit_floor_m = 0.05\n",
      "corners.ini");
  const CornerSettings s = LoadCornerSettings(c);
  EXPECT_EQ(s.noise.kind, NoiseModel::Kind::kStructuredLight);
  EXPECT_EQ(s.noise.camera_centre_m.x(), 0.1);
  EXPECT_FALSE(s.adaptive);
  EXPECT_EQ(s.options.split_c, 0);
  EXPECT_EQ(s.options.split_floor_m, 0.05);
}

TEST(LoadCornerSettings, MistakesNameFileSectionAndKey) {
  const std::string lidar = "[noise]\nmodel = lidar\na_m = 0.01\n";
  EXPECT_EQ(Error(lidar + "[corners]\nthreshold = fixed\nsplit_c = 3\nsplit_floor_m = 0.05\n"),
            "corners.ini: [corners] split_c: is not used with threshold = fixed (the fixed "
            "baseline has c = 0)");
  EXPECT_NE(Error(lidar + "[corners]\nthreshold = fixed\n").find("[corners] split_floor_m"),
            std::string::npos);
  EXPECT_NE(Error(lidar + "[corners]\nthreshold = adaptive\nspilt_c = 3\n").find("spilt_c"),
            std::string::npos);
  EXPECT_NE(Error(lidar + "[corners]\nthreshold = adaptive\nmerge_probability = 1\n")
                .find("[corners] merge_probability"),
            std::string::npos);
  EXPECT_NE(Error("[noise]\nmodel = lidar\nsigma_px = 0.1\na_m = 0.01\n[corners]\n"
                  "threshold = adaptive\n")
                .find("[noise] sigma_px: is a structured_light key"),
            std::string::npos);
  EXPECT_NE(
      Error("[noise]\nmodel = sonar\n[corners]\nthreshold = adaptive\n").find("[noise] model"),
      std::string::npos);
  EXPECT_NE(Error("[noise]\nmodel = lidar\na_m = 0\n[corners]\nthreshold = adaptive\n")
                .find("corners.ini: [noise]"),
            std::string::npos);
  EXPECT_EQ(Error(lidar + "[corners]\nthreshold = adaptive\n"), "");
}

// The rules tuned on the synthetic rooms (docs/corners.md): off by default, read when given, and
// the shipped configs carry them.
TEST(LoadCornerSettings, OcclusionAndPieceRules) {
  const std::string lidar = "[noise]\nmodel = lidar\na_m = 0.01\n[corners]\nthreshold = adaptive\n";
  const CornerSettings d = LoadCornerSettings(Config::FromString(lidar, "corners.ini"));
  EXPECT_EQ(d.options.break_column_gap, 0);
  EXPECT_EQ(d.options.occlusion_jump_sigma, 0);
  EXPECT_EQ(d.options.occlusion_min_incidence_rad, 0);
  EXPECT_FALSE(d.options.drop_short_inner_pieces);
  EXPECT_EQ(d.options.min_segment_length_m, 0);
  const Config c = Config::FromString(
      lidar +
          "break_column_gap = 2\nocclusion_jump_sigma = 1.5\nocclusion_min_incidence_deg = 10\n"
          "drop_short_inner_pieces = true\nmin_segment_length_m = 0.2\n",
      "corners.ini");
  const CornerSettings s = LoadCornerSettings(c);
  c.CheckAllUsed();
  EXPECT_EQ(s.options.break_column_gap, 2);
  EXPECT_EQ(s.options.occlusion_jump_sigma, 1.5);
  EXPECT_NEAR(s.options.occlusion_min_incidence_rad, 10 * M_PI / 180, 1e-15);
  EXPECT_TRUE(s.options.drop_short_inner_pieces);
  EXPECT_EQ(s.options.min_segment_length_m, 0.2);
  EXPECT_NE(Error(lidar + "occlusion_min_incidence_deg = 90\n").find("occlusion_min_incidence_deg"),
            std::string::npos);
  EXPECT_NE(Error(lidar + "break_column_gap = -1\n").find("break_column_gap"), std::string::npos);
  for (const char* name : {"corners_lidar.ini", "corners_lidar_fixed.ini", "corners_sl.ini"}) {
    const Config shipped = Config::FromFile(std::string(CIVNAV_SOURCE_DIR) + "/config/" + name);
    const CornerSettings t = LoadCornerSettings(shipped);
    EXPECT_EQ(t.options.break_column_gap, 1) << name;
    EXPECT_EQ(t.options.occlusion_jump_sigma, 2) << name;
    EXPECT_NEAR(t.options.occlusion_min_incidence_rad, 10 * M_PI / 180, 1e-15) << name;
    EXPECT_TRUE(t.options.drop_short_inner_pieces) << name;
  }
}

}  // namespace
}  // namespace civnav::features
