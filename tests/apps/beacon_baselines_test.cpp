// beacon-slam's baselines end to end through file:// logs: [map] mode = ekf (EKF-SLAM) and
// mode = rbpf (MRPT's CMetricMapBuilderRBPF in-process) on MRPT's RO-SLAM demo log (when
// package mrpt-common is installed), writing every output, and on a log of bad input the test
// writes, which neither aborts on.
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <mrpt/io/CFileInputStream.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/serialization/CArchive.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "apps_test_util.h"
#include "civnav/runtime/validate.h"
#include "log_events.h"
#include "valid_messages.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::Event;
using apps_test::ReadEvents;
using apps_test::ReadText;
using apps_test::RunCmd;
using apps_test::WriteEvent;
using apps_test::WriteText;

const std::string kDemo = "/usr/share/mrpt/datasets/RO-SLAM_demo.rawlog";
const std::string kDemoTruth = "/usr/share/mrpt/datasets/RO-SLAM_demo_ground_truth.txt";
const std::string kConfigDir = std::string(CIVNAV_SOURCE_DIR) + "/config/";

template <class T>
std::vector<T> Valid(const std::vector<Event>& events, const std::string& channel) {
  return apps_test::ValidMessages<T>(events, channel);
}

int RunSlam(const std::string& config, const std::string& in, const Dir& d, const std::string& tag,
            const std::string& extra, std::string* out) {
  return RunCmd(std::string(BEACON_SLAM_EXE) + " --config " + config + " --in 'file://" + in +
                    "?speed=0' --out 'file://" + (d / (tag + ".lcmlog")) + "?mode=w' --results " +
                    (d / tag) + " " + extra,
                out);
}

struct CsvBeacon {
  double x, y;
  std::string state;
};

std::map<int, CsvBeacon> ReadBeacons(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("id,x,y,z,sxx,sxy,syy,state", 0), 0u) << line;
  std::map<int, CsvBeacon> out;
  while (std::getline(in, line)) {
    int id = 0;
    double v[6];
    char state[32] = {0};
    EXPECT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%lf,%lf,%lf,%31[a-z]", &id, &v[0], &v[1],
                          &v[2], &v[3], &v[4], &v[5], state),
              8)
        << line;
    out[id] = {v[0], v[1], state};
  }
  return out;
}

size_t TumRows(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  size_t rows = 0;
  while (std::getline(in, line)) {
    double v[8];
    apps_test::ReadTumRow(line, v);
    ++rows;
  }
  return rows;
}

// The largest planar error of beacons.csv against the log's GT_BEACONS (truth frame).
double MaxError(const std::map<int, CsvBeacon>& est, const beacon_map_t& truth) {
  double worst = 0.0;
  for (const beacon_t& b : truth.beacons) {
    const auto it = est.find(b.id);
    EXPECT_NE(it, est.end()) << "beacon " << b.id << " missing";
    if (it == est.end()) return INFINITY;
    worst = std::max(worst, std::hypot(it->second.x - b.x_m, it->second.y - b.y_m));
  }
  return worst;
}

// Both baselines on MRPT's own demo with the shipped configs: every beacon, every output; the
// in-process RBPF reproduces MRPT's rbpf-slam (seed 1: 14.7 mm max error, docs/beacons.md).
TEST(BeaconBaselines, BothOnMrptsDemoWriteEveryOutput) {
  if (!std::filesystem::exists(kDemo) || !std::filesystem::exists(kDemoTruth)) {
    GTEST_SKIP() << kDemo << " absent (package mrpt-common)";
  }
  Dir d("bbase_demo");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " rawlog " + kDemo + " --ground-truth " + kDemoTruth +
                       " --out " + (d / "ro.lcmlog"),
                   &out),
            0)
      << out;
  const auto truth = Valid<beacon_map_t>(ReadEvents(d / "ro.lcmlog"), "GT_BEACONS");
  ASSERT_EQ(truth.size(), 1u);
  for (const char* mode : {"ekf", "rbpf"}) {
    SCOPED_TRACE(mode);
    const std::string tag = mode;
    ASSERT_EQ(
        RunSlam(kConfigDir + "beacons_" + tag + ".ini", d / "ro.lcmlog", d, tag, "--seed 1", &out),
        0)
        << out;
    EXPECT_NE(out.find("mode=" + tag), std::string::npos) << out;
    EXPECT_NE(out.find("beacons=15,"), std::string::npos) << out;
    EXPECT_NE(out.find("filter_cpu_s="), std::string::npos) << out;
    const auto est = ReadBeacons(d / (tag + "/beacons.csv"));
    EXPECT_EQ(est.size(), 15u);
    const double worst = MaxError(est, truth[0]);
    std::printf("%s: max beacon error %.4f m\n", mode, worst);
    EXPECT_LT(worst, tag == "ekf" ? 0.02 : 0.016);
    EXPECT_EQ(TumRows(d / (tag + "/path.tum")), 99u);  // one per odometry message
    for (const char* f : {"map.png", "tags.csv", "beacons.mrpt"}) {
      EXPECT_TRUE(std::filesystem::exists(d / (tag + "/" + f))) << f;
    }
    mrpt::maps::CBeaconMap bm;
    mrpt::io::CFileInputStream fin(d / (tag + "/beacons.mrpt"));
    auto arch = mrpt::serialization::archiveFrom(fin);
    arch >> bm;
    EXPECT_EQ(bm.size(), 15u);
    const auto events = ReadEvents(d / (tag + ".lcmlog"));
    EXPECT_EQ(Valid<pose2d_t>(events, "CIVNAV_ROBOT_POSE").size(), 99u);
    EXPECT_FALSE(Valid<beacon_map_t>(events, "CIVNAV_BEACON_MAP").empty());
  }
  // The RBPF's seed is MRPT's RANDOM_SEED: another seed, another map.
  ASSERT_EQ(RunSlam(kConfigDir + "beacons_rbpf.ini", d / "ro.lcmlog", d, "rbpf2", "--seed 2", &out),
            0)
      << out;
  EXPECT_NE(ReadText(d / "rbpf/beacons.csv"), ReadText(d / "rbpf2/beacons.csv"));
  // A missing MRPT ini is a start-up error naming the key.
  EXPECT_EQ(RunSlam(kConfigDir + "beacons_rbpf.ini", d / "ro.lcmlog", d, "bad",
                    "--mrpt-ini " + (d / "none.ini"), &out),
            2)
      << out;
  EXPECT_NE(out.find("mrpt_ini"), std::string::npos) << out;
}

// A log of bad input: a NaN and a negative range (refused by the runtime's validation), a range
// beyond max_range_m and ranges to an ID ranged from one place only (counted by the estimator), an
// odometry jump (refused) and a 5 s odometry gap (counted, used). Neither baseline aborts; every
// published message is finite; path.tum has a row per accepted odometry message.
TEST(BeaconBaselines, BadInputAndOdometryGapsDoNotAbort) {
  Dir d("bbase_bad");
  {
    lcm::LogFile log(d / "bad.lcmlog", "w");
    double x = 0, y = 0;
    const double bx[3] = {10, 20, 4}, by[3] = {5, -6, -7};
    for (int k = 0; k <= 200; ++k) {
      odometry_t o{};
      o.utime = 1000000 + k * 100000 + (k >= 150 ? 5000000 : 0);  // a 5 s gap
      // An L-shaped path (a straight line leaves mirror images): 100 steps east, a quarter turn
      // on the spot in three steps, then north.
      const bool turning = k >= 101 && k <= 103, north = k > 103;
      o.dx_m = k == 0 || turning ? 0.0 : 0.1;
      o.dtheta_rad = turning ? M_PI / 6 : 0.0;
      if (k > 0 && !turning) {
        x += north ? 0.0 : 0.1;
        y += north ? 0.1 : 0.0;
      }
      o.x_m = x;
      o.y_m = y;
      o.theta_rad = k > 100 ? (k - 100 >= 3 ? M_PI / 2 : (k - 100) * M_PI / 6) : 0.0;
      o.covariance[0][0] = o.covariance[1][1] = 1e-4;
      o.covariance[2][2] = 1e-5;
      if (k == 120) o.dx_m = 100;  // a jump
      WriteEvent(&log, "CIVNAV_ODOMETRY", o);
      beacon_ranges_t r{};
      r.utime = o.utime;
      r.tag_id = -1;
      for (int b = 0; b < 3; ++b) {
        r.ranges.push_back({b + 1, std::hypot(x - bx[b], y - by[b]), 0.05});
      }
      if (k == 51) r.ranges[0].range_m = std::nan("");   // rejected by the runtime: nan
      if (k == 53) r.ranges[0].range_m = -1.0;           // rejected by the runtime: value
      if (k == 55) r.ranges.push_back({7, 500.0, 0.0});  // too long: counted (bad_range)
      r.n_ranges = static_cast<int16_t>(r.ranges.size());
      WriteEvent(&log, "CIVNAV_BEACON_RANGES", r);
    }
  }
  for (const char* mode : {"ekf", "rbpf"}) {
    SCOPED_TRACE(mode);
    const std::string tag = mode;
    std::string config = ReadText(kConfigDir + "beacons_" + tag + ".ini");
    if (tag == "rbpf" &&
        !std::filesystem::exists(
            "/usr/share/mrpt/config_files/rbpf-slam/RO-SLAM_simulatedData_MC.ini")) {
      std::printf("rbpf skipped: MRPT's RO-SLAM ini absent\n");
      continue;
    }
    WriteText(d / (tag + ".ini"), config);
    std::string out;
    ASSERT_EQ(RunSlam(d / (tag + ".ini"), d / "bad.lcmlog", d, tag, "", &out), 0) << out;
    for (const char* kind :
         {"nan 1", "value 1", "odometry_jump 1", "bad_range 1", "odometry_gap 1"}) {
      EXPECT_NE(out.find(kind), std::string::npos) << kind << ": " << out;
    }
    const auto events = ReadEvents(d / (tag + ".lcmlog"));
    EXPECT_EQ(Valid<pose2d_t>(events, "CIVNAV_ROBOT_POSE").size(), 200u);  // 201, one jump
    Valid<beacon_map_t>(events, "CIVNAV_BEACON_MAP");                      // each finite
    EXPECT_EQ(TumRows(d / (tag + "/path.tum")), 200u);
    const auto est = ReadBeacons(d / (tag + "/beacons.csv"));
    EXPECT_EQ(est.size(), 3u);  // 1, 2, 3; ID 7's only range was refused
    for (const auto& [id, b] : est) {
      EXPECT_NE(b.state, "gathering") << id;
      // Placed near the truth (odometry exact here, ranges exact).
      EXPECT_LT(std::hypot(b.x - (id == 1   ? 10
                                  : id == 2 ? 20
                                            : 4),
                           b.y - (id == 1   ? 5
                                  : id == 2 ? -6
                                            : -7)),
                0.5)
          << id << ": " << b.x << ", " << b.y;
    }
  }
}

}  // namespace
}  // namespace civnav
