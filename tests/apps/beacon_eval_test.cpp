// civnav-eval's beacon scoring end to end through file:// logs: civnav-sim beacons -> beacon-slam
// (the shipped config) -> civnav-eval with bounds, and civnav-eval on a truth log, beacons.csv,
// path.tum and tags.csv written here with known errors (input the simulator did not make).
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "apps_test_util.h"
#include "civnav/core/csv.h"
#include "log_events.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::ReadText;
using apps_test::RunCmd;
using apps_test::WriteEvent;
using apps_test::WriteText;

const std::string kShipped = std::string(CIVNAV_SOURCE_DIR) + "/config/beacon_slam.ini";

std::string Url(const std::string& path, const std::string& query) {
  return "'file://" + path + "?" + query + "'";
}

// The rows of a CSV file as column name -> field, one map per row.
std::vector<std::map<std::string, std::string>> Table(const std::string& path) {
  CsvReader csv(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::vector<std::string> f;
  while (csv.Next(&f)) {
    std::map<std::string, std::string> r;
    for (size_t i = 0; i < f.size(); ++i) r[csv.header()[i]] = f[i];
    rows.push_back(r);
  }
  return rows;
}

// The row whose `key` columns equal `values`.
std::map<std::string, std::string> Find(const std::vector<std::map<std::string, std::string>>& t,
                                        const std::map<std::string, std::string>& want) {
  for (const auto& r : t) {
    bool all = true;
    for (const auto& [k, v] : want) all = all && r.count(k) && r.at(k) == v;
    if (all) return r;
  }
  ADD_FAILURE() << "no row with the values asked for";
  return {};
}

double D(const std::map<std::string, std::string>& r, const std::string& k) {
  return r.count(k) ? std::stod(r.at(k)) : std::nan("");
}

TEST(BeaconEval, SimulatedWalkersThroughBeaconSlamAndCivnavEval) {
  Dir d("beacon_eval_sim");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + CIVNAV_SOURCE_DIR +
                       "/config/beacons_walkers.ini --out " + Url(d / "sim.lcmlog", "mode=w"),
                   &out),
            0)
      << out;
  ASSERT_EQ(RunCmd(std::string(BEACON_SLAM_EXE) + " --config " + kShipped + " --in " +
                       Url(d / "sim.lcmlog", "speed=0") + " --out " +
                       Url(d / "slam.lcmlog", "mode=w") + " --results " + (d / "res") + " --seed 1",
                   &out),
            0)
      << out;
  // The simulator turns at its finite rate: the shipped config rejects no step as a jump.
  EXPECT_EQ(out.find("odometry_jump"), std::string::npos) << out;
  EXPECT_NE(out.find("rejected 0,"), std::string::npos) << out;

  // A tags.csv from the true tag positions, 0.3 m off in x and 0.4 m in y (0.5 m), as the tag
  // filter would write it.
  {
    CsvWriter tags(d / "tags.csv", {"utime", "tag", "x", "y", "sxx", "sxy", "syy"});
    for (const apps_test::Event& e : apps_test::ReadEvents(d / "sim.lcmlog")) {
      if (e.channel != "GT_TAG_POSES") continue;
      pose2d_t p;
      ASSERT_EQ(p.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
                static_cast<int>(e.data.size()));
      tags.Begin()
          .Int(p.utime)
          .Int(p.id)
          .Real(p.x_m + 0.3)
          .Real(p.y_m + 0.4)
          .Real(0.25)
          .Real(0)
          .Real(0.25)
          .End();
    }
  }
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "sim.lcmlog") + " --run " +
                       (d / "slam.lcmlog") + " --results " + (d / "eval") + " --beacons " +
                       (d / "res/beacons.csv") + " --path " + (d / "res/path.tum") + " --tags " +
                       (d / "tags.csv"),
                   &out),
            0)
      << out;
  std::printf("%s\n", out.c_str());
  for (const char* f : {"report.md", "beacon_summary.csv", "beacon_errors.csv", "path_summary.csv",
                        "path_errors.csv", "tag_summary.csv", "beacons_map.png", "path_error.png",
                        "provenance.ini"}) {
    EXPECT_TRUE(std::filesystem::exists(d / ("eval/" + std::string(f)))) << f;
  }
  EXPECT_GT(std::filesystem::file_size(d / "eval/path_error.png"), 5000u);
  const auto beacons = Table(d / "eval/beacon_summary.csv");
  for (const char* source : {"CIVNAV_BEACON_MAP (last)", "beacons.csv"}) {
    const auto se2 = Find(beacons, {{"estimate", source}, {"frame", "SE(2)"}});
    EXPECT_EQ(se2.at("beacons"), "15") << source;
    EXPECT_EQ(se2.at("missing"), "0") << source;
    // Bounds with margin over the measured figures (docs/beacons.md: 0.22 / 0.31 m).
    EXPECT_LT(D(se2, "rms_m"), 0.5) << source;
    EXPECT_LT(D(se2, "max_m"), 1.0) << source;
    const auto gt = Find(beacons, {{"estimate", source}, {"frame", "truth"}});
    EXPECT_GE(D(gt, "rms_m"), D(se2, "rms_m")) << source;  // the fit can only lower the RMS
    EXPECT_LT(D(gt, "rms_m"), 1.5) << source;
    const auto sim = Find(beacons, {{"estimate", source}, {"frame", "similarity"}});
    EXPECT_NEAR(D(sim, "scale"), 1.0, 0.05) << source;
  }
  const auto paths = Table(d / "eval/path_summary.csv");
  for (const char* source : {"CIVNAV_ROBOT_POSE", "path.tum"}) {
    const auto p = Find(paths, {{"estimate", source}});
    EXPECT_EQ(p.at("matched"), p.at("truth_poses")) << source;
    EXPECT_GE(D(p, "coverage"), 0.999) << source;
    EXPECT_LT(D(p, "ate_se2_m"), 0.6) << source;
    EXPECT_LE(D(p, "ate_se2_m"), D(p, "ate_m")) << source;
  }
  // Only the online poses carry a covariance.
  EXPECT_TRUE(std::isfinite(D(Find(paths, {{"estimate", "CIVNAV_ROBOT_POSE"}}), "mean_nees")));
  EXPECT_TRUE(std::isnan(D(Find(paths, {{"estimate", "path.tum"}}), "mean_nees")));
  const auto tags = Table(d / "eval/tag_summary.csv");
  // Three walkers, from the tags.csv written here and from beacon-slam's CIVNAV_TAG_POSES (the
  // tags as the filter runs, on the map still being built: scored, not bounded here).
  ASSERT_EQ(tags.size(), 6u);
  size_t from_file = 0;
  for (const auto& t : tags) {
    if (t.at("estimate") != "tags.csv") {
      EXPECT_EQ(t.at("estimate"), "CIVNAV_TAG_POSES");
      EXPECT_TRUE(std::isfinite(D(t, "rmse_m")));
      continue;
    }
    ++from_file;
    EXPECT_EQ(t.at("matched"), t.at("truth"));
    EXPECT_NEAR(D(t, "rmse_m"), 0.5, 1e-9);
    EXPECT_NEAR(D(t, "mean_nees"), 1.0, 1e-9);  // (0.09 + 0.16) / 0.25
  }
  EXPECT_EQ(from_file, 3u);
  const std::string report = ReadText(d / "eval/report.md");
  EXPECT_NE(report.find("## Beacon map"), std::string::npos);
  EXPECT_NE(report.find("## Path"), std::string::npos);
  EXPECT_NE(report.find("## Tags"), std::string::npos);
  EXPECT_NE(report.find("95% band"), std::string::npos);
  EXPECT_NE(out.find("after SE(2)"), std::string::npos) << out;
}

// A truth log written here (4 surveyed beacons, a straight 10 s path every 0.5 s) and result
// files with known errors: beacons rotated by 90 degrees about the origin and one missing, the
// path 0.2 m to the side with a gap.
TEST(BeaconEval, HandWrittenTruthAndResultFiles) {
  Dir d("beacon_eval_hand");
  {
    lcm::LogFile log(d / "truth.lcmlog", "w");
    beacon_map_t map{};
    map.utime = 1;
    const double xy[4][2] = {{10, 0}, {0, 10}, {-10, 0}, {5, 5}};
    for (int i = 0; i < 4; ++i) {
      beacon_t b{};
      b.id = 20 + i;
      b.x_m = xy[i][0];
      b.y_m = xy[i][1];
      map.beacons.push_back(b);
    }
    map.n_beacons = 4;
    WriteEvent(&log, "GT_BEACONS", map);
    for (int k = 0; k <= 20; ++k) {
      pose2d_t p{};
      p.utime = 1000000 + 500000 * k;
      p.id = -1;
      p.x_m = 0.5 * k;
      WriteEvent(&log, "GT_POSE", p);
    }
  }
  // The run log carries nothing to score: only the files do.
  {
    lcm::LogFile log(d / "run.lcmlog", "w");
    pose2d_t other{};
    other.utime = 5;
    other.id = 3;
    WriteEvent(&log, "SOMETHING_ELSE", other);
  }
  // Beacons rotated by +90 degrees: (x, y) -> (-y, x); beacon 23 not placed.
  WriteText(d / "beacons.csv",
            "id,x,y,z,sxx,sxy,syy,state\n20,0,10,0,0.01,0,0.01,converged\n"
            "21,-10,0,0,0.01,0,0.01,converged\n22,0,-10,0,0.01,0,0.01,converged\n"
            "23,nan,nan,0,nan,nan,nan,gathering\n");
  // The path 0.2 m to the side, nothing from 6 s to 8 s (truth poses at 6.0 ... 8.0 s unmatched).
  std::string tum;
  for (int k = 0; k <= 20; ++k) {
    const double t = 1.0 + 0.5 * k;
    if (t >= 6.0 - 1e-9 && t <= 8.0 + 1e-9) continue;
    char line[128];
    std::snprintf(line, sizeof line, "%.6f %.3f 0.2 0 0 0 0 1\n", t + 0.01, 0.5 * k);
    tum += line;
  }
  WriteText(d / "path.tum", tum);
  std::string out;
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval") + " --beacons " +
                       (d / "beacons.csv") + " --path " + (d / "path.tum"),
                   &out),
            0)
      << out;
  const auto b = Table(d / "eval/beacon_summary.csv");
  const auto gt = Find(b, {{"estimate", "beacons.csv"}, {"frame", "truth"}});
  const auto se2 = Find(b, {{"estimate", "beacons.csv"}, {"frame", "SE(2)"}});
  EXPECT_EQ(gt.at("beacons"), "3");
  EXPECT_EQ(gt.at("missing"), "1");
  EXPECT_NEAR(D(gt, "rms_m"), 10 * std::sqrt(2.0), 1e-9);  // each 90 degrees about the origin
  EXPECT_NEAR(D(se2, "rms_m"), 0, 1e-9);
  EXPECT_NEAR(D(se2, "rotation_deg"), -90, 1e-9);
  EXPECT_NEAR(D(gt, "mean_nees"), 200 / 0.01, 1e-6);
  EXPECT_NE(ReadText(d / "eval/report.md").find("| 3/4 | 23 |"), std::string::npos);
  const auto p = Table(d / "eval/path_summary.csv");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].at("matched"), "16");  // 21 truth poses, 5 in the gap
  EXPECT_NEAR(D(p[0], "ate_m"), 0.2, 1e-9);
  EXPECT_NEAR(D(p[0], "ate_se2_m"), 0, 1e-9);
  // Truth poses at 6.0-8.0 s unmatched: they stand for [5.75, 8.25] of the 10 s span.
  EXPECT_NEAR(D(p[0], "coverage"), 0.75, 1e-9);
  EXPECT_NE(out.find("missing 23"), std::string::npos) << out;

  // Channels renamed in [channels]: with the truth pose on a channel the log does not have, only
  // the beacons are scored; an unknown key stops civnav-eval (exit 2).
  WriteText(d / "channels.ini", "[channels]\ntruth_pose = NOT_IN_THE_LOG\n");
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval_ch") + " --beacons " +
                       (d / "beacons.csv") + " --path " + (d / "path.tum") + " --channels " +
                       (d / "channels.ini"),
                   &out),
            0)
      << out;
  EXPECT_TRUE(std::filesystem::exists(d / "eval_ch/beacon_summary.csv"));
  EXPECT_FALSE(std::filesystem::exists(d / "eval_ch/path_summary.csv"));
  WriteText(d / "bogus.ini", "[channels]\nrobot_pose_typo = X\n");
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval_bogus") + " --channels " +
                       (d / "bogus.ini"),
                   &out),
            2)
      << out;
  EXPECT_NE(out.find("robot_pose_typo"), std::string::npos) << out;

  // A tolerance below the 10 ms offset matches no pose; nothing else to score then fails (1).
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval2") + " --path " +
                       (d / "path.tum") + " --time-tolerance 0.005",
                   &out),
            0)
      << out;
  EXPECT_EQ(Table(d / "eval2/path_summary.csv")[0].at("matched"), "0");
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval3"),
                   &out),
            1)
      << out;
  EXPECT_NE(out.find("nothing to score"), std::string::npos) << out;
  // A malformed beacons.csv: exit 1, the file and line named.
  WriteText(d / "bad.csv", "id,x,y\n20,1,2\n21,oops,2\n");
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval4") + " --beacons " +
                       (d / "bad.csv"),
                   &out),
            1)
      << out;
  EXPECT_NE(out.find("bad.csv:3: x 'oops' is not a number"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval5") + " --time-tolerance -1",
                   &out),
            2)
      << out;
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "truth.lcmlog") + " --run " +
                       (d / "run.lcmlog") + " --results " + (d / "eval6") + " --path " +
                       (d / "absent.tum"),
                   &out),
            2)
      << out;
}

}  // namespace
}  // namespace civnav
