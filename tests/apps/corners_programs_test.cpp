// civnav-import carmen and corner-extractor end to end through file:// logs: a CARMEN log the
// test writes (361-beam ROBOTLASER1 scans of a room, a 180-beam FLASER, a record without
// returns, backwards stamps), a log of profiles a program must skip (unsorted columns, NaN, no
// valid point), the shipped configs, and the real Intel lab log by reference when it is present.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <vector>

#include <civnav/corner_list_t.hpp>
#include <civnav/pose2d_t.hpp>
#include <civnav/range_profile_t.hpp>

#include "apps_test_util.h"
#include "civnav/core/csv.h"
#include "civnav/datasets/carmen.h"

namespace {

using civnav::apps_test::Dir;
using civnav::apps_test::ReadText;
using civnav::apps_test::RunCmd;
using civnav::apps_test::WriteText;
using civnav::datasets::Pose2;

std::string Source(const std::string& rel) { return std::string(CIVNAV_SOURCE_DIR) + "/" + rel; }

std::string ExtractorCmd(const std::string& config, const std::string& in_log,
                         const std::string& out_log, const std::string& results) {
  return std::string(CORNERS_EXE) + " --config " + config + " --in 'file://" + in_log +
         "?speed=0' --out 'file://" + out_log + "?mode=w' --results " + results;
}

// The room in the laser frame (x forward, y left): x in [-1, 3], y in [-2, 2.5]. Its two corners
// ahead are at (3, 2.5) and (3, -2), in the profile frame (x_p = -y, z_p = x) (-2.5, 3), (2, 3).
double RoomRange(double a) {
  const double c = std::cos(a), s = std::sin(a);
  double r = 1e9;
  if (c > 1e-12) r = std::min(r, 3.0 / c);
  if (c < -1e-12) r = std::min(r, -1.0 / c);
  if (s > 1e-12) r = std::min(r, 2.5 / s);
  if (s < -1e-12) r = std::min(r, -2.0 / s);
  return r;
}

// Ranges of `n` beams from -pi/2 at `step`, with 3 mm of seeded noise, printed in millimetres.
std::string Ranges(int n, double step, std::mt19937* rng, bool returns = true) {
  std::normal_distribution<double> noise(0, 0.003);
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  for (int i = 0; i < n; ++i)
    s << " " << (returns ? RoomRange(-M_PI / 2 + i * step) + noise(*rng) : 81.83);
  return s.str();
}

std::string RobotLaser1(double t, std::mt19937* rng, bool returns = true) {
  const double step = M_PI / 360;
  std::ostringstream s;
  s << "ROBOTLASER1 0 -1.570796 3.141593 " << step << " 50 0.01 0 361"
    << Ranges(361, step, rng, returns) << " 0 1.2 0 0 1 0 0 0 0 0 0 0 " << t << " host " << t
    << "\n";
  return s.str();
}

// Five laser records: stamps 100.0, 100.2, 100.1 (back), 100.4, 100.3 (back); the third has no
// return; the fourth is a FLASER of 180 beams. The laser sits 0.2 m ahead of the robot.
void WriteCarmen(const std::string& path) {
  std::mt19937 rng(7);
  std::ostringstream s;
  for (int i = 0; i < 5; ++i) s << "VERTEX2 " << i << " " << 10 + i << " 5 0.5\n";
  s << RobotLaser1(100.0, &rng) << RobotLaser1(100.2, &rng) << RobotLaser1(100.1, &rng, false);
  s << "FLASER 180" << Ranges(180, M_PI / 180, &rng) << " 1.2 0 0 1 0 0 100.4 host 100.4\n";
  s << RobotLaser1(100.3, &rng);
  WriteText(path, s.str());
}

template <class T>
std::vector<T> Read(const std::string& log_path, const std::string& channel) {
  std::vector<T> out;
  lcm::LogFile log(log_path, "r");
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel != channel) continue;
    T m;
    if (m.decode(ev->data, 0, ev->datalen) == ev->datalen) out.push_back(m);
  }
  return out;
}

TEST(CornerPrograms, CarmenImportKeepsEveryRecordInTheLaserFrame) {
  Dir d("carmen_import");
  WriteCarmen(d / "room.log");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " carmen " + (d / "room.log") + " --out " +
                       (d / "profiles.lcmlog"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("laser records 5 (ROBOTLASER1 4, FLASER 1), profiles 5 (empty 1)"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("backwards stamps 2, restamped 2"), std::string::npos) << out;
  const auto profiles =
      Read<civnav::range_profile_t>(d / "profiles.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 5u);
  EXPECT_EQ(profiles[0].n_points, 361);
  EXPECT_EQ(profiles[2].n_points, 0);  // no return: an empty profile, not a dropped one
  EXPECT_EQ(profiles[3].n_points, 180);
  for (size_t i = 1; i < profiles.size(); ++i)
    EXPECT_GT(profiles[i].utime, profiles[i - 1].utime) << i;
  EXPECT_EQ(profiles[1].utime, 100200000);
  EXPECT_EQ(profiles[2].utime, 100200001);  // restamped after the previous record
  // Beam 0 looks right (-pi/2): x_p = -r sin(a) = +2 m, z_p = 0; beam 180 ahead: z_p = 3.
  const auto& p0 = profiles[0].points;
  EXPECT_EQ(p0[0].column, 0);
  EXPECT_EQ(p0[360].column, 360);
  EXPECT_NEAR(p0[0].x_m, 2.0, 0.02);
  EXPECT_NEAR(p0[0].z_m, 0.0, 0.02);
  EXPECT_NEAR(p0[180].z_m, 3.0, 0.02);
  EXPECT_NEAR(p0[180].x_m, 0.0, 0.02);
  EXPECT_DOUBLE_EQ(p0[0].resolution_m, 0.001);
  // Ground truth: VERTEX2 composed with the laser's offset (0.2 m ahead of the robot).
  const auto truth = Read<civnav::pose2d_t>(d / "profiles.lcmlog", "GT_LASER_POSE");
  ASSERT_EQ(truth.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(truth[i].utime, profiles[i].utime);
    EXPECT_NEAR(truth[i].x_m, 10 + i + 0.2 * std::cos(0.5), 1e-9);
    EXPECT_NEAR(truth[i].y_m, 5 + 0.2 * std::sin(0.5), 1e-9);
    EXPECT_NEAR(truth[i].theta_rad, 0.5, 1e-9);
  }
  // Nothing went to an odometry channel.
  lcm::LogFile log(d / "profiles.lcmlog", "r");
  std::set<std::string> channels;
  while (const lcm::LogEvent* ev = log.readNextEvent()) channels.insert(ev->channel);
  EXPECT_EQ(channels, (std::set<std::string>{"CIVNAV_RANGE_PROFILES", "GT_LASER_POSE"}));
  // Usage errors exit 2.
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " carmen " + (d / "missing.log") + " --out " +
                   (d / "x.lcmlog")),
            2);
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " carmen " + (d / "room.log") + " --out " +
                   (d / "x.lcmlog") + " --flaser-max-range -1"),
            2);
}

TEST(CornerPrograms, ImportThenExtractFindsTheRoomCornersAndCountsEveryScan) {
  Dir d("carmen_corners");
  WriteCarmen(d / "room.log");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " carmen " + (d / "room.log") + " --out 'file://" +
                       (d / "profiles.lcmlog") + "?mode=w'",
                   &out),
            0)
      << out;
  ASSERT_EQ(RunCmd(ExtractorCmd(Source("config/corners_lidar.ini"), d / "profiles.lcmlog",
                                d / "corners.lcmlog", d / "res"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("corner-extractor: in 5, out 4, rejected 1 (too_few_points 1), accepted 4"),
            std::string::npos)
      << out;
  const std::string csv = ReadText(d / "res/corners.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "utime,scan,id,x_m,z_m,theta1_rad,theta2_rad,wild1,wild2,cxx,cxz,czz");
  civnav::CsvReader r(d / "res/corners.csv");
  std::vector<std::string> f;
  std::map<int, int> room_corners;  // scan -> corners within 5 cm of a room corner
  std::set<int> scans;
  while (r.Next(&f)) {
    const int scan = std::stoi(f[1]);
    scans.insert(scan);
    const double x = std::stod(f[3]), z = std::stod(f[4]);
    const bool a = std::hypot(x + 2.5, z - 3) < 0.05, b = std::hypot(x - 2, z - 3) < 0.05;
    if (a || b) {
      ++room_corners[scan];
      EXPECT_EQ(f[7], "0");  // intersection corners: both angles seen
      EXPECT_EQ(f[8], "0");
      // theta1 (lower columns: the right wall, x_p > 0 side) and theta2 point away from it.
      const double t1 = std::stod(f[5]), t2 = std::stod(f[6]);
      if (b) {
        EXPECT_NEAR(std::remainder(t1 - (-M_PI / 2), 2 * M_PI), 0, 0.05);  // down the right wall
        EXPECT_NEAR(std::remainder(t2 - M_PI, 2 * M_PI), 0, 0.05);         // along the front wall
      }
      EXPECT_GT(std::stod(f[9]), 0);
      EXPECT_GT(std::stod(f[11]), 0);
    }
  }
  // Scan 2 (no return) was skipped but counted: the others keep their record's index.
  EXPECT_EQ(scans, (std::set<int>{0, 1, 3, 4}));
  for (int s : {0, 1, 3, 4}) EXPECT_EQ(room_corners[s], 2) << "scan " << s;
  EXPECT_TRUE(std::ifstream(d / "res/segments.csv"));
  EXPECT_TRUE(std::ifstream(d / "res/profile_0.png"));
  EXPECT_TRUE(std::ifstream(d / "res/provenance.ini"));
  // The published lists: no NaN, a wildcard angle is 0 with its flag.
  int lists = 0;
  lcm::LogFile log(d / "corners.lcmlog", "r");
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    ASSERT_EQ(ev->channel, "CIVNAV_CORNERS");
    civnav::corner_list_t m;
    ASSERT_EQ(m.decode(ev->data, 0, ev->datalen), ev->datalen);
    ++lists;
    for (const auto& k : m.corners) {
      EXPECT_TRUE(std::isfinite(k.theta1_rad) && std::isfinite(k.theta2_rad));
      if (k.flags & civnav::corner_t::WILDCARD_1) {
        EXPECT_EQ(k.theta1_rad, 0.0);
      }
      if (k.flags & civnav::corner_t::WILDCARD_2) {
        EXPECT_EQ(k.theta2_rad, 0.0);
      }
    }
  }
  EXPECT_EQ(lists, 4);
}

civnav::range_profile_t Profile(int64_t utime, int n) {
  civnav::range_profile_t m{};
  m.utime = utime;
  m.columns = n;
  m.source = "test";
  for (int i = 0; i < n; ++i) {
    const double a = -M_PI / 2 + i * M_PI / (n - 1), r = RoomRange(a);
    civnav::range_point_t p{};
    p.column = i;
    p.x_m = -r * std::sin(a);
    p.z_m = r * std::cos(a);
    p.resolution_m = 0.01;
    p.quality = 1;
    m.points.push_back(p);
  }
  m.n_points = n;
  return m;
}

void Write(lcm::LogFile* log, const civnav::range_profile_t& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  lcm::LogEvent ev{};
  ev.timestamp = m.utime;
  ev.channel = "CIVNAV_RANGE_PROFILES";
  ev.datalen = static_cast<int32_t>(b.size());
  ev.data = b.data();
  log->writeEvent(&ev);
}

TEST(CornerPrograms, ProfilesThatCannotBeProcessedAreCountedWithTheirReason) {
  Dir d("corners_bad");
  {
    lcm::LogFile log(d / "in.lcmlog", "w");
    Write(&log, Profile(1000, 181));
    auto unsorted = Profile(2000, 181);
    std::swap(unsorted.points[10].column, unsorted.points[11].column);
    Write(&log, unsorted);
    auto nan = Profile(3000, 181);
    nan.points[5].z_m = std::nan("");
    Write(&log, nan);
    auto invalid = Profile(4000, 181);
    for (auto& p : invalid.points) p.quality = 0;
    Write(&log, invalid);
    Write(&log, Profile(5000, 3));
    Write(&log, Profile(6000, 181));
  }
  std::string out;
  ASSERT_EQ(RunCmd(ExtractorCmd(Source("config/corners_lidar.ini"), d / "in.lcmlog",
                                d / "out.lcmlog", d / "res"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("in 6, out 2, rejected 4 (all_invalid 1, nan 1, too_few_points 1, "
                     "unsorted_columns 1), accepted 2"),
            std::string::npos)
      << out;
  civnav::CsvReader r(d / "res/corners.csv");
  std::vector<std::string> f;
  std::set<int> scans;
  while (r.Next(&f)) scans.insert(std::stoi(f[1]));
  EXPECT_EQ(scans, (std::set<int>{0, 5}));
}

TEST(CornerPrograms, ShippedConfigsLoadAndMistakesStopAtStart) {
  Dir d("corners_cfg");
  {
    lcm::LogFile log(d / "in.lcmlog", "w");
    Write(&log, Profile(1000, 181));
  }
  for (const char* c :
       {"config/corners_lidar.ini", "config/corners_lidar_fixed.ini", "config/corners_sl.ini"}) {
    std::string out;
    EXPECT_EQ(RunCmd(ExtractorCmd(Source(c), d / "in.lcmlog", d / "o.lcmlog", d / "r"), &out), 0)
        << c << ": " << out;
  }
  std::string text = ReadText(Source("config/corners_lidar.ini"));
  const size_t key = text.find("\nsplit_c = ");
  ASSERT_NE(key, std::string::npos);
  text.replace(key + 1, 7, "split_k");
  WriteText(d / "typo.ini", text);
  std::string out;
  EXPECT_EQ(RunCmd(ExtractorCmd(d / "typo.ini", d / "in.lcmlog", d / "o.lcmlog", d / "r"), &out),
            2);
  EXPECT_NE(out.find("[corners] split_k"), std::string::npos) << out;
}

// The real Intel lab log (2,672 ROBOTLASER1 records with corrected poses) through both programs.
TEST(CornerPrograms, IntelLabThroughImporterAndExtractor) {
  const std::string path = std::string(CIVNAV_DATA_DIR) + "/scans/intel-lab.log";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " is absent";
  Dir d("corners_intel");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " carmen " + path + " --out " + (d / "p.lcmlog"), &out), 0)
      << out;
  EXPECT_NE(out.find("profiles 2672 (empty 0)"), std::string::npos) << out;
  EXPECT_NE(out.find("ground-truth poses 2672"), std::string::npos) << out;
  EXPECT_NE(out.find("backwards stamps 97,"), std::string::npos) << out;
  ASSERT_EQ(RunCmd(ExtractorCmd(Source("config/corners_lidar.ini"), d / "p.lcmlog", d / "c.lcmlog",
                                d / "res"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("in 2672, out 2672, rejected 0"), std::string::npos) << out;
  civnav::CsvReader r(d / "res/corners.csv");
  std::vector<std::string> f;
  int corners = 0, last_scan = -1;
  while (r.Next(&f)) {
    ++corners;
    last_scan = std::stoi(f[1]);
  }
  EXPECT_GT(corners, 3 * 2672);
  EXPECT_EQ(last_scan, 2671);
}

}  // namespace
