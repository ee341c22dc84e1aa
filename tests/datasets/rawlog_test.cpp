#include "civnav/datasets/rawlog.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <mrpt/core/Clock.h>

namespace civnav::datasets::rawlog {
namespace {

namespace fs = std::filesystem;

TEST(RawlogTest, TicksAndUtimesConvertExactlyAndAgreeWithMrptsClock) {
  const int64_t utime = 1209324233525187;  // a stamp of MRPT's RO-SLAM demo
  EXPECT_EQ(MrptTicksToUtime(UtimeToMrptTicks(utime)), utime);
  const mrpt::Clock::time_point t(mrpt::Clock::duration(UtimeToMrptTicks(utime)));
  EXPECT_NEAR(mrpt::Clock::toDouble(t), 1209324233.525187, 1e-6);
  EXPECT_EQ(MrptTicksToUtime(UtimeToMrptTicks(0) + 4), 0);  // rounds to the nearest us
  EXPECT_EQ(MrptTicksToUtime(UtimeToMrptTicks(0) + 5), 1);
}

TEST(RawlogTest, WriterAndReaderRoundTrip) {
  const fs::path dir = fs::path(CIVNAV_BINARY_DIR) / "rawlog_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* name : {"a.rawlog", "a.rawlog.gz"}) {
    const std::string path = (dir / name).string();
    {
      Writer w(path);
      // Ranges before any odometry get a zero increment first.
      w.AddBeaconRanges(1000, {{4, 2.5}, {9, 7.25}}, 0.1, "radio");
      w.AddOdometry(2000, {0.5, 0.0, 0.1}, {});
      w.AddOdometry(3000, {0.4, 0.01, -0.05}, {1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-6});
      w.AddBeaconRanges(3500, {{4, 2.0}}, 0.1, "radio");
      w.Close();
      EXPECT_EQ(w.entries_written(), 6);
    }
    const Contents c = Read(path);
    EXPECT_EQ(c.entries, 6);
    ASSERT_EQ(c.records.size(), 5u);
    EXPECT_EQ(c.records[0].kind, Kind::kOdometryIncrement);
    EXPECT_EQ(c.records[0].utime, 1000);
    EXPECT_EQ(c.records[0].pose.x_m, 0.0);
    EXPECT_EQ(c.records[1].kind, Kind::kBeaconRanges);
    ASSERT_EQ(c.records[1].ranges.size(), 2u);
    EXPECT_EQ(c.records[1].ranges[1].beacon_id, 9);
    EXPECT_DOUBLE_EQ(c.records[1].ranges[1].range_m, 7.25);
    EXPECT_NEAR(c.records[1].sigma_m, 0.1, 1e-7);
    EXPECT_EQ(c.records[1].sensor_label, "radio");
    EXPECT_NEAR(c.records[2].pose.theta_rad, 0.1, 1e-12);
    EXPECT_GT(c.records[2].covariance[0], 0.0);  // MRPT's default motion model
    EXPECT_TRUE(c.records[3].has_stamp);
    EXPECT_EQ(c.records[3].utime, 3000);
    // The fitted motion model keeps the heading variance and the trace of the x-y block (to
    // float precision).
    EXPECT_NEAR(c.records[3].covariance[8], 1e-6, 1e-12);
    EXPECT_NEAR(c.records[3].covariance[0] + c.records[3].covariance[4], 2e-4, 1e-10);
    EXPECT_EQ(c.records[4].utime, 3500);
  }
}

TEST(RawlogTest, BeaconTruthReportsBadLines) {
  const fs::path dir = fs::path(CIVNAV_BINARY_DIR) / "rawlog_test_truth";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "gt.txt")
      << "0 1 2 3 0 0\n1 x 2 3\n0 5 5 5\n2 1 1\n% not a comment\n3 4 5 6\n";
  std::vector<Issue> issues;
  const auto b = ReadBeaconTruth((dir / "gt.txt").string(), &issues);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[1].id, 3);
  EXPECT_DOUBLE_EQ(b[1].z_m, 6.0);
  ASSERT_EQ(issues.size(), 4u);
  EXPECT_EQ(issues[0].line, 2);
  EXPECT_EQ(issues[1].line, 3);  // id 0 twice
  EXPECT_THROW(ReadBeaconTruth((dir / "none.txt").string(), &issues), std::runtime_error);
  EXPECT_THROW(Read((dir / "none.rawlog").string()), std::runtime_error);
}

}  // namespace
}  // namespace civnav::datasets::rawlog
