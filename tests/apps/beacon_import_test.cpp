// civnav-import plaza and rawlog, and civnav-export rawlog, on small files the tests write (and on
// the real data by reference, skipping with a reason when absent).
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>

#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPosePDFGaussian.h>
#include <mrpt/serialization/CArchive.h>
#include <civnav/range_profile_t.hpp>

#include "apps_test_util.h"
#include "civnav/runtime/validate.h"
#include "log_events.h"
#include "valid_messages.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::RunCmd;
using apps_test::WriteText;

using apps_test::Event;

std::vector<Event> ReadLog(const std::string& path) { return apps_test::ReadEvents(path); }

template <class T>
std::vector<T> Decode(const std::vector<Event>& events, const std::string& channel) {
  const std::vector<T> out = apps_test::ValidMessages<T>(events, channel);
  size_t i = 0;
  for (const auto& e : events) {  // each event stamped with its message's utime
    if (e.channel == channel) EXPECT_EQ(out[i++].utime, e.timestamp) << channel;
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

// Degrading changes the odometry only, the same way for the same seed.
TEST(ImportPlaza, DegradeOdometryIsSeededAndChangesOnlyOdometry) {
  Dir d("import_plaza_degrade");
  WritePlazaFolder(d);
  const std::string base = std::string(IMPORT_EXE) + " plaza " + (d / "site") + " --out ";
  std::string out;
  ASSERT_EQ(RunCmd(base + (d / "plain.lcmlog"), &out), 0) << out;
  ASSERT_EQ(RunCmd(base + (d / "a.lcmlog") + " --degrade-odometry 3", &out), 0) << out;
  ASSERT_EQ(RunCmd(base + (d / "b.lcmlog") + " --degrade-odometry 3", &out), 0) << out;
  ASSERT_EQ(RunCmd(base + (d / "c.lcmlog") + " --degrade-odometry 4", &out), 0) << out;
  EXPECT_EQ(apps_test::ReadText(d / "a.lcmlog"), apps_test::ReadText(d / "b.lcmlog"));
  const auto plain = ReadLog(d / "plain.lcmlog");
  const auto a = ReadLog(d / "a.lcmlog");
  const auto c = ReadLog(d / "c.lcmlog");
  ASSERT_EQ(plain.size(), a.size());
  for (size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain[i].channel, a[i].channel);
    EXPECT_EQ(plain[i].timestamp, a[i].timestamp);
    if (plain[i].channel != "CIVNAV_ODOMETRY") {
      EXPECT_EQ(plain[i].data, a[i].data) << i;
    }
  }
  const auto po = Decode<odometry_t>(plain, "CIVNAV_ODOMETRY");
  const auto ao = Decode<odometry_t>(a, "CIVNAV_ODOMETRY");
  const auto co = Decode<odometry_t>(c, "CIVNAV_ODOMETRY");
  ASSERT_EQ(po.size(), ao.size());
  EXPECT_EQ(ao[0].x_m, po[0].x_m);  // the same start
  for (size_t i = 1; i < po.size(); ++i) {
    EXPECT_NE(ao[i].dtheta_rad, po[i].dtheta_rad) << i;
    EXPECT_NE(ao[i].dtheta_rad, co[i].dtheta_rad) << i;
    // The pose stays the composition of the (degraded) increments.
    const double c0 = std::cos(ao[i - 1].theta_rad), s0 = std::sin(ao[i - 1].theta_rad);
    EXPECT_NEAR(ao[i].x_m, ao[i - 1].x_m + c0 * ao[i].dx_m - s0 * ao[i].dy_m, 1e-12);
  }
  EXPECT_EQ(RunCmd(base + (d / "x.lcmlog") + " --degrade-odometry -1", &out), 2) << out;
}

// On Plaza 1 the model drifts the odometry by about 30 m (docs/beacons.md).
TEST(ImportPlaza, RealPlaza1DegradedDriftsAboutThirtyMetres) {
  const std::string folder = std::string(CIVNAV_DATA_DIR) + "/plaza1";
  if (!apps_test::fs::exists(folder + "/Plaza1_DR.txt")) {
    GTEST_SKIP() << "Plaza 1 not found at " << folder << " (the shared data folder is absent)";
  }
  Dir d("import_plaza1_degrade");
  std::string out;
  const std::string base = std::string(IMPORT_EXE) + " plaza " + folder + " --out ";
  ASSERT_EQ(RunCmd(base + (d / "p.lcmlog"), &out), 0) << out;
  const auto plain = Decode<odometry_t>(ReadLog(d / "p.lcmlog"), "CIVNAV_ODOMETRY");
  for (int seed = 1; seed <= 3; ++seed) {
    ASSERT_EQ(RunCmd(base + (d / "g.lcmlog") + " --degrade-odometry " + std::to_string(seed), &out),
              0)
        << out;
    const auto deg = Decode<odometry_t>(ReadLog(d / "g.lcmlog"), "CIVNAV_ODOMETRY");
    ASSERT_EQ(deg.size(), plain.size());
    double worst = 0;
    for (size_t i = 0; i < deg.size(); ++i) {
      worst = std::max(worst, std::hypot(deg[i].x_m - plain[i].x_m, deg[i].y_m - plain[i].y_m));
    }
    std::printf("Plaza 1, --degrade-odometry %d: worst drift from the recorded odometry %.1f m\n",
                seed, worst);
    EXPECT_GT(worst, 15.0) << seed;
    EXPECT_LT(worst, 60.0) << seed;
  }
}

// ---- rawlog ----

mrpt::Clock::time_point Ticks(int64_t utime) {
  return mrpt::Clock::time_point(mrpt::Clock::duration(utime * 10 + INT64_C(116444736000000000)));
}

// An odometry action as MRPT's RO-SLAM demo has them: a raw reading with the Gaussian motion
// model (a1..a4 = 0, per-action minimum deviations), stamp left invalid (0).
mrpt::obs::CActionCollection Move(double dx, double dy, double dth, double std_xy) {
  mrpt::obs::CActionRobotMovement2D m;
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions o;
  o.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
  o.gaussianModel.a1 = o.gaussianModel.a2 = o.gaussianModel.a3 = o.gaussianModel.a4 = 0;
  o.gaussianModel.minStdXY = static_cast<float>(std_xy);
  o.gaussianModel.minStdPHI = static_cast<float>(std_xy / 4);
  m.computeFromOdometry(mrpt::poses::CPose2D(dx, dy, dth), o);
  mrpt::obs::CActionCollection a;
  a.insert(m);
  return a;
}

// The covariance MRPT gives that action (row-major).
std::array<double, 9> MoveCovariance(double dx, double dy, double dth, double std_xy) {
  const auto a = Move(dx, dy, dth, std_xy);
  const auto cov = a.getBestMovementEstimation()->poseChange->getCovariance();
  std::array<double, 9> out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[3 * i + j] = cov(i, j);
  }
  return out;
}

mrpt::obs::CObservationBeaconRanges::Ptr Ranges(int64_t utime,
                                                const std::vector<std::pair<int, float>>& r) {
  auto o = mrpt::obs::CObservationBeaconRanges::Create();
  o->timestamp = Ticks(utime);
  o->stdError = 0.05f;
  for (const auto& [id, range] : r) {
    mrpt::obs::CObservationBeaconRanges::TMeasurement m;
    m.beaconID = id;
    m.sensedDistance = range;
    o->sensedData.push_back(m);
  }
  return o;
}

// Action/sensory-frame pairs: a zero start, a move, and frames with ranges (one NaN, one
// negative) and a 5-beam scan with one invalid beam; the second frame repeats the first's stamp.
void WritePairsRawlog(const std::string& path) {
  mrpt::io::CFileGZOutputStream f(path);
  auto ar = mrpt::serialization::archiveFrom(f);
  mrpt::obs::CSensoryFrame sf1;
  sf1.insert(Ranges(1000000, {{3, 2.5f}, {7, 4.0f}}));
  ar << Move(0, 0, 0, 0.001) << sf1;
  mrpt::obs::CSensoryFrame sf2;
  sf2.insert(Ranges(1000000, {{3, 2.25f}, {7, std::nanf("")}, {9, -1.0f}}));
  auto scan = mrpt::obs::CObservation2DRangeScan::Create();
  scan->timestamp = Ticks(1200000);
  scan->sensorLabel = "LASER";
  scan->aperture = static_cast<float>(M_PI);
  scan->rightToLeft = true;
  scan->stdError = 0.02f;
  scan->resizeScan(5);
  for (size_t i = 0; i < 5; ++i) {
    scan->setScanRange(i, 2.0f);
    scan->setScanRangeValidity(i, i != 3);
  }
  sf2.insert(scan);
  ar << Move(0.5, 0.1, 0.2, 0.02) << sf2;
}

TEST(ImportRawlog, PairsBecomeOdometryRangesAndProfilesWithMonotonicStamps) {
  Dir d("import_rawlog");
  WritePairsRawlog(d / "t.rawlog");
  WriteText(d / "gt.txt", "3 1.5 2.5 0.25 0 0\n7 -1 0 0 0 0\n");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "t.rawlog") + " --out " +
                       (d / "r.lcmlog") + " --ground-truth " + (d / "gt.txt"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("restamped 3 (zero stamps 2, not increasing 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("bad ranges 2"), std::string::npos) << out;
  const auto events = ReadLog(d / "r.lcmlog");
  for (size_t i = 1; i < events.size(); ++i) {
    if (events[i].channel == "GT_BEACONS" || events[i - 1].channel == "GT_BEACONS") continue;
    EXPECT_LT(events[i - 1].timestamp, events[i].timestamp) << "event " << i;  // all distinct
  }
  ASSERT_EQ(events.front().channel, "CIVNAV_ODOMETRY");

  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 2u);        // the rawlog's zero move is the start
  EXPECT_EQ(odo[0].utime, 999999);  // before the first valid stamp
  EXPECT_EQ(odo[0].x_m, 0.0);
  EXPECT_EQ(odo[0].theta_rad, 0.0);
  EXPECT_DOUBLE_EQ(odo[1].dx_m, 0.5);
  EXPECT_DOUBLE_EQ(odo[1].dy_m, 0.1);
  EXPECT_NEAR(odo[1].dtheta_rad, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(odo[1].x_m, 0.5);
  const std::array<double, 9> cov = MoveCovariance(0.5, 0.1, 0.2, 0.02);
  EXPECT_NE(cov[1], 0.0);  // correlated x-y
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(odo[1].covariance[i / 3][i % 3], cov[i], 1e-6 * std::fabs(cov[i])) << i;
  }
  EXPECT_EQ(odo[1].utime, 1000001);  // the action after the first frame

  const auto ranges = Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES");
  ASSERT_EQ(ranges.size(), 2u);
  EXPECT_EQ(ranges[0].utime, 1000000);
  EXPECT_EQ(ranges[0].tag_id, -1);
  ASSERT_EQ(ranges[0].n_ranges, 2);
  EXPECT_EQ(ranges[0].ranges[1].beacon_id, 7);
  EXPECT_DOUBLE_EQ(ranges[0].ranges[1].range_m, 4.0);
  EXPECT_NEAR(ranges[0].ranges[1].sigma_m, 0.05, 1e-7);
  EXPECT_EQ(ranges[1].utime, 1000002);  // repeated stamp, moved after the action
  ASSERT_EQ(ranges[1].n_ranges, 1);     // NaN and negative skipped
  EXPECT_EQ(ranges[1].ranges[0].beacon_id, 3);

  const auto profiles = Decode<range_profile_t>(events, "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 1u);
  EXPECT_EQ(profiles[0].utime, 1200000);
  ASSERT_EQ(profiles[0].n_points, 4);  // beam 3 invalid
  // Beams from -90 to +90 degrees counter-clockwise: beam 0 looks right (+x_p), 2 forward, 4 left.
  EXPECT_EQ(profiles[0].points[0].column, 0);
  EXPECT_NEAR(profiles[0].points[0].x_m, 2.0, 1e-6);
  EXPECT_NEAR(profiles[0].points[0].z_m, 0.0, 1e-6);
  EXPECT_EQ(profiles[0].points[2].column, 2);
  EXPECT_NEAR(profiles[0].points[2].z_m, 2.0, 1e-6);
  EXPECT_EQ(profiles[0].points[3].column, 4);
  EXPECT_NEAR(profiles[0].points[3].x_m, -2.0, 1e-6);
  EXPECT_NEAR(profiles[0].points[3].resolution_m, 0.02, 1e-7);

  const auto map = Decode<beacon_map_t>(events, "GT_BEACONS");
  ASSERT_EQ(map.size(), 1u);
  ASSERT_EQ(map[0].n_beacons, 2);
  EXPECT_DOUBLE_EQ(map[0].beacons[0].z_m, 0.25);
  EXPECT_EQ(map[0].utime, odo[0].utime);
}

TEST(ImportRawlog, ObservationOnlyOdometryPosesBecomeIncrements) {
  Dir d("import_rawlog_obs");
  {
    mrpt::io::CFileGZOutputStream f(d / "o.rawlog");
    auto ar = mrpt::serialization::archiveFrom(f);
    const double poses[3][3] = {{1, 1, M_PI / 2}, {1, 2, M_PI / 2}, {1, 2, M_PI}};
    for (int i = 0; i < 3; ++i) {
      mrpt::obs::CObservationOdometry o;
      o.timestamp = Ticks(5000000 + 100000 * i);
      o.odometry = mrpt::poses::CPose2D(poses[i][0], poses[i][1], poses[i][2]);
      ar << o;
    }
    ar << *Ranges(5300000, {{1, 3.0f}});
  }
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "o.rawlog") + " --out " +
                       (d / "o.lcmlog") + " --initial-pose 10,0,0",
                   &out),
            0)
      << out;
  const auto events = ReadLog(d / "o.lcmlog");
  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 4u);  // a start, then one per pose (the first a zero increment)
  EXPECT_EQ(odo[0].utime, 4999999);
  EXPECT_DOUBLE_EQ(odo[1].x_m, 10.0);
  EXPECT_NEAR(odo[2].dx_m, 1.0, 1e-12);  // forward along the heading
  EXPECT_NEAR(odo[2].dy_m, 0.0, 1e-12);
  EXPECT_NEAR(odo[2].x_m, 11.0, 1e-12);  // from the initial pose, heading 0
  EXPECT_NEAR(odo[3].dtheta_rad, M_PI / 2, 1e-12);
  EXPECT_EQ(Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES").size(), 1u);
}

TEST(ImportRawlog, MissingFilesExit2) {
  Dir d("import_rawlog_missing");
  std::string out;
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "no.rawlog") + " --out " +
                       (d / "o.lcmlog"),
                   &out),
            2)
      << out;
  WritePairsRawlog(d / "t.rawlog");
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "t.rawlog") + " --out " +
                       (d / "o.lcmlog") + " --ground-truth " + (d / "none.txt"),
                   &out),
            2)
      << out;
  WriteText(d / "junk.rawlog", "this is not a rawlog at all, just text");
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "junk.rawlog") + " --out " +
                       (d / "o.lcmlog"),
                   &out),
            1)
      << out;
  EXPECT_NE(out.find("junk.rawlog"), std::string::npos) << out;
}

// MRPT's own range-only demo (package mrpt-common), by reference.
TEST(ImportRawlog, MrptRoSlamDemo) {
  const std::string log = "/usr/share/mrpt/datasets/RO-SLAM_demo.rawlog";
  const std::string gt = "/usr/share/mrpt/datasets/RO-SLAM_demo_ground_truth.txt";
  if (!apps_test::fs::exists(log) || !apps_test::fs::exists(gt)) {
    GTEST_SKIP() << log << " or its ground truth not found (package mrpt-common)";
  }
  Dir d("import_roslam");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + log + " --out " + (d / "r.lcmlog") +
                       " --ground-truth " + gt,
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("restamped 99 (zero stamps 99"), std::string::npos) << out;
  const auto events = ReadLog(d / "r.lcmlog");
  ExpectTimeOrdered(events);
  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 99u);
  EXPECT_EQ(odo[0].x_m, 0.0);
  EXPECT_EQ(odo[0].y_m, 0.0);
  EXPECT_EQ(odo[0].theta_rad, 0.0);
  for (size_t i = 1; i < odo.size(); ++i) EXPECT_LT(odo[i - 1].utime, odo[i].utime);
  const auto ranges = Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES");
  ASSERT_EQ(ranges.size(), 99u);
  EXPECT_EQ(ranges[0].n_ranges, 15);
  const auto map = Decode<beacon_map_t>(events, "GT_BEACONS");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_EQ(map[0].n_beacons, 15);
}

// ---- civnav-sim beacons stream ----

TEST(SimBeacons, ShippedWalkersScenarioWritesEveryChannelDeterministically) {
  Dir d("sim_beacons");
  const std::string cfg = std::string(CIVNAV_SOURCE_DIR) + "/config/beacons_walkers.ini";
  std::string out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + cfg + " --out 'file://" +
                       (d / "a.lcmlog") + "?mode=w'",
                   &out),
            0)
      << out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + cfg + " --out 'file://" +
                       (d / "b.lcmlog") + "?mode=w'",
                   &out),
            0)
      << out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + cfg + " --seed 9 --out 'file://" +
                       (d / "c.lcmlog") + "?mode=w'",
                   &out),
            0)
      << out;
  EXPECT_EQ(apps_test::ReadText(d / "a.lcmlog"), apps_test::ReadText(d / "b.lcmlog"));
  EXPECT_NE(apps_test::ReadText(d / "a.lcmlog"), apps_test::ReadText(d / "c.lcmlog"));
  const auto events = ReadLog(d / "a.lcmlog");
  ExpectTimeOrdered(events);
  const auto odo = Decode<odometry_t>(events, "CIVNAV_ODOMETRY");
  ASSERT_EQ(odo.size(), 3001u);  // the start and 600 s at 5 Hz
  EXPECT_EQ(odo[0].dx_m, 0.0);
  const auto truth = Decode<pose2d_t>(events, "GT_POSE");
  ASSERT_EQ(truth.size(), odo.size());
  EXPECT_EQ(odo[0].x_m, truth[0].x_m);  // starts at the true pose
  // The odometry drifts from the truth (heading bias), but not wildly.
  const double drift =
      std::hypot(odo.back().x_m - truth.back().x_m, odo.back().y_m - truth.back().y_m);
  EXPECT_GT(drift, 0.5);
  EXPECT_LT(drift, 50.0);
  const auto map = Decode<beacon_map_t>(events, "GT_BEACONS");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_EQ(map[0].n_beacons, 15);
  EXPECT_DOUBLE_EQ(map[0].beacons[0].z_m, 1.5);
  std::map<int, int> per_tag;
  for (const auto& r : Decode<beacon_ranges_t>(events, "CIVNAV_BEACON_RANGES")) ++per_tag[r.tag_id];
  EXPECT_EQ(per_tag.size(), 4u);  // the robot and three tags
  EXPECT_GT(per_tag[-1], 1000);
  EXPECT_GT(per_tag[2], 1000);
  EXPECT_EQ(Decode<pose2d_t>(events, "GT_TAG_POSES").size(), 3u * 1200u);
  // The export keeps the robot's ranges and leaves the tags' out.
  ASSERT_EQ(
      RunCmd(std::string(EXPORT_EXE) + " rawlog " + (d / "a.lcmlog") + " --out " + (d / "a.rawlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("beacon ranges " + std::to_string(per_tag[-1])), std::string::npos) << out;
}

TEST(SimBeacons, BadScenarioKeyExits2NamingIt) {
  Dir d("sim_beacons_bad");
  WriteText(d / "s.ini", "[scenario]\nstream = beacons\n[ranges]\nnlos_probability = 1.5\n");
  std::string out;
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + (d / "s.ini") + " --out 'file://" +
                       (d / "x.lcmlog") + "?mode=w'",
                   &out),
            2)
      << out;
  EXPECT_NE(out.find("nlos_probability"), std::string::npos) << out;
}

// ---- civnav-export rawlog: import -> export -> import gives the same messages ----

void ExpectSameOdometry(const std::vector<odometry_t>& a, const std::vector<odometry_t>& b,
                        bool covariance) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].utime, b[i].utime) << i;
    EXPECT_NEAR(a[i].dx_m, b[i].dx_m, 1e-12) << i;
    EXPECT_NEAR(a[i].dy_m, b[i].dy_m, 1e-12) << i;
    EXPECT_NEAR(a[i].dtheta_rad, b[i].dtheta_rad, 1e-12) << i;
    EXPECT_NEAR(a[i].x_m, b[i].x_m, 1e-9) << i;
    EXPECT_NEAR(a[i].y_m, b[i].y_m, 1e-9) << i;
    EXPECT_NEAR(a[i].theta_rad, b[i].theta_rad, 1e-9) << i;
    if (!covariance) continue;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        // MRPT keeps the motion model's deviations as floats.
        EXPECT_NEAR(a[i].covariance[r][c], b[i].covariance[r][c],
                    1e-6 * std::fabs(a[i].covariance[r][c]) + 1e-15)
            << i;
      }
    }
  }
}

void ExpectSameRanges(const std::vector<beacon_ranges_t>& a, const std::vector<beacon_ranges_t>& b,
                      double tolerance) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].utime, b[i].utime) << i;
    EXPECT_EQ(a[i].tag_id, b[i].tag_id) << i;
    ASSERT_EQ(a[i].n_ranges, b[i].n_ranges) << i;
    for (int k = 0; k < a[i].n_ranges; ++k) {
      EXPECT_EQ(a[i].ranges[k].beacon_id, b[i].ranges[k].beacon_id) << i;
      EXPECT_NEAR(a[i].ranges[k].range_m, b[i].ranges[k].range_m, tolerance) << i;
      EXPECT_NEAR(a[i].ranges[k].sigma_m, b[i].ranges[k].sigma_m, 1e-7) << i;
    }
  }
}

TEST(ExportRawlog, RawlogRoundTripGivesTheSameMessages) {
  Dir d("export_rawlog");
  WritePairsRawlog(d / "t.rawlog");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "t.rawlog") + " --out " + (d / "a.lcmlog"),
             &out),
      0)
      << out;
  ASSERT_EQ(
      RunCmd(std::string(EXPORT_EXE) + " rawlog " + (d / "a.lcmlog") + " --out " + (d / "e.rawlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("odometry 2, beacon ranges 2"), std::string::npos) << out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "e.rawlog") + " --out " + (d / "b.lcmlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("restamped 0 "), std::string::npos) << out;
  const auto a = ReadLog(d / "a.lcmlog");
  const auto b = ReadLog(d / "b.lcmlog");
  ExpectSameOdometry(Decode<odometry_t>(a, "CIVNAV_ODOMETRY"),
                     Decode<odometry_t>(b, "CIVNAV_ODOMETRY"), true);
  ExpectSameRanges(Decode<beacon_ranges_t>(a, "CIVNAV_BEACON_RANGES"),
                   Decode<beacon_ranges_t>(b, "CIVNAV_BEACON_RANGES"), 0.0);
  // Scans are not exported.
  EXPECT_TRUE(Decode<range_profile_t>(b, "CIVNAV_RANGE_PROFILES").empty());
}

// Plaza's odometry has no covariance: exported as a raw reading with MRPT's motion model, it
// comes back with that model's covariance; everything else is the same (ranges to float
// precision, the rawlog's type), starting from the same pose.
TEST(ExportRawlog, PlazaRoundTripKeepsIncrementsPosesStampsAndRanges) {
  Dir d("export_plaza");
  WritePlazaFolder(d);
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + (d / "site") + " --out " + (d / "a.lcmlog"),
             &out),
      0)
      << out;
  ASSERT_EQ(
      RunCmd(std::string(EXPORT_EXE) + " rawlog " + (d / "a.lcmlog") + " --out " + (d / "e.rawlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("other channels left out 3"), std::string::npos) << out;  // GT_*
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + (d / "e.rawlog") + " --out " +
                       (d / "b.lcmlog") + " --initial-pose 1,2,0.5",
                   &out),
            0)
      << out;
  const auto a = ReadLog(d / "a.lcmlog");
  const auto b = ReadLog(d / "b.lcmlog");
  const auto bo = Decode<odometry_t>(b, "CIVNAV_ODOMETRY");
  ExpectSameOdometry(Decode<odometry_t>(a, "CIVNAV_ODOMETRY"), bo, false);
  ASSERT_GT(bo.size(), 1u);
  EXPECT_GT(bo[1].covariance[0][0], 0.0);  // MRPT's motion model
  ExpectSameRanges(Decode<beacon_ranges_t>(a, "CIVNAV_BEACON_RANGES"),
                   Decode<beacon_ranges_t>(b, "CIVNAV_BEACON_RANGES"), 1e-5);
}

TEST(ExportRawlog, UsageErrorsExit2) {
  Dir d("export_usage");
  std::string out;
  EXPECT_EQ(RunCmd(std::string(EXPORT_EXE) + " rawlog " + (d / "none.lcmlog") + " --out " +
                       (d / "x.rawlog"),
                   &out),
            2)
      << out;
  EXPECT_EQ(RunCmd(std::string(EXPORT_EXE) + " tarball x --out y", &out), 2) << out;
  EXPECT_EQ(RunCmd(std::string(EXPORT_EXE) + " rawlog x --bogus y", &out), 2) << out;
}

}  // namespace
}  // namespace civnav
