// beacon-slam end to end through file:// logs: a simulated log scored against its ground truth,
// GT_* channels never read, bad input counted without a NaN published, seeds and particle count
// from the command line, and CMU Plaza 1 by reference (skipped with a reason when absent).
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <mrpt/io/CFileInputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/serialization/CArchive.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "apps_test_util.h"
#include "civnav/runtime/validate.h"
#include "log_events.h"
#include "tag_score.h"  // bench/beacons: tags.csv against GT_TAG_POSES
#include "valid_messages.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::ReadText;
using apps_test::RunCmd;
using apps_test::WriteText;

using apps_test::Event;
using apps_test::ReadEvents;
using apps_test::WriteEvent;

// Every message on `channel`, decoded exactly and valid (so finite).
template <class T>
std::vector<T> Messages(const std::vector<Event>& events, const std::string& channel) {
  return apps_test::ValidMessages<T>(events, channel);
}

std::string Url(const std::string& path, const std::string& query) {
  return "'file://" + path + "?" + query + "'";
}

// Runs beacon-slam; returns its exit status, *out its output.
int RunSlam(const std::string& config, const std::string& in, const std::string& out_log,
            const std::string& results, const std::string& extra, std::string* out) {
  return RunCmd(std::string(BEACON_SLAM_EXE) + " --config " + config + " --in " +
                    Url(in, "speed=0") + " --out " + Url(out_log, "mode=w") +
                    (results.empty() ? "" : " --results " + results) + " " + extra,
                out);
}

struct Row {
  int id;
  double x, y, z, sxx, sxy, syy;
  std::string state;
};

std::vector<Row> ReadBeaconsCsv(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("id,x,y,z,sxx,sxy,syy,state", 0), 0u) << line;
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    Row r{};
    char state[64] = {0};
    EXPECT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%lf,%lf,%lf,%63[a-z]", &r.id, &r.x, &r.y,
                          &r.z, &r.sxx, &r.sxy, &r.syy, state),
              8)
        << line;
    r.state = state;
    rows.push_back(r);
  }
  return rows;
}

struct Xy {
  double x, y;
};

// Rigid 2D fit of est onto truth (least squares); RMS and max of the residuals, before and after.
struct Errors {
  double rms = 0, max = 0, rms_se2 = 0, max_se2 = 0;
};

Errors Score(const std::vector<Xy>& est, const std::vector<Xy>& truth) {
  Errors e;
  const size_t n = est.size();
  if (n == 0) return e;
  Xy pc{0, 0}, qc{0, 0};
  for (size_t i = 0; i < n; ++i) {
    pc.x += est[i].x / n;
    pc.y += est[i].y / n;
    qc.x += truth[i].x / n;
    qc.y += truth[i].y / n;
  }
  double s = 0, c = 0;
  for (size_t i = 0; i < n; ++i) {
    const double px = est[i].x - pc.x, py = est[i].y - pc.y;
    const double qx = truth[i].x - qc.x, qy = truth[i].y - qc.y;
    s += px * qy - py * qx;
    c += px * qx + py * qy;
  }
  const double a = std::atan2(s, c);
  for (size_t i = 0; i < n; ++i) {
    const double d = std::hypot(est[i].x - truth[i].x, est[i].y - truth[i].y);
    const double px = est[i].x - pc.x, py = est[i].y - pc.y;
    const double fx = qc.x + std::cos(a) * px - std::sin(a) * py;
    const double fy = qc.y + std::sin(a) * px + std::cos(a) * py;
    const double f = std::hypot(fx - truth[i].x, fy - truth[i].y);
    e.rms += d * d / n;
    e.rms_se2 += f * f / n;
    e.max = std::max(e.max, d);
    e.max_se2 = std::max(e.max_se2, f);
  }
  e.rms = std::sqrt(e.rms);
  e.rms_se2 = std::sqrt(e.rms_se2);
  return e;
}

// The beacons of beacons.csv against GT_BEACONS of the input log: every ID present, finite.
Errors ScoreBeacons(const std::vector<Row>& rows, const beacon_map_t& truth) {
  std::map<int, Row> by_id;
  for (const Row& r : rows) by_id[r.id] = r;
  std::vector<Xy> est, gt;
  for (const beacon_t& b : truth.beacons) {
    const auto it = by_id.find(b.id);
    EXPECT_NE(it, by_id.end()) << "beacon " << b.id << " missing";
    if (it == by_id.end()) continue;
    EXPECT_TRUE(std::isfinite(it->second.x) && std::isfinite(it->second.y)) << b.id;
    est.push_back({it->second.x, it->second.y});
    gt.push_back({b.x_m, b.y_m});
    std::printf("  beacon %d: estimate (%.2f, %.2f) %s, truth (%.2f, %.2f)\n", b.id, it->second.x,
                it->second.y, it->second.state.c_str(), b.x_m, b.y_m);
  }
  return Score(est, gt);
}

// path.tum against GT_POSE: each truth pose with the path pose nearest in time.
Errors ScorePath(const std::string& tum, const std::vector<pose2d_t>& truth, size_t* rows) {
  std::istringstream in(ReadText(tum));
  std::vector<double> t;
  std::vector<Xy> p;
  std::string line;
  while (std::getline(in, line)) {
    double v[8];
    apps_test::ReadTumRow(line, v);
    EXPECT_NEAR(v[6] * v[6] + v[7] * v[7], 1.0, 1e-9) << line;
    if (!t.empty()) {
      EXPECT_GE(v[0], t.back()) << line;
    }
    t.push_back(v[0]);
    p.push_back({v[1], v[2]});
  }
  *rows = t.size();
  std::vector<Xy> est, gt;
  for (const pose2d_t& g : truth) {
    const double tg = 1e-6 * static_cast<double>(g.utime);
    auto it = std::lower_bound(t.begin(), t.end(), tg);
    if (it == t.end()) --it;
    if (it != t.begin() && std::fabs(*(it - 1) - tg) < std::fabs(*it - tg)) --it;
    est.push_back(p[static_cast<size_t>(it - t.begin())]);
    gt.push_back({g.x_m, g.y_m});
  }
  return Score(est, gt);
}

std::string Field(const std::string& out, const std::string& key) {
  const size_t at = out.find(key + "=");
  if (at == std::string::npos) return "";
  const size_t from = at + key.size() + 1;
  return out.substr(from, out.find_first_of(", \n", from) - from);
}

size_t CountBeaconsInMrptFile(const std::string& path) {
  mrpt::maps::CBeaconMap map;
  mrpt::io::CFileInputStream f(path);
  auto arch = mrpt::serialization::archiveFrom(f);
  arch >> map;
  return map.size();
}

const std::string kShipped = std::string(CIVNAV_SOURCE_DIR) + "/config/beacon_slam.ini";

// The simulator turns at a finite rate ([robot] turn_rate_rad_s), so the shipped config serves
// its logs as it serves real ones.
std::string SimConfig(const Dir&) { return kShipped; }

// Runs civnav-sim on config/<scenario>; `edit` (from, to) changes one line of a copy first.
std::string Simulate(const Dir& d, const std::string& scenario,
                     const std::pair<std::string, std::string>& edit = {}) {
  std::string config = std::string(CIVNAV_SOURCE_DIR) + "/config/" + scenario;
  if (!edit.first.empty()) {
    std::string text = ReadText(config);
    const size_t at = text.find(edit.first);
    EXPECT_NE(at, std::string::npos) << edit.first;
    if (at != std::string::npos) text.replace(at, edit.first.size(), edit.second);
    WriteText(d / "scenario.ini", text);
    config = d / "scenario.ini";
  }
  std::string out;
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + config + " --out " +
                       Url(d / "sim.lcmlog", "mode=w"),
                   &out),
            0)
      << out;
  return d / "sim.lcmlog";
}

// A scenario and the bounds asserted on it: beacons after SE(2) (RMS, max; < 0: not asserted)
// and the path ATE after SE(2).
struct Scenario {
  const char* file;
  double beacon_rms_m, beacon_max_m, path_ate_m;
  bool tags;
};

class SimulatedLog : public ::testing::TestWithParam<Scenario> {};

TEST_P(SimulatedLog, EveryBeaconMappedAndOnePosePerOdometryStep) {
  Dir d("bslam_sim");
  const Scenario& sc = GetParam();
  const std::string log = Simulate(d, sc.file);
  std::string out;
  ASSERT_EQ(RunSlam(SimConfig(d), log, d / "out.lcmlog", d / "res", "", &out), 0) << out;
  const auto in = ReadEvents(log);
  const auto truth = Messages<beacon_map_t>(in, "GT_BEACONS");
  ASSERT_EQ(truth.size(), 1u);
  const auto odometry = Messages<odometry_t>(in, "CIVNAV_ODOMETRY");
  const std::vector<Row> rows = ReadBeaconsCsv(d / "res/beacons.csv");
  EXPECT_EQ(rows.size(), truth[0].beacons.size());
  for (const Row& r : rows) EXPECT_NE(r.state, "gathering") << r.id;
  const Errors b = ScoreBeacons(rows, truth[0]);
  size_t path_rows = 0;
  const Errors p = ScorePath(d / "res/path.tum", Messages<pose2d_t>(in, "GT_POSE"), &path_rows);
  EXPECT_EQ(path_rows, odometry.size());
  std::printf(
      "%s: beacons RMS %.3f max %.3f m (truth frame), %.3f / %.3f after SE(2); path "
      "ATE %.3f / %.3f m; %s\n",
      sc.file, b.rms, b.max, b.rms_se2, b.max_se2, p.rms, p.rms_se2, out.c_str());
  // The bounds this filter meets on the scenario with margin (measured: docs/beacons.md).
  if (sc.beacon_rms_m > 0) {
    EXPECT_LT(b.rms_se2, sc.beacon_rms_m);
    EXPECT_LT(b.max_se2, sc.beacon_max_m);
  }
  EXPECT_LT(p.rms_se2, sc.path_ate_m);
  EXPECT_EQ(Field(out, "beacons"), std::to_string(truth[0].beacons.size()));
  EXPECT_FALSE(Field(out, "filter_cpu_s").empty()) << out;
  EXPECT_FALSE(Field(out, "resamplings").empty()) << out;
  EXPECT_EQ(Field(out, "tag_epochs") != "0", sc.tags) << out;
  // Published as it runs: one pose per odometry step, maps after range updates, all valid.
  const auto events = ReadEvents(d / "out.lcmlog");
  EXPECT_EQ(Messages<pose2d_t>(events, "CIVNAV_ROBOT_POSE").size(), odometry.size());
  const auto maps = Messages<beacon_map_t>(events, "CIVNAV_BEACON_MAP");
  ASSERT_FALSE(maps.empty());
  EXPECT_EQ(maps.back().beacons.size(), truth[0].beacons.size());
  EXPECT_EQ(CountBeaconsInMrptFile(d / "res/beacons.mrpt"), truth[0].beacons.size());
  EXPECT_TRUE(std::filesystem::file_size(d / "res/map.png") > 1000);
  // Tags: live on CIVNAV_TAG_POSES, and tags.csv on the finished map against GT_TAG_POSES.
  const auto live_tags = Messages<pose2d_t>(events, "CIVNAV_TAG_POSES");
  const std::string header = ReadText(d / "res/tags.csv").substr(0, 40);
  EXPECT_EQ(header.rfind("utime,tag,x,y,sxx,sxy,syy,method\n", 0), 0u) << header;
  if (!sc.tags) {
    EXPECT_TRUE(live_tags.empty());
    return;
  }
  const auto tag_truth = Messages<pose2d_t>(in, "GT_TAG_POSES");
  EXPECT_GT(live_tags.size(), tag_truth.size() * 9 / 10);
  for (const auto& t : live_tags) {
    EXPECT_TRUE(t.id >= 0 && t.id <= 2) << t.id;
    EXPECT_GT(t.covariance[0][0], 0.0);
  }
  EXPECT_FALSE(Field(out, "tag_latency_median_ms").empty()) << out;
  EXPECT_FALSE(Field(out, "tag_latency_max_ms").empty()) << out;
  EXPECT_TRUE(std::filesystem::file_size(d / "res/tags.png") > 1000);
  const bench::TagScores ts = bench::ScoreTags(log, d / "res");
  std::printf(
      "%s tags: pf RMSE %.3f m truth frame, %.3f m after the map's SE(2) fit (max %.3f); toa "
      "%.3f / %.3f m (max %.3f); %zu/%zu and %zu/%zu estimated\n",
      sc.file, ts.pf.rms, ts.pf.rms_map_se2, ts.pf.max_map_se2, ts.toa.rms, ts.toa.rms_map_se2,
      ts.toa.max_map_se2, ts.pf.matched, ts.pf.truth, ts.toa.matched, ts.toa.truth);
  EXPECT_EQ(ts.pf.matched, tag_truth.size());  // every epoch on the finished map
  EXPECT_GT(ts.toa.matched, tag_truth.size() * 9 / 10);
  // The target, 0.5 m on the SLAM map (measured 0.145 m: docs/beacons.md).
  EXPECT_LT(ts.pf.rms_map_se2, 0.3);
  EXPECT_LT(ts.pf.max_map_se2, 1.5);
  EXPECT_LT(ts.toa.rms_map_se2, 0.5);
}

INSTANTIATE_TEST_SUITE_P(BeaconSlamProgram, SimulatedLog,
                         // walkers: beacons 0, 4 and 14 were on their mirror images before
                         // the odometry-frame mirror decision (docs/beacons.md).
                         ::testing::Values(Scenario{"beacons_plaza_like.ini", 0.5, 1.0, 0.6, false},
                                           Scenario{"beacons_walkers.ini", 0.5, 1.0, 0.6, true}),
                         [](const ::testing::TestParamInfo<Scenario>& info) {
                           std::string name = info.param.file;  // beacons_<name>.ini
                           return name.substr(8, name.size() - 12);
                         });

// A scenario's log and the same log with every GT_* event removed give byte-identical outputs.
void CheckGroundTruthRemoval(const std::string& scenario, size_t min_tag_rows,
                             const std::pair<std::string, std::string>& edit = {}) {
  Dir d("bslam_gt");
  const std::string log = Simulate(d, scenario, edit);
  {
    lcm::LogFile in(log, "r"), out(d / "nogt.lcmlog", "w");
    ASSERT_TRUE(in.good() && out.good());
    int removed = 0;
    for (const lcm::LogEvent* e = in.readNextEvent(); e; e = in.readNextEvent()) {
      if (e->channel.rfind("GT_", 0) == 0) {
        ++removed;
        continue;
      }
      lcm::LogEvent copy = *e;
      out.writeEvent(&copy);
    }
    ASSERT_GT(removed, 0);
  }
  const std::string cfg = SimConfig(d);
  std::string out_a, out_b;
  ASSERT_EQ(RunSlam(cfg, log, d / "a.lcmlog", d / "a", "", &out_a), 0) << out_a;
  ASSERT_EQ(RunSlam(cfg, d / "nogt.lcmlog", d / "b.lcmlog", d / "b", "", &out_b), 0) << out_b;
  const std::string a_log = ReadText(d / "a.lcmlog");
  EXPECT_GT(a_log.size(), 1000u);
  EXPECT_EQ(a_log, ReadText(d / "b.lcmlog"));
  for (const char* f : {"beacons.csv", "path.tum", "beacons.mrpt", "tags.csv"}) {
    EXPECT_EQ(ReadText(d / (std::string("a/") + f)), ReadText(d / (std::string("b/") + f))) << f;
  }
  // The true poses are read for the error plot of --results only: there with them, absent
  // without them.
  EXPECT_TRUE(std::filesystem::exists(d / "a/path_error.png"));
  EXPECT_GT(std::filesystem::file_size(d / "a/path_error.png"), 1000u);
  EXPECT_FALSE(std::filesystem::exists(d / "b/path_error.png"));
  const std::string tags = ReadText(d / "a/tags.csv");
  EXPECT_GE(static_cast<size_t>(std::count(tags.begin(), tags.end(), '\n')), min_tag_rows + 1);
}

TEST(BeaconSlamProgram, GroundTruthChannelsRemovedGiveIdenticalOutputs) {
  CheckGroundTruthRemoval("beacons_plaza_like.ini", 0);
}

// The same with the walkers' tags: the live tag poses (in the output log) and tags.csv too
// (the scenario's first 120 s, to keep the test short).
TEST(BeaconSlamProgram, GroundTruthChannelsRemovedGiveIdenticalTags) {
  CheckGroundTruthRemoval("beacons_walkers.ini", 1000, {"duration_s = 600", "duration_s = 120"});
}

TEST(BeaconSlamProgram, SeedAndParticlesFromTheCommandLine) {
  Dir d("bslam_seed");
  const std::string log = Simulate(d, "beacons_plaza_like.ini");
  const std::string cfg = SimConfig(d);
  std::string out;
  ASSERT_EQ(RunSlam(cfg, log, d / "a.lcmlog", d / "a", "--seed 3 --particles 50", &out), 0) << out;
  EXPECT_EQ(Field(out, "particles"), "50") << out;
  ASSERT_EQ(RunSlam(cfg, log, d / "b.lcmlog", d / "b", "--seed 3 --particles 50", &out), 0) << out;
  ASSERT_EQ(RunSlam(cfg, log, d / "c.lcmlog", d / "c", "--seed 4 --particles 50", &out), 0) << out;
  EXPECT_EQ(ReadText(d / "a/path.tum"), ReadText(d / "b/path.tum"));
  EXPECT_NE(ReadText(d / "a/path.tum"), ReadText(d / "c/path.tum"));
  EXPECT_NE(ReadText(d / "c/provenance.ini").find("seed = 4"), std::string::npos);
  ASSERT_EQ(RunCmd(std::string(BEACON_SLAM_EXE) + " --help", &out), 0);
  EXPECT_NE(out.find("--seed N"), std::string::npos) << out;
  EXPECT_NE(out.find("--particles N"), std::string::npos) << out;
  EXPECT_EQ(RunSlam(cfg, log, d / "e.lcmlog", "", "--particles 0", &out), 2) << out;
}

// A log written here: a straight drive with ranges, and every kind of bad input among them.
TEST(BeaconSlamProgram, BadInputIsCountedAndNothingNonFiniteIsPublished) {
  Dir d("bslam_bad");
  {
    lcm::LogFile log(d / "bad.lcmlog", "w");
    beacon_ranges_t early{};
    early.utime = 500000;
    early.tag_id = -1;
    early.ranges = {{1, 5.0, 0.0}};
    early.n_ranges = 1;
    WriteEvent(&log, "CIVNAV_BEACON_RANGES", early);  // before the first odometry
    double x = 0;
    const double bx[2] = {10, 20}, by[2] = {5, -6};
    for (int k = 0; k <= 200; ++k) {
      odometry_t o{};
      o.utime = 1000000 + k * 100000 + (k >= 150 ? 5000000 : 0);  // a 5 s gap
      o.dx_m = k == 0 ? 0.0 : 0.1;
      x += o.dx_m;
      o.x_m = x;
      if (k == 120) {
        o.dx_m = 100;  // a jump
      }
      WriteEvent(&log, "CIVNAV_ODOMETRY", o);
      if (k % 2 == 1) {
        beacon_ranges_t r{};
        r.utime = o.utime;
        r.tag_id = -1;
        for (int b = 0; b < 2; ++b) {
          r.ranges.push_back({b + 1, std::hypot(x - bx[b], by[b]), 0.0});
        }
        if (k == 51) r.ranges[0].range_m = std::nan("");   // rejected: nan
        if (k == 53) r.ranges[0].range_m = -1.0;           // rejected: value
        if (k == 55) r.ranges.push_back({7, 500.0, 0.0});  // too long: counted
        if (k == 57) r.utime -= 150000;                    // older than the odometry
        r.n_ranges = static_cast<int16_t>(r.ranges.size());
        WriteEvent(&log, "CIVNAV_BEACON_RANGES", r);
      }
      if (k == 61 || k >= 181) {
        // A person's tag 4 between the beacons; late on, bad tag input.
        beacon_ranges_t t{};
        t.utime = o.utime;
        t.tag_id = 4;
        t.ranges = {{1, std::hypot(15 - bx[0], 1 - by[0]), 0.0},
                    {2, std::hypot(15 - bx[1], 1 - by[1]), 0.0}};
        // The runtime's validation rejects a message with a NaN (`nan`) or negative (`value`)
        // range, and one older than the channel's last (`backwards`), before the node sees it.
        if (k == 183) t.ranges.push_back({1, std::nan(""), 0.0});  // rejected: nan
        if (k == 185) t.ranges.push_back({9, 3.0, 0.0});           // counted: tag_unknown_beacon
        if (k == 187) t.ranges.push_back({2, 1000.0, 0.0});        // counted: tag_bad_range
        if (k == 189) t.utime -= 250000;                           // rejected: backwards
        if (k == 191) t.ranges = {{9, 3.0, 0.0}};                  // rejected: tag_no_usable_range
        t.n_ranges = static_cast<int16_t>(t.ranges.size());
        WriteEvent(&log, "CIVNAV_BEACON_RANGES", t);
      }
    }
  }
  std::string out;
  ASSERT_EQ(RunSlam(kShipped, d / "bad.lcmlog", d / "out.lcmlog", d / "res", "", &out), 0) << out;
  for (const char* kind : {"before_odometry 1", "value 1", "out_of_order 1", "odometry_jump 1",
                           "bad_range 1", "odometry_gap 1", "nan 2", "tag_unknown_beacon 2",
                           "tag_bad_range 1", "backwards 1", "tag_no_usable_range 1"}) {
    EXPECT_NE(out.find(kind), std::string::npos) << kind << ": " << out;
  }
  const auto events = ReadEvents(d / "out.lcmlog");
  const auto poses = Messages<pose2d_t>(events, "CIVNAV_ROBOT_POSE");
  EXPECT_EQ(poses.size(), 200u);                        // 201 odometry messages, one jump rejected
  Messages<beacon_map_t>(events, "CIVNAV_BEACON_MAP");  // each valid (finite)
  // Tag 4's epochs on the live map, each valid (finite), the bad ones left out.
  // Two beacons leave two mirror points for the tag: the epochs whose particles still straddle
  // both are counted (tag_unconverged), not published.
  const auto tags = Messages<pose2d_t>(events, "CIVNAV_TAG_POSES");
  size_t unconverged = 0;
  if (const size_t at = out.find("tag_unconverged "); at != std::string::npos) {
    unconverged = std::stoul(out.substr(at + 16));
  }
  EXPECT_GE(tags.size() + unconverged, 15u) << out;
  EXPECT_LE(tags.size() + unconverged,
            18u);  // 21 epochs, 3 rejected, the first maybe before the map
  for (const auto& t : tags) EXPECT_EQ(t.id, 4);
  EXPECT_EQ(Field(out, "tag_epochs"), "19") << out;  // those the runtime rejected are not kept
  size_t rows = 0;
  ScorePath(d / "res/path.tum", {}, &rows);
  EXPECT_EQ(rows, 200u);
  // Both beacons (and no other ID) in beacons.csv; ID 7's only range was refused, so it never
  // entered the map.
  std::set<int> ids;
  for (const Row& r : ReadBeaconsCsv(d / "res/beacons.csv")) ids.insert(r.id);
  EXPECT_EQ(ids, (std::set<int>{1, 2}));

  // With new beacons off and an empty map, every range is to an unknown ID: counted, rejected.
  std::string cfg = ReadText(kShipped);
  cfg.replace(cfg.find("new_beacons = true"), 18, "new_beacons = false");
  WriteText(d / "closed.ini", cfg);
  ASSERT_EQ(RunSlam(d / "closed.ini", d / "bad.lcmlog", d / "out2.lcmlog", "", "", &out), 0) << out;
  EXPECT_NE(out.find("unknown_beacon"), std::string::npos) << out;
  EXPECT_NE(out.find("beacons=0"), std::string::npos) << out;
  for (const auto& p : Messages<pose2d_t>(ReadEvents(d / "out2.lcmlog"), "CIVNAV_ROBOT_POSE")) {
    EXPECT_TRUE(std::isfinite(p.x_m));
  }
}

// The odometry's own covariance drives the motion noise when it is given and valid; an invalid
// one is counted (odometry_covariance_invalid) and the [motion] model used, the increment kept.
TEST(BeaconSlamProgram, ReportedOdometryCovarianceIsUsedAndInvalidOnesCounted) {
  Dir d("bslam_cov");
  {
    lcm::LogFile log(d / "cov.lcmlog", "w");
    double x = 0;
    for (int k = 0; k <= 30; ++k) {
      odometry_t o{};
      o.utime = 1000000 + k * 100000;
      o.dx_m = k == 0 ? 0.0 : 0.2;
      x += o.dx_m;
      o.x_m = x;
      if (k >= 1 && k <= 20) {
        o.covariance[0][0] = o.covariance[1][1] = 1e-6;
        o.covariance[2][2] = 1e-9;
      }
      // The runtime rejects a message with a NaN anywhere (`nan`) before the node sees it.
      if (k == 21) o.covariance[0][0] = std::nan("");
      if (k == 22) o.covariance[0][1] = 1e-6;   // not symmetric
      if (k == 23) o.covariance[2][2] = -1e-9;  // not positive semi-definite
      WriteEvent(&log, "CIVNAV_ODOMETRY", o);
    }
  }
  std::string out;
  ASSERT_EQ(RunSlam(kShipped, d / "cov.lcmlog", d / "out.lcmlog", "", "", &out), 0) << out;
  EXPECT_EQ(Field(out, "odometry_covariance_used"), "20") << out;
  EXPECT_NE(out.find("odometry_covariance_invalid 2"), std::string::npos) << out;
  EXPECT_NE(out.find("nan 1"), std::string::npos) << out;
  EXPECT_EQ(Field(out, "steps"), "29") << out;  // the two invalid ones are steps too
  for (const auto& p : Messages<pose2d_t>(ReadEvents(d / "out.lcmlog"), "CIVNAV_ROBOT_POSE")) {
    EXPECT_TRUE(std::isfinite(p.x_m) && std::isfinite(p.covariance[0][0]));
  }
  std::string cfg = ReadText(kShipped);
  cfg.replace(cfg.find("use_reported_covariance = true"), 30, "use_reported_covariance = false");
  WriteText(d / "off.ini", cfg);
  ASSERT_EQ(RunSlam(d / "off.ini", d / "cov.lcmlog", d / "out2.lcmlog", "", "", &out), 0) << out;
  EXPECT_EQ(Field(out, "odometry_covariance_used"), "0") << out;
  EXPECT_EQ(out.find("odometry_covariance_invalid"), std::string::npos) << out;
}

// The beacons of GT_BEACONS as an MRPT beacon map file (as beacon-slam writes beacons.mrpt).
void WriteMrptMap(const beacon_map_t& truth, double sigma, const std::string& path) {
  mrpt::maps::CBeaconMap bm;
  for (const beacon_t& t : truth.beacons) {
    mrpt::maps::CBeacon b;
    b.m_ID = t.id;
    b.m_typePDF = mrpt::maps::CBeacon::pdfGauss;
    b.m_locationGauss.mean = mrpt::poses::CPoint3D(t.x_m, t.y_m, 0.0);
    b.m_locationGauss.cov.setZero();
    b.m_locationGauss.cov(0, 0) = b.m_locationGauss.cov(1, 1) = sigma * sigma;
    bm.push_back(b);
  }
  mrpt::io::CFileOutputStream f(path);
  auto arch = mrpt::serialization::archiveFrom(f);
  arch << bm;
}

// Localization only on a map file the test writes (the scenario's true beacons, 10 cm): the
// beacons stay where the file puts them, the path is in the map's frame; the CSV and the MRPT
// file give the same run. And the ToA baseline on the same map.
TEST(BeaconSlamProgram, LocalizationOnlyAndToaOnASavedMap) {
  Dir d("bslam_loc");
  const std::string log = Simulate(d, "beacons_plaza_like.ini");
  const auto in = ReadEvents(log);
  const auto truth = Messages<beacon_map_t>(in, "GT_BEACONS");
  ASSERT_EQ(truth.size(), 1u);
  ASSERT_EQ(bench::WriteTruthMap(log, d / "map.csv", 0.1), truth[0].beacons.size());
  WriteMrptMap(truth[0], 0.1, d / "map.mrpt");
  const std::string cfg = SimConfig(d);
  std::string out;
  ASSERT_EQ(
      RunSlam(cfg, log, d / "a.lcmlog", d / "a", "--mode localize --map " + (d / "map.csv"), &out),
      0)
      << out;
  EXPECT_EQ(Field(out, "mode"), "localize") << out;
  const std::vector<Row> rows = ReadBeaconsCsv(d / "a/beacons.csv");
  ASSERT_EQ(rows.size(), truth[0].beacons.size());
  const Errors b = ScoreBeacons(rows, truth[0]);
  EXPECT_LT(b.max, 1e-9);  // fixed
  size_t path_rows = 0;
  const auto gt_pose = Messages<pose2d_t>(in, "GT_POSE");
  const Errors p = ScorePath(d / "a/path.tum", gt_pose, &path_rows);
  EXPECT_EQ(path_rows, Messages<odometry_t>(in, "CIVNAV_ODOMETRY").size());
  std::printf("localize: path ATE %.3f m truth frame; %s\n", p.rms, out.c_str());
  EXPECT_LT(p.rms, 0.5);  // SLAM on the same log: 1.10 m in the truth frame
  ASSERT_EQ(
      RunSlam(cfg, log, d / "b.lcmlog", d / "b", "--mode localize --map " + (d / "map.mrpt"), &out),
      0)
      << out;
  EXPECT_EQ(ReadText(d / "a/path.tum"), ReadText(d / "b/path.tum"));
  // The conventional baseline: a fix per ranging epoch (plaza_like ranges one beacon at a time:
  // the last 4 s of ranges, moved by odometry, as config/beacons_toa.ini).
  WriteText(d / "toa.ini", ReadText(cfg) + "\n[toa]\nwindow_s = 4\n");
  ASSERT_EQ(RunSlam(d / "toa.ini", log, d / "c.lcmlog", d / "c",
                    "--mode toa --map " + (d / "map.csv"), &out),
            0)
      << out;
  ASSERT_FALSE(ReadText(d / "c/path.tum").empty()) << out;
  const Errors t = ScorePath(d / "c/path.tum", gt_pose, &path_rows);
  std::printf("toa: path ATE %.3f m truth frame, %zu fixes; %s\n", t.rms, path_rows, out.c_str());
  EXPECT_GT(path_rows, 100u);
  EXPECT_EQ(Field(out, "toa_fixes"), std::to_string(path_rows));
  EXPECT_LT(t.rms, 3.0);    // measured 1.66 m (no outlier model, no calibration: docs/beacons.md)
  EXPECT_GT(t.rms, p.rms);  // the filter on the same map is better
  const auto fixes = Messages<pose2d_t>(ReadEvents(d / "c.lcmlog"), "CIVNAV_ROBOT_POSE");
  EXPECT_EQ(fixes.size(), path_rows);
  // The shipped configs of both modes load and select them.
  for (const char* m : {"localize", "toa"}) {
    ASSERT_EQ(RunSlam(std::string(CIVNAV_SOURCE_DIR) + "/config/beacons_" + m + ".ini", log,
                      d / "f.lcmlog", "", "--map " + (d / "map.csv"), &out),
              0)
        << out;
    EXPECT_EQ(Field(out, "mode"), m) << out;
  }
  // Localize without a map is a configuration error naming the key.
  EXPECT_EQ(RunSlam(cfg, log, d / "e.lcmlog", "", "--mode localize", &out), 2) << out;
  EXPECT_NE(out.find("[map]"), std::string::npos) << out;
}

// SLAM tied to the site by three surveyed beacons: the survey is the truth moved by a known
// rotation and translation, and the whole map and path come out in the survey's frame.
TEST(BeaconSlamProgram, SurveyedBeaconsTieTheMapToTheSite) {
  Dir d("bslam_survey");
  const std::string log = Simulate(d, "beacons_plaza_like.ini");
  const auto in = ReadEvents(log);
  const auto truth = Messages<beacon_map_t>(in, "GT_BEACONS");
  ASSERT_EQ(truth.size(), 1u);
  ASSERT_GE(truth[0].beacons.size(), 3u);
  const double a = 0.7, tx = 120.0, ty = -45.0;
  const auto site = [&](double x, double y) {
    return Xy{std::cos(a) * x - std::sin(a) * y + tx, std::sin(a) * x + std::cos(a) * y + ty};
  };
  std::string survey = "\n[survey]\nbeacons = ";
  beacon_map_t moved = truth[0];
  for (size_t i = 0; i < moved.beacons.size(); ++i) {
    const Xy q = site(moved.beacons[i].x_m, moved.beacons[i].y_m);
    moved.beacons[i].x_m = q.x;
    moved.beacons[i].y_m = q.y;
    if (i < 3) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s%d %.6f %.6f", i ? ", " : "", moved.beacons[i].id, q.x,
                    q.y);
      survey += buf;
    }
  }
  WriteText(d / "survey.ini", ReadText(SimConfig(d)) + survey + "\n");
  std::string out;
  ASSERT_EQ(RunSlam(d / "survey.ini", log, d / "a.lcmlog", d / "a", "", &out), 0) << out;
  EXPECT_EQ(Field(out, "survey_beacons"), "3") << out;
  const Errors b = ScoreBeacons(ReadBeaconsCsv(d / "a/beacons.csv"), moved);
  std::vector<pose2d_t> gt = Messages<pose2d_t>(in, "GT_POSE");
  for (pose2d_t& g : gt) {
    const Xy q = site(g.x_m, g.y_m);
    g.x_m = q.x;
    g.y_m = q.y;
  }
  size_t rows = 0;
  const Errors p = ScorePath(d / "a/path.tum", gt, &rows);
  std::printf("survey: beacons RMS %.3f max %.3f m, path ATE %.3f m in the site frame; %s\n", b.rms,
              b.max, p.rms, out.c_str());
  // In the site frame without any further fit. What this checks is the frame: a map left in the
  // odometry frame is off by tens of metres here (0.7 rad, 120 m). The map's own accuracy on this
  // scenario varies with the filter's seed (beacons RMS after SE(2) 0.07-0.91 m over seeds 1-10,
  // docs/beacons.md), so the bounds hold for the spread, not for one lucky seed.
  EXPECT_LT(b.rms, 1.0);
  EXPECT_LT(b.max, 1.5);
  EXPECT_LT(p.rms, 1.0);
  EXPECT_LT(std::stod(Field(out, "survey_fit_rms_m")), 0.6) << out;
}

TEST(BeaconSlamProgram, Plaza1ThroughTheImporter) {
  const std::string folder = std::string(CIVNAV_DATA_DIR) + "/plaza1";
  if (!std::filesystem::exists(folder + "/Plaza1_TD.txt")) {
    GTEST_SKIP() << "Plaza 1 not found at " << folder << " (the shared data folder is absent)";
  }
  Dir d("bslam_plaza1");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " plaza " + folder + " --out " + (d / "p.lcmlog"), &out), 0)
      << out;
  // 1,000 particles, the count of the Plaza targets (about 1.2 s of filter CPU).
  ASSERT_EQ(
      RunSlam(kShipped, d / "p.lcmlog", d / "out.lcmlog", d / "res", "--particles 1000", &out), 0)
      << out;
  const auto in = ReadEvents(d / "p.lcmlog");
  const auto truth = Messages<beacon_map_t>(in, "GT_BEACONS");
  ASSERT_EQ(truth.size(), 1u);
  const std::vector<Row> rows = ReadBeaconsCsv(d / "res/beacons.csv");
  EXPECT_EQ(rows.size(), 4u);
  const Errors b = ScoreBeacons(rows, truth[0]);
  size_t path_rows = 0;
  const Errors p = ScorePath(d / "res/path.tum", Messages<pose2d_t>(in, "GT_POSE"), &path_rows);
  EXPECT_EQ(path_rows, Messages<odometry_t>(in, "CIVNAV_ODOMETRY").size());
  EXPECT_EQ(CountBeaconsInMrptFile(d / "res/beacons.mrpt"), 4u);
  // The shipped config's seed 1 with 1,000 particles. Over seeds 1-10 (docs/beacons.md) the
  // beacons after SE(2) are 0.08-0.66 m RMS, 0.09-0.74 m max (the beacon target is met on
  // 6 of 10 seeds), the path 0.41-0.45 m ATE (met on all): the bounds hold for that spread. Plaza
  // 1's radios read 7% long (a fit of the ranges against the survey and the GPS path gives scale
  // 1.069, bias 0.03 m): the sampled calibration learns it, and the map is the right size.
  EXPECT_LT(b.rms_se2, 0.75);
  EXPECT_LT(b.max_se2, 0.8);
  EXPECT_LT(p.rms_se2, 0.5);
  const size_t at = out.find("range_scale=");
  ASSERT_NE(at, std::string::npos) << out;
  const double scale = std::stod(out.substr(at + 12));
  EXPECT_GT(scale, 1.04);
  EXPECT_LT(scale, 1.10);
  std::printf(
      "plaza1: beacons RMS %.3f max %.3f m (truth frame), %.3f / %.3f after SE(2); path "
      "ATE %.3f / %.3f m; %s\n",
      b.rms, b.max, b.rms_se2, b.max_se2, p.rms, p.rms_se2, out.c_str());
}

}  // namespace
}  // namespace civnav
