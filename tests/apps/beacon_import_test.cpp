// civnav-import plaza and rawlog, and civnav-export rawlog, on small files the tests write (and on
// the real data by reference, skipping with a reason when absent).
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "apps_test_util.h"
#include "civnav/runtime/validate.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::RunCmd;
using apps_test::WriteText;

// The events of a log, in file order.
struct Event {
  int64_t timestamp;
  std::string channel;
  std::vector<uint8_t> data;
};

std::vector<Event> ReadLog(const std::string& path) {
  std::vector<Event> out;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  if (!log.good()) return out;
  for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
    const auto* p = static_cast<const uint8_t*>(e->data);
    out.push_back({e->timestamp, e->channel, std::vector<uint8_t>(p, p + e->datalen)});
  }
  return out;
}

template <class T>
std::vector<T> Decode(const std::vector<Event>& events, const std::string& channel) {
  std::vector<T> out;
  for (const auto& e : events) {
    if (e.channel != channel) continue;
    T m;
    EXPECT_EQ(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
              static_cast<int>(e.data.size()));
    EXPECT_EQ(runtime::Validate(m), "") << channel;
    EXPECT_EQ(m.utime, e.timestamp) << channel;
    out.push_back(m);
  }
  return out;
}

void ExpectTimeOrdered(const std::vector<Event>& events) {
  for (size_t i = 1; i < events.size(); ++i) {
    ASSERT_LE(events[i - 1].timestamp, events[i].timestamp) << "event " << i;
  }
}

void WritePlazaFolder(const Dir& d) {
  apps_test::fs::create_directories(d.path / "site");
  WriteText(d / "site/S_DR.txt",
            "10.0 1.0 0.0\n"
            "# a comment\n"
            "10.2 1.0 1.5707963267948966\n"
            "10.4 bad 0\n"  // line 4
            "10.6 2.0 0\n");
  WriteText(d / "site/S_TD.txt",
            "10.1 2 5 7.5\n"
            "10.5 2 6 8.25\n"
            "10.3 2 5 7.0\n"  // filed late
            "10.5 3 6 1.0\n"  // another sender
            "10.7 2 6\n");    // line 5: too few fields
  WriteText(d / "site/S_GT.txt", "# t x y h\n9.9 1 2 0.5\n10.6 3 4 0.6\n");
  WriteText(d / "site/S_TL.txt", "5 10 20\n6 -1 -2\n");
}

TEST(ImportPlaza, WritesOdometryRangesAndGroundTruthInTimeOrder) {
  Dir d("import_plaza");
  WritePlazaFolder(d);
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + (d / "site") + " --out " + (d / "p.lcmlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("S_DR.txt:4: "), std::string::npos) << out;
  EXPECT_NE(out.find("S_TD.txt:5: "), std::string::npos) << out;
  EXPECT_NE(out.find("reordered 1"), std::string::npos) << out;
  EXPECT_NE(out.find("other senders skipped 1"), std::string::npos) << out;
  const auto events = ReadLog(d / "p.lcmlog");
  ExpectTimeOrdered(events);

  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 4u);  // the start and three steps
  // Starts at the first ground-truth pose, stamped at its time.
  EXPECT_EQ(odo[0].utime, 9900000);
  EXPECT_EQ(odo[0].dx_m, 0.0);
  EXPECT_DOUBLE_EQ(odo[0].x_m, 1.0);
  EXPECT_DOUBLE_EQ(odo[0].y_m, 2.0);
  EXPECT_DOUBLE_EQ(odo[0].theta_rad, 0.5);
  EXPECT_EQ(odo[1].utime, 10000000);
  EXPECT_DOUBLE_EQ(odo[1].x_m, 1.0 + std::cos(0.5));
  // The quarter turn: translation at the mid-step heading, in the robot frame (45 degrees).
  EXPECT_NEAR(odo[2].dx_m, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(odo[2].dy_m, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(odo[2].x_m, 1.0 + std::cos(0.5) + std::cos(0.5 + M_PI / 4), 1e-12);
  EXPECT_NEAR(odo[3].theta_rad, 0.5 + M_PI / 2, 1e-12);
  EXPECT_EQ(odo[3].utime, 10600000);

  const auto ranges = Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES");
  ASSERT_EQ(ranges.size(), 3u);
  EXPECT_EQ(ranges[0].utime, 10100000);
  EXPECT_EQ(ranges[1].utime, 10300000);  // the late line, in its place
  EXPECT_EQ(ranges[1].tag_id, -1);
  ASSERT_EQ(ranges[1].n_ranges, 1);
  EXPECT_EQ(ranges[1].ranges[0].beacon_id, 5);
  EXPECT_DOUBLE_EQ(ranges[1].ranges[0].range_m, 7.0);
  EXPECT_EQ(ranges[2].ranges[0].beacon_id, 6);

  const auto gt = Decode<pose2d_t>(events, "GT_POSE");
  ASSERT_EQ(gt.size(), 2u);
  EXPECT_EQ(gt[1].id, -1);
  EXPECT_DOUBLE_EQ(gt[1].y_m, 4.0);
  const auto map = Decode<beacon_map_t>(events, "GT_BEACONS");
  ASSERT_EQ(map.size(), 1u);
  ASSERT_EQ(map[0].n_beacons, 2);
  EXPECT_EQ(map[0].beacons[1].id, 6);
  EXPECT_DOUBLE_EQ(map[0].beacons[1].x_m, -1.0);
  EXPECT_EQ(map[0].utime, 9900000);
}

TEST(ImportPlaza, InitialPoseOverridesGroundTruthAndBadOptionsExit2) {
  Dir d("import_plaza_pose");
  WritePlazaFolder(d);
  const std::string base =
      std::string(IMPORT_EXE) + " plaza " + (d / "site") + " --out " + (d / "p.lcmlog");
  std::string out;
  ASSERT_EQ(RunCmd(base + " --initial-pose -1,0.5,3", &out), 0) << out;
  const auto odo = Decode<odometry_t>(ReadLog(d / "p.lcmlog"), "CIVNAV_ODOMETRY");
  ASSERT_FALSE(odo.empty());
  EXPECT_DOUBLE_EQ(odo[0].x_m, -1.0);
  EXPECT_DOUBLE_EQ(odo[0].y_m, 0.5);
  EXPECT_DOUBLE_EQ(odo[0].theta_rad, 3.0);
  EXPECT_EQ(RunCmd(base + " --initial-pose 1,2", &out), 2) << out;
  EXPECT_NE(out.find("--initial-pose"), std::string::npos) << out;
  EXPECT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + (d / "nothing") + " --out " + (d / "p.lcmlog"),
             &out),
      2)
      << out;
}

TEST(ImportPlaza, WithoutGroundTruthStartsAtOriginBeforeTheFirstStep) {
  Dir d("import_plaza_nogt");
  apps_test::fs::create_directories(d.path / "s");
  WriteText(d / "s/A_DR.txt", "5.0 1.0 0.0\n");
  WriteText(d / "s/A_TD.txt", "5.5 2 1 3.0\n");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + (d / "s") + " --out " + (d / "p.lcmlog"), &out),
      0)
      << out;
  const auto events = ReadLog(d / "p.lcmlog");
  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 2u);
  EXPECT_EQ(odo[0].utime, 4999999);
  EXPECT_EQ(odo[0].x_m, 0.0);
  EXPECT_DOUBLE_EQ(odo[1].x_m, 1.0);
  EXPECT_TRUE(Decode<pose2d_t>(events, "GT_POSE").empty());
  EXPECT_TRUE(Decode<beacon_map_t>(events, "GT_BEACONS").empty());
}

TEST(ImportPlaza, RealPlaza1) {
  const std::string folder = std::string(CIVNAV_DATA_DIR) + "/plaza1";
  if (!apps_test::fs::exists(folder + "/Plaza1_DR.txt")) {
    GTEST_SKIP() << "Plaza 1 not found at " << folder << " (the shared data folder is absent)";
  }
  Dir d("import_plaza1");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + folder + " --out " + (d / "p.lcmlog"), &out), 0)
      << out;
  const auto events = ReadLog(d / "p.lcmlog");
  ExpectTimeOrdered(events);
  const auto ranges = Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES");
  size_t n = 0;
  for (const auto& r : ranges) n += r.ranges.size();
  EXPECT_EQ(n, 3529u);
  EXPECT_EQ(Decode<odometry_t>(events, "CIVNAV_ODOMETRY").size(), 9658u);
  EXPECT_EQ(Decode<pose2d_t>(events, "GT_POSE").size(), 9658u);
  const auto map = Decode<beacon_map_t>(events, "GT_BEACONS");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_EQ(map[0].n_beacons, 4);
}

}  // namespace
}  // namespace civnav
