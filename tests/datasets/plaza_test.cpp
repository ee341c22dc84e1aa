#include "civnav/datasets/plaza.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace civnav::datasets::plaza {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(CIVNAV_BINARY_DIR) / "plaza_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void Write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(PlazaReaderTest, ReadsAllFourFilesSkippingCommentsAndReportingBadLines) {
  const fs::path dir = Fresh("four");
  Write(dir / "Site_DR.txt",
        "# time dist dtheta\n"
        "  1.0e+000\t  5.0e-001\t  0.0e+000\t\n"
        "\n"
        "2.0 0.5 x\n"  // line 4: bad
        "3.0 0.5 1.5707963267948966\n");
  Write(dir / "Site_TD.txt",
        "1.5 2.0000000000000000e+000 5.0000000000000000e+000 10.25\n"
        "1.6 2 1.5 3\n"  // line 2: fractional id
        "1.7 2 6 -1\n"   // line 3: negative range
        "1.8 2 6 12\n");
  Write(dir / "Site_GT.txt", "# t x y h\n0.5 1 2 0.25\n0.7 1 2\n");  // line 3: too few fields
  Write(dir / "Site_TL.txt", "# id x y\n5 10 -3\n6 1 1\n5 0 0\n");   // line 4: twice
  const Dataset d = ReadFolder(dir.string());
  EXPECT_EQ(d.name, "Site");
  ASSERT_EQ(d.odometry.size(), 2u);
  EXPECT_DOUBLE_EQ(d.odometry[0].t_s, 1.0);
  EXPECT_DOUBLE_EQ(d.odometry[0].distance_m, 0.5);
  EXPECT_DOUBLE_EQ(d.odometry[1].dtheta_rad, 1.5707963267948966);
  ASSERT_EQ(d.ranges.size(), 2u);
  EXPECT_EQ(d.ranges[0].sender_id, 2);
  EXPECT_EQ(d.ranges[0].beacon_id, 5);
  EXPECT_DOUBLE_EQ(d.ranges[0].range_m, 10.25);
  EXPECT_EQ(d.ranges[1].beacon_id, 6);
  ASSERT_TRUE(d.has_ground_truth());
  ASSERT_EQ(d.ground_truth.size(), 1u);
  EXPECT_DOUBLE_EQ(d.ground_truth[0].pose.theta_rad, 0.25);
  ASSERT_TRUE(d.has_survey());
  ASSERT_EQ(d.survey.size(), 2u);
  EXPECT_EQ(d.survey[1].id, 6);
  ASSERT_EQ(d.issues.size(), 5u);
  EXPECT_EQ(fs::path(d.issues[0].file).filename(), "Site_DR.txt");
  EXPECT_EQ(d.issues[0].line, 4);
  EXPECT_NE(d.issues[0].ToString().find("Site_DR.txt:4: "), std::string::npos);
  EXPECT_EQ(d.issues[1].line, 2);
  EXPECT_EQ(d.issues[2].line, 3);
  EXPECT_NE(d.issues[2].reason.find("negative range"), std::string::npos);
  EXPECT_EQ(d.issues[3].line, 3);
  EXPECT_EQ(d.issues[4].line, 4);
}

TEST(PlazaReaderTest, GroundTruthAndSurveyAreOptional) {
  const fs::path dir = Fresh("minimal");
  Write(dir / "X_DR.txt", "1 0.1 0\n");
  Write(dir / "X_TD.txt", "1 2 0 4\n");
  const Dataset d = ReadFolder(dir.string());
  EXPECT_FALSE(d.has_ground_truth());
  EXPECT_FALSE(d.has_survey());
  EXPECT_TRUE(d.issues.empty());
}

TEST(PlazaReaderTest, MissingOrAmbiguousFilesThrowNamingTheFolder) {
  const fs::path dir = Fresh("missing");
  Write(dir / "X_DR.txt", "1 0.1 0\n");
  try {
    ReadFolder(dir.string());
    FAIL() << "no *_TD.txt must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("_TD.txt"), std::string::npos) << e.what();
  }
  Write(dir / "X_TD.txt", "1 2 0 4\n");
  Write(dir / "Y_TD.txt", "1 2 0 4\n");
  EXPECT_THROW(ReadFolder(dir.string()), std::runtime_error);
  EXPECT_THROW(ReadFolder((dir / "nope").string()), std::runtime_error);
}

TEST(PlazaReaderTest, UtimeIsRoundedMicrosecondsOnTheDataSetsClock) {
  EXPECT_EQ(SecondsToUtime(3857.0534), 3857053400);
  EXPECT_EQ(SecondsToUtime(3.8570532019138336e+003), 3857053202);
  EXPECT_EQ(SecondsToUtime(0.0000004), 0);
  EXPECT_EQ(SecondsToUtime(0.0000005), 1);
}

TEST(PlazaReaderTest, IntegratesWithTheTranslationAtTheMidStepHeading) {
  // A quarter turn while moving 1 m: the translation points at 45 degrees.
  const std::vector<Pose> p = IntegrateOdometry({1, 2, 0}, {{0, 1.0, M_PI / 2}, {0, 2.0, 0}});
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NEAR(p[1].x_m, 1 + std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(p[1].y_m, 2 + std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(p[1].theta_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(p[2].x_m, 1 + std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(p[2].y_m, 2 + std::sqrt(0.5) + 2, 1e-12);
  // The heading wraps into (-pi, pi].
  const std::vector<Pose> q = IntegrateOdometry({0, 0, 3.0}, {{0, 0, 1.0}});
  EXPECT_NEAR(q[1].theta_rad, 4.0 - 2 * M_PI, 1e-12);
}

// The real Plaza 1: odometry integrated from the first ground-truth pose stays close to it
// (RMS 1.94 m, worst 4.45 m, measured), which checks both the mid-step rule and the start: a
// wrong start heading or a wrong sign of the heading change gives tens of metres.
TEST(PlazaReaderTest, RealPlaza1OdometryFollowsGroundTruth) {
  const fs::path dir = fs::path(CIVNAV_DATA_DIR) / "plaza1";
  if (!fs::exists(dir / "Plaza1_DR.txt")) {
    GTEST_SKIP() << "Plaza 1 not found at " << dir << " (the shared data folder is absent)";
  }
  const Dataset d = ReadFolder(dir.string());
  EXPECT_TRUE(d.issues.empty()) << d.issues.front().ToString();
  EXPECT_EQ(d.odometry.size(), 9657u);
  EXPECT_EQ(d.ranges.size(), 3529u);
  EXPECT_EQ(d.survey.size(), 4u);
  ASSERT_FALSE(d.ground_truth.empty());
  const std::vector<Pose> path = IntegrateOdometry(d.ground_truth.front().pose, d.odometry);
  // Compare at each ground-truth time with the odometry pose of the latest step before it.
  double worst = 0, sum_sq = 0;
  size_t k = 0;
  for (const auto& gt : d.ground_truth) {
    while (k < d.odometry.size() && d.odometry[k].t_s <= gt.t_s) ++k;
    const Pose& p = path[k];
    const double e = std::hypot(p.x_m - gt.pose.x_m, p.y_m - gt.pose.y_m);
    worst = std::max(worst, e);
    sum_sq += e * e;
  }
  const double rms = std::sqrt(sum_sq / static_cast<double>(d.ground_truth.size()));
  EXPECT_LT(rms, 2.5);
  EXPECT_LT(worst, 6.0);
  EXPECT_GT(worst, 0.1);  // real odometry is not ground truth
  std::printf("Plaza 1: odometry from the first ground-truth pose: RMS %.2f m, worst %.2f m\n", rms,
              worst);
}

}  // namespace
}  // namespace civnav::datasets::plaza
