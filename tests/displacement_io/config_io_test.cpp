#include "civnav/displacement/config_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace civnav::displacement {
namespace {

std::string PaperText() {
  std::ifstream in(std::string(CIVNAV_SOURCE_DIR) + "/config/displacement_paper.ini");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Replace(std::string t, const std::string& from, const std::string& to) {
  const auto pos = t.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) t.replace(pos, from.size(), to);
  return t;
}

// The screen cameras' sections are read by civnav::screen, not here.
void SkipCameras(const Config& c) {
  c.DeclareOptionalSection("camera_a");
  c.DeclareOptionalSection("camera_b");
}

std::string ErrorOf(const std::string& text) {
  try {
    const Config c = Config::FromString(text, "t.ini");
    LoadEstimatorSettings(c);
    SkipCameras(c);
    c.CheckAllUsed();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigIo, PaperConfigGivesThePaperGeometry) {
  const Config c = Config::FromString(PaperText(), "paper.ini");
  const EstimatorSettings s = LoadEstimatorSettings(c);
  SkipCameras(c);
  EXPECT_NO_THROW(c.CheckAllUsed());
  EXPECT_EQ(s.modules, 1);
  ASSERT_EQ(s.geometry.lasers_a.size(), 2u);
  ASSERT_EQ(s.geometry.lasers_b.size(), 2u);
  EXPECT_DOUBLE_EQ(s.geometry.lasers_a[1].origin_m.y(), 0.9);
  EXPECT_DOUBLE_EQ(s.geometry.lasers_b[0].direction.z(), -1.0);
  EXPECT_DOUBLE_EQ(s.geometry.nominal_distance_m, 100.0);
  EXPECT_FALSE(s.geometry.distance_meter.has_value());
  EXPECT_DOUBLE_EQ(s.start[kZ], 100.0);
  EXPECT_DOUBLE_EQ(s.solver.z_prior_sigma_m, 0.05);
  EXPECT_TRUE(s.ekf_enabled);
  EXPECT_DOUBLE_EQ(s.ekf.process_noise_density[kZ], 0.0);
  ASSERT_EQ(s.mounts.size(), 1u);
  EXPECT_TRUE(s.mounts[0].isApprox(Eigen::Isometry3d::Identity()));
}

TEST(ConfigIo, ImpossibleGeometryNamesSectionAndKey) {
  const std::string t = PaperText();
  EXPECT_NE(ErrorOf(Replace(t, "direction = 0 0 1            ;", "direction = 0 0 -1            ;"))
                .find("t.ini: [laser_a0] direction: must point towards screen B"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Replace(t, "direction = 0 0 1            ;", "direction = 0 0 0            ;"))
                .find("t.ini: [laser_a0] direction: is the zero vector"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Replace(t, "z_prior_sigma_m = 0.05", "z_prior_sigma_m = 0"))
                .find("t.ini: [solver] z_prior_sigma_m: 0 disables the z prior"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Replace(t, "method = gauss-newton", "method = newton"))
                .find("t.ini: [solver] method:"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(t + "\n[chain]\nmount_1 = 0 0 0 0 0 0\n").find("t.ini: [chain] mount_1: unknown key"),
      std::string::npos);
  EXPECT_NE(ErrorOf(t + "\n[laser_a5]\norigin_m = 0 0 0\ndirection = 0 0 1\n").find("laser_a5"),
            std::string::npos);
}

// The consistency test is a probability, the same for the solver and the EKF; the old chi-square
// threshold key is an error that names its replacement.
TEST(ConfigIo, GateIsAProbability) {
  const std::string t = PaperText();
  {
    const Config c = Config::FromString(t, "paper.ini");
    const EstimatorSettings s = LoadEstimatorSettings(c);
    EXPECT_DOUBLE_EQ(s.solver.gate_probability, 0.999);
    EXPECT_DOUBLE_EQ(s.ekf.gate_probability, 0.999);
  }
  {
    const Config c =
        Config::FromString(Replace(t, "gate_probability = 0.999", "gate_probability = 0"), "t.ini");
    const EstimatorSettings s = LoadEstimatorSettings(c);
    EXPECT_DOUBLE_EQ(s.solver.gate_probability, 0.0);  // disabled
    EXPECT_DOUBLE_EQ(s.ekf.gate_probability, 0.0);
  }
  EXPECT_NE(ErrorOf(Replace(t, "gate_probability = 0.999", "gate_probability = 1"))
                .find("t.ini: [solver] gate_probability:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Replace(t, "gate_probability = 0.999", "gate_probability = -0.5"))
                .find("t.ini: [solver] gate_probability:"),
            std::string::npos);
  const std::string old = ErrorOf(Replace(t, "gate_probability = 0.999", "gate_chi2 = 13.8155"));
  EXPECT_NE(old.find("t.ini: [solver] gate_chi2: replaced by gate_probability"), std::string::npos)
      << old;
}

TEST(ConfigIo, DistanceMeterAndMountsAreRead) {
  std::string t = Replace(PaperText(), "modules = 1 ", "modules = 3 ");
  t += "\n[distance_meter]\norigin_m = 0 0 0\ndirection = 0 0 2\n"
       "[chain]\nmount_2 = 0 0 0.5 0 0 0\n";
  const Config c = Config::FromString(t, "t.ini");
  const EstimatorSettings s = LoadEstimatorSettings(c);
  SkipCameras(c);
  EXPECT_NO_THROW(c.CheckAllUsed());
  ASSERT_TRUE(s.geometry.distance_meter.has_value());
  EXPECT_DOUBLE_EQ(s.geometry.distance_meter->direction.z(), 1.0);  // normalised
  ASSERT_EQ(s.mounts.size(), 3u);
  EXPECT_TRUE(s.mounts[1].isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_DOUBLE_EQ(s.mounts[2].translation().z(), 0.5);
}

TEST(ConfigIo, ModulesMayHaveTheirOwnDistanceAndDistanceMeter) {
  std::string t = Replace(PaperText(), "modules = 1 ", "modules = 3 ");
  t += "\n[distance_meter]\nenabled = false\norigin_m = 0 0 0\ndirection = 0 0 1\n"
       "[module_1]\nnominal_distance_m = 80\ndistance_meter = true\n";
  const Config c = Config::FromString(t, "t.ini");
  const EstimatorSettings s = LoadEstimatorSettings(c);
  SkipCameras(c);
  EXPECT_NO_THROW(c.CheckAllUsed());
  ASSERT_EQ(s.module_geometry.size(), 3u);
  EXPECT_FALSE(s.module_geometry[0].distance_meter.has_value());
  EXPECT_TRUE(s.module_geometry[1].distance_meter.has_value());
  EXPECT_FALSE(s.module_geometry[2].distance_meter.has_value());
  EXPECT_DOUBLE_EQ(s.module_geometry[1].nominal_distance_m, 80.0);
  EXPECT_DOUBLE_EQ(s.module_geometry[2].nominal_distance_m, 100.0);
  EXPECT_DOUBLE_EQ(s.module_start[1][kZ], 80.0);
  EXPECT_DOUBLE_EQ(s.module_start[0][kZ], 100.0);

  const std::string base = Replace(PaperText(), "modules = 1 ", "modules = 3 ");
  EXPECT_NE(
      ErrorOf(base + "\n[module_1]\ndistance_meter = true\n")
          .find("t.ini: [module_1] distance_meter: is true, but there is no [distance_meter]"),
      std::string::npos);
  EXPECT_NE(ErrorOf(base + "\n[module_1]\nnominal_distance_m = -3\n")
                .find("t.ini: [module_1] nominal_distance_m:"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + "\n[module_3]\nnominal_distance_m = 90\n").find("module_3"),
            std::string::npos);  // modules 0..2 only
  EXPECT_NE(ErrorOf(base + "\n[module_0]\nnominal_distanc_m = 90\n")
                .find("t.ini: [module_0] nominal_distanc_m: unknown key"),
            std::string::npos);
}

}  // namespace
}  // namespace civnav::displacement
