// The programs end to end: civnav-sim -> displacement-estimator -> civnav-eval through file://
// logs; a log with corrupt, truncated and NaN-carrying messages; configuration errors; the spot
// importer; and live UDP multicast inside a private network namespace.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include <civnav/chain_t.hpp>
#include <civnav/displacement_t.hpp>
#include <civnav/laser_spots_t.hpp>

#include "apps_test_util.h"
#include "civnav/convert/displacement.h"
#include "civnav/core/chi2.h"
#include "civnav/core/csv.h"
#include "civnav/displacement/kinematics.h"
#include "civnav/eval/scoring.h"

namespace {

using civnav::apps_test::Dir;
using civnav::apps_test::ReadText;
using civnav::apps_test::RunCmd;
using civnav::apps_test::StopWithSigint;
using civnav::apps_test::WaitForUdpPort;
using civnav::apps_test::WriteText;
namespace fs = std::filesystem;

std::string Source(const std::string& rel) { return std::string(CIVNAV_SOURCE_DIR) + "/" + rel; }

// displacement-estimator with `config` on the file:// log in_log, writing out_log (and results).
std::string EstimatorCmd(const std::string& config, const std::string& in_log,
                         const std::string& out_log, const std::string& results = "") {
  return std::string(ESTIMATOR_EXE) + " --config " + config + " --in 'file://" + in_log +
         "?speed=0' --out 'file://" + out_log + "?mode=w'" +
         (results.empty() ? "" : " --results " + results);
}

// civnav-sim from d/scenario.ini into d/sim.lcmlog.
std::string SimCmd(const Dir& d) {
  return std::string(SIM_EXE) + " --config " + (d / "scenario.ini") + " --out 'file://" +
         (d / "sim.lcmlog") + "?mode=w'";
}

// A short scenario: 3 modules, 20 s at 10 Hz, the paper's noise, screens split across hosts.
void WriteScenario(const Dir& d, bool split) {
  std::ifstream est(Source("config/demo_chain.ini"));
  std::stringstream s;
  s << est.rdbuf();
  std::string text = s.str();
  const auto pos = text.find("modules = 10");
  text.replace(pos, 12, "modules = 3 ");
  // Of the demo's two modules with a distance meter (1 and 6), keep module 1.
  const std::string six = "[module_6]\ndistance_meter = true\n";
  const auto pos6 = text.find(six);
  if (pos6 != std::string::npos) text.erase(pos6, six.size());
  WriteText(d / "est.ini", text);
  WriteText(d / "scenario.ini", std::string("[scenario]\nestimator_config = est.ini\n"
                                            "duration_s = 20\nrate_hz = 10\nseed = 11\n"
                                            "noise = uniform\nnoise_m = 0.001\nsplit_screens = ") +
                                    (split ? "true" : "false") +
                                    "\n[motion]\nbase = 0.1 1.02 100 0.001 0.002 0.003\n"
                                    "amplitude = 0.01 0 0 0 0 0\nomega_rad_s = 0.1 0 0 0 0 0\n");
}

// displacement-estimator from d/est.ini over d/sim.lcmlog into d/est.lcmlog and d/res; then
// civnav-eval into d/eval.
std::string EstimatorCmd(const Dir& d) {
  return EstimatorCmd(d / "est.ini", d / "sim.lcmlog", d / "est.lcmlog", d / "res");
}
std::string EvalCmd(const Dir& d) {
  return std::string(EVAL_EXE) + " --truth " + (d / "sim.lcmlog") + " --run " + (d / "est.lcmlog") +
         " --results " + (d / "eval");
}

std::map<std::string, double> ReadSummary(const std::string& path) {
  civnav::CsvReader r(path);
  std::map<std::string, double> rmse;
  std::vector<std::string> f;
  while (r.Next(&f))
    rmse[f[r.Column("estimate")] + "." + f[r.Column("parameter")]] = std::stod(f[r.Column("rmse")]);
  return rmse;
}

TEST(Programs, SimEstimatorEvalThroughLogs) {
  Dir d("pipeline");
  WriteScenario(d, true);
  std::string out;
  ASSERT_EQ(RunCmd(SimCmd(d), &out), 0) << out;
  ASSERT_EQ(RunCmd(EstimatorCmd(d), &out), 0) << out;
  // 201 epochs x 3 modules, each split into two messages; 603 solves + 603 EKF + 201 chains out.
  EXPECT_NE(out.find("displacement-estimator: in 1206, out 1407, rejected 0"), std::string::npos)
      << out;
  // The node's own summary fields: frames solved and the CPU time they took.
  EXPECT_NE(out.find(", frames=603, solve_cpu_s="), std::string::npos) << out;
  const double cpu = std::stod(out.substr(out.find("solve_cpu_s=") + 12));
  EXPECT_GT(cpu, 0.0);
  EXPECT_LT(cpu, 60.0);
  ASSERT_EQ(RunCmd(EvalCmd(d), &out), 0) << out;
  for (const char* f :
       {"res/poses.csv", "res/tracks.csv", "res/chain.csv", "res/displacement.csv",
        "res/module0.png", "eval/report.md", "eval/errors_module0.png", "eval/chain_sigma.png"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  // civnav-eval's results folder has its provenance too, with the summary line it printed.
  const std::string provenance = ReadText(d / "eval/provenance.ini");
  EXPECT_NE(provenance.find("program = civnav-eval\n"), std::string::npos) << provenance;
  EXPECT_NE(provenance.find("exit_status = 0\n"), std::string::npos) << provenance;
  EXPECT_NE(provenance.find("summary = civnav-eval: "), std::string::npos) << provenance;
  EXPECT_NE(out.find(provenance.substr(provenance.find("summary = ") + 10,
                                       provenance.find(" scored") - provenance.find("summary = "))),
            std::string::npos)
      << out;
  // Renamed channels: the estimator's [channels], and civnav-eval --channels with the same names.
  WriteText(d / "renamed.ini", "[channels]\ndisplacement = MY_SOLVES\n");
  WriteText(d / "est_renamed.ini", [&] {
    std::ifstream in(d / "est.ini");
    std::stringstream t;
    t << in.rdbuf() << "\n[channels]\ndisplacement = MY_SOLVES\n";
    return t.str();
  }());
  ASSERT_EQ(
      RunCmd(EstimatorCmd(d / "est_renamed.ini", d / "sim.lcmlog", d / "renamed.lcmlog"), &out), 0)
      << out;
  ASSERT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "sim.lcmlog") + " --run " +
                       (d / "renamed.lcmlog") + " --results " + (d / "eval2") + " --channels " +
                       (d / "renamed.ini"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("603 solves"), std::string::npos) << out;
  WriteText(d / "typo.ini", "[channels]\ndisplacment = MY_SOLVES\n");
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "sim.lcmlog") + " --run " +
                       (d / "renamed.lcmlog") + " --results " + (d / "eval3") + " --channels " +
                       (d / "typo.ini"),
                   &out),
            2)
      << out;
  EXPECT_NE(out.find("[channels] displacment: unknown key"), std::string::npos) << out;

  const auto rmse = ReadSummary(d / "eval/summary.csv");
  // +-1 mm uniform noise: x and y are determined to well under a millimetre per frame; psi to a
  // few mrad (two lasers 0.1 m apart); the EKF averages frames and does better on x.
  EXPECT_LT(rmse.at("solve.x"), 1.0e-3);
  EXPECT_LT(rmse.at("solve.y"), 1.0e-3);
  EXPECT_LT(rmse.at("solve.psi"), 8e-3);
  EXPECT_LT(rmse.at("ekf.x"), rmse.at("solve.x"));
  // displacement.csv: the reference epoch (the first) is exactly zero with zero sigma; a later
  // row is that station's translation change in chain.csv, in millimetres.
  {
    civnav::CsvReader disp(d / "res/displacement.csv");
    civnav::CsvReader chain(d / "res/chain.csv");
    std::map<std::pair<std::string, std::string>, std::vector<std::string>> chain_rows;
    std::vector<std::string> f;
    while (chain.Next(&f)) chain_rows[{f[0], f[1]}] = f;
    std::string first_utime;
    int rows = 0;
    while (disp.Next(&f)) {
      ++rows;
      if (first_utime.empty()) first_utime = f[disp.Column("utime")];
      const std::string station = f[disp.Column("station")];
      const double dx = std::stod(f[disp.Column("dx_mm")]);
      if (f[disp.Column("utime")] == first_utime) {
        EXPECT_EQ(dx, 0.0);
        EXPECT_EQ(std::stod(f[disp.Column("sx_mm")]), 0.0);
        continue;
      }
      const auto& now = chain_rows.at({f[disp.Column("utime")], station});
      const auto& ref = chain_rows.at({first_utime, station});
      EXPECT_NEAR(dx, (std::stod(now[2]) - std::stod(ref[2])) * 1e3, 1e-9);
      if (station != "0") {
        EXPECT_GT(std::stod(f[disp.Column("sx_mm")]), 0.0);
      }
    }
    EXPECT_EQ(rows, 201 * 4);  // 201 epochs x (3 modules + station 0)
    EXPECT_EQ(disp.header()[0], "utc");
  }
  // poses.csv: one row per frame and module with the covariance upper triangle.
  civnav::CsvReader poses(d / "res/poses.csv");
  EXPECT_EQ(poses.header().size(), 2u + 6u + 2u + 21u);
  EXPECT_EQ(poses.header().back(), "c55");
  std::vector<std::string> f;
  int rows = 0;
  while (poses.Next(&f)) ++rows;
  EXPECT_EQ(rows, 603);
}

// The screen cameras' images instead of spot messages: civnav-sim renders them, the estimator
// detects, maps and assigns the spots (config/paper_images_scenario.ini, shortened).
TEST(Programs, ScreenCameraImagesThroughTheEstimator) {
  Dir d("images");
  std::ifstream in(Source("config/paper_images_scenario.ini"));
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  text.replace(text.find("duration_s = 20"), 15, "duration_s = 2 ");
  text.replace(text.find("estimator_config = displacement_paper.ini"), 41,
               "estimator_config = " + Source("config/displacement_paper.ini"));
  WriteText(d / "scenario.ini", text);
  std::string out;
  ASSERT_EQ(RunCmd(SimCmd(d), &out), 0) << out;
  ASSERT_EQ(RunCmd(EstimatorCmd(Source("config/displacement_paper.ini"), d / "sim.lcmlog",
                                d / "est.lcmlog"),
                   &out),
            0)
      << out;
  // 21 epochs, two images each; every frame solved (21 solves, 21 EKF, 21 chains), none rejected.
  EXPECT_NE(out.find("displacement-estimator: in 42, out 63, rejected 0"), std::string::npos)
      << out;
  ASSERT_EQ(RunCmd(EvalCmd(d), &out), 0) << out;
  const auto rmse = ReadSummary(d / "eval/summary.csv");
  EXPECT_LT(rmse.at("solve.x"), 1e-4);  // sub-pixel centroids: ~0.03 mm, far below the +-1 mm
  EXPECT_LT(rmse.at("solve.y"), 1e-4);
  EXPECT_LT(rmse.at("solve.psi"), 1e-3);
}

// A chain whose modules differ: module 1 is 80 m long and carries a distance meter, so its z is
// measured (to about the meter's 1 mm), while module 0's stays at its prior.
TEST(Programs, ModulesWithTheirOwnDistanceAndDistanceMeter) {
  Dir d("modules");
  std::ifstream est(Source("config/displacement_paper.ini"));
  std::stringstream s;
  s << est.rdbuf();
  std::string text = s.str();
  text.replace(text.find("modules = 1 "), 12, "modules = 2 ");
  text +=
      "\n[distance_meter]\nenabled = false\norigin_m = 0 0 0\ndirection = 0 0 1\n"
      "[module_1]\nnominal_distance_m = 80\ndistance_meter = true\n";
  WriteText(d / "est.ini", text);
  WriteText(d / "scenario.ini",
            "[scenario]\nestimator_config = est.ini\nduration_s = 5\nrate_hz = 10\nseed = 4\n"
            "noise = uniform\nnoise_m = 0.001\nrange_noise_m = 0.001\n"
            "[motion]\nbase = 0.1 1.02 100.3 0.001 0.002 0.003\n");
  std::string out;
  ASSERT_EQ(RunCmd(SimCmd(d), &out), 0) << out;
  ASSERT_EQ(
      RunCmd(EstimatorCmd((d / "est.ini"), d / "sim.lcmlog", d / "o.lcmlog", d / "res"), &out), 0)
      << out;
  civnav::CsvReader poses(d / "res/poses.csv");
  std::vector<std::string> f;
  int rows[2] = {0, 0};
  while (poses.Next(&f)) {
    const int module = std::stoi(f[poses.Column("module")]);
    const double z = std::stod(f[poses.Column("z_m")]);
    const double sz = std::sqrt(std::stod(f[poses.Column("c22")]));
    ++rows[module];
    if (module == 1) {  // true z = 80.3: measured
      EXPECT_NEAR(z, 80.3, 0.005);
      EXPECT_LT(sz, 0.002);
    } else {  // true z = 100.3: held near the prior at 100 with its 5 cm sigma
      EXPECT_NEAR(sz, 0.05, 0.005);
      EXPECT_NEAR(z, 100.0, 0.01);
    }
  }
  EXPECT_EQ(rows[0], 51);
  EXPECT_EQ(rows[1], 51);
}

void Append(lcm::LogFile* log, const std::string& channel, const std::vector<uint8_t>& bytes);

// A structure that jumps (a settlement of 5 cm in y between two frames, far beyond the EKF's
// gate): the per-frame solves follow at once; the EKF, which gates every spot after the jump,
// starts again from the solves after a few frames instead of publishing a stale state.
TEST(Programs, EkfRestartsAfterAJumpItCannotFollow) {
  Dir d("jump");
  const auto g = civnav::displacement::ModuleGeometry::Paper();
  {
    lcm::LogFile log(d / "jump.lcmlog", "w");
    for (int k = 0; k < 40; ++k) {
      civnav::displacement::Vector6 p;
      p << 0.1, k < 20 ? 1.02 : 1.07, 100, 0.001, 0.002, 0.003;
      const auto obs = civnav::displacement::PredictAll(g, p, 0.0);
      const auto msg = civnav::convert::ToSpotsMessage(1000000 + 100000 * k, "s", 0, obs,
                                                       civnav::convert::Screens::kBoth);
      std::vector<uint8_t> b(msg.getEncodedSize());
      msg.encode(b.data(), 0, static_cast<int>(b.size()));
      Append(&log, "CIVNAV_SPOTS", b);
    }
  }
  std::string out;
  ASSERT_EQ(RunCmd(EstimatorCmd(Source("config/displacement_paper.ini"), d / "jump.lcmlog",
                                d / "o.lcmlog", d / "res"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("EKF re-initialised from the solve"), std::string::npos) << out;
  civnav::CsvReader tracks(d / "res/tracks.csv");
  std::vector<std::string> f;
  double last_y = 0;
  while (tracks.Next(&f)) last_y = std::stod(f[tracks.Column("y_m")]);
  EXPECT_NEAR(last_y, 1.07, 1e-3);  // tracking the new position by the end
}

// Appends raw bytes as an event of a log.
void Append(lcm::LogFile* log, const std::string& channel, const std::vector<uint8_t>& bytes) {
  lcm::LogEvent ev{};
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(bytes.size());
  ev.data = const_cast<uint8_t*>(bytes.data());
  log->writeEvent(&ev);
}

TEST(Programs, BadMessagesAreCountedAndTheLogIsProcessedToItsEnd) {
  Dir d("bad");
  WriteScenario(d, false);
  std::string out;
  ASSERT_EQ(RunCmd(SimCmd(d), &out), 0) << out;
  // Copy the log, spoiling one spots message in three ways every 50.
  int spoiled_corrupt = 0, spoiled_truncated = 0, spoiled_nan = 0, spoiled_sigma = 0, good = 0;
  {
    lcm::LogFile in(d / "sim.lcmlog", "r");
    lcm::LogFile outlog(d / "bad.lcmlog", "w");
    int n = 0;
    while (const lcm::LogEvent* ev = in.readNextEvent()) {
      std::vector<uint8_t> b(static_cast<uint8_t*>(ev->data),
                             static_cast<uint8_t*>(ev->data) + ev->datalen);
      if (ev->channel == "CIVNAV_SPOTS") {
        ++n;
        if (n % 50 == 1) {
          auto c = b;
          // n_spots (after hash 8, utime 8, "sim" 4+4, module 4) claims 32767 spots
          c[28] = 0x7f;
          c[29] = 0xff;
          Append(&outlog, ev->channel, c);
          ++spoiled_corrupt;
        } else if (n % 50 == 2) {
          Append(&outlog, ev->channel, std::vector<uint8_t>(b.begin(), b.begin() + b.size() / 2));
          ++spoiled_truncated;
        } else if (n % 50 == 4) {
          civnav::laser_spots_t m;
          m.decode(b.data(), 0, static_cast<int>(b.size()));
          m.spots[1].sigma_m = 1e300;  // its square overflows: out of [0, 1] m
          std::vector<uint8_t> e(m.getEncodedSize());
          m.encode(e.data(), 0, static_cast<int>(e.size()));
          Append(&outlog, ev->channel, e);
          ++spoiled_sigma;
        } else if (n % 50 == 3) {
          civnav::laser_spots_t m;
          m.decode(b.data(), 0, static_cast<int>(b.size()));
          m.spots[0].u_m = std::numeric_limits<double>::quiet_NaN();
          std::vector<uint8_t> e(m.getEncodedSize());
          m.encode(e.data(), 0, static_cast<int>(e.size()));
          Append(&outlog, ev->channel, e);
          ++spoiled_nan;
        } else {
          ++good;
        }
      }
      Append(&outlog, ev->channel, b);  // the original always follows: nothing is lost
    }
  }
  ASSERT_EQ(
      RunCmd(EstimatorCmd((d / "est.ini"), d / "bad.lcmlog", d / "est.lcmlog", d / "res"), &out), 0)
      << out;
  const int spoiled = spoiled_corrupt + spoiled_truncated + spoiled_nan + spoiled_sigma;
  const int total = good + 2 * spoiled;  // every original, plus its spoiled copy
  std::ostringstream expect;
  expect << "in " << total << ", ";
  EXPECT_NE(out.find(expect.str()), std::string::npos) << out;
  EXPECT_NE(out.find("nan " + std::to_string(spoiled_nan)), std::string::npos) << out;
  EXPECT_NE(out.find("undecodable " + std::to_string(spoiled_corrupt + spoiled_truncated)),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("value " + std::to_string(spoiled_sigma)), std::string::npos) << out;
  // No result file holds a NaN or an Inf.
  for (const char* f :
       {"res/poses.csv", "res/tracks.csv", "res/chain.csv", "res/displacement.csv"}) {
    std::ifstream csv(d / f);
    std::stringstream text;
    text << csv.rdbuf();
    EXPECT_GT(text.str().size(), 100u) << f;
    EXPECT_EQ(text.str().find("nan"), std::string::npos) << f;
    EXPECT_EQ(text.str().find("inf"), std::string::npos) << f;
  }
  // Every original frame was still solved and nothing published carries a NaN.
  lcm::LogFile est(d / "est.lcmlog", "r");
  int solves = 0;
  while (const lcm::LogEvent* ev = est.readNextEvent()) {
    if (ev->channel != "CIVNAV_DISPLACEMENT") continue;
    civnav::displacement_t m;
    ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
    for (double v : m.pose) ASSERT_TRUE(std::isfinite(v));
    for (const auto& row : m.covariance)
      for (double v : row) ASSERT_TRUE(std::isfinite(v));
    ++solves;
  }
  EXPECT_EQ(solves, 201 * 3);
}

TEST(Programs, ConfigurationMistakesStopAtStartNamingFileSectionKey) {
  Dir d("config");
  std::string out;
  const std::string base = Source("config/displacement_paper.ini");
  std::ifstream in(base);
  std::stringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases = {
      {"max_iterations = 20", "max_iteration = 20", "[solver] max_iteration: unknown key"},
      {"rcond = 1e-9", "rcond = 1e-9x", "[solver] rcond:"},
      {"nominal_distance_m = 100", "nominal_distance_m = -5", "[geometry] nominal_distance_m:"},
      {"direction = 0 0 1            ;", "direction = 0 0 -1 ;", "[laser_a0] direction:"},
      {"origin_m = 0 0.9 0\ndirection = 0 0 1", "origin_m = 0 0.9\ndirection = 0 0 1",
       "[laser_a1] origin_m:"},
      {"window_s = 0.02", "window_s = 0.02\nwindow_s = 0.03", "[pairing] window_s: repeated key"},
      {"window_s = 0.02", "window_s = 1e13", "[pairing] window_s:"},
      {"source = screen_b_cam", "source = screen_a_cam", "[camera_b] source: is the same"},
      {"spot_sigma_m = 0.00057735", "spot_sigma_m = 1e300", "[geometry] spot_sigma_m:"},
  };
  for (const auto& c : cases) {
    std::string t = text;
    const auto pos = t.find(c.from);
    ASSERT_NE(pos, std::string::npos) << c.from;
    t.replace(pos, c.from.size(), c.to);
    WriteText(d / "c.ini", t);
    EXPECT_EQ(RunCmd(std::string(ESTIMATOR_EXE) + " --config " + (d / "c.ini") +
                         " --in 'file:///nonexistent?speed=0' --out 'file://" + (d / "o.lcmlog") +
                         "?mode=w' --results " + (d / "res"),
                     &out),
              2)
        << c.to;
    EXPECT_NE(out.find(d / "c.ini"), std::string::npos) << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << c.expect << " in: " << out;
    EXPECT_FALSE(fs::exists(d / "o.lcmlog")) << "LCM started before the config was validated";
    EXPECT_FALSE(fs::exists(d / "res")) << "results written before the config was validated";
  }
  EXPECT_EQ(RunCmd(std::string(ESTIMATOR_EXE) + " --config " + (d / "missing.ini"), &out), 2);
  EXPECT_NE(out.find("missing.ini"), std::string::npos) << out;
}

TEST(Programs, ImportSpotsReportsBadRowsAndRestamps) {
  Dir d("import");
  WriteText(d / "spots.csv",
            "utime,module,screen,laser,u_m,v_m\n"
            "1000,0,A,0,0.1,-0.02\n"
            "1000,0,A,1,0.1,-0.12\n"
            "1000,0,B,0,-0.1,-0.02\n"
            "1000,0,B,1,-0.1,-0.12\n"
            "900,0,A,0,0.1,-0.02\n"   // goes backwards: restamped
            "1100,0,C,0,0.1,-0.02\n"  // line 7: bad screen
            "1200,0,A,0,abc,-0.02\n"  // line 8: bad number
            "1300,1,B,0,-0.1,-0.02\n"
            "1300,1,B,0,-0.1,-0.02\n"   // line 10: the same laser twice
            "1400,0,A,0,0.1,-0.02\n");  // after the jump: shifted by the same offset
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "spots.csv") + " --out " + (d / "s.lcmlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("spots.csv:7: screen 'C'"), std::string::npos) << out;
  EXPECT_NE(out.find("spots.csv:8: u_m 'abc'"), std::string::npos) << out;
  EXPECT_NE(out.find("spots.csv:10: a second spot of laser 0 on screen B"), std::string::npos)
      << out;
  EXPECT_NE(out.find("rows 10, messages 4, skipped 3, restamped 3"), std::string::npos) << out;
  lcm::LogFile log(d / "s.lcmlog", "r");
  std::vector<int64_t> utimes;
  std::vector<int> counts;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    EXPECT_EQ(ev->channel, "CIVNAV_SPOTS");
    civnav::laser_spots_t m;
    ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
    utimes.push_back(m.utime);
    counts.push_back(m.n_spots);
  }
  // 900 went back 100 us behind 1000: it and every later message move by +101 us.
  EXPECT_EQ(utimes, (std::vector<int64_t>{1000, 1001, 1401, 1501}));
  EXPECT_EQ(counts, (std::vector<int>{4, 1, 1, 1}));
}

// Screen B's host lags by more than the latency: its parts for frames already released (solved
// partial from screen A) are counted as late_part; once it catches up its parts pair again.
TEST(Programs, ALatePartIsCountedNotDropped) {
  Dir d("late");
  const auto g = civnav::displacement::ModuleGeometry::Paper();
  const civnav::displacement::Vector6 p =
      (civnav::displacement::Vector6() << 0.1, 1.02, 100, 0.001, 0.002, 0.003).finished();
  const auto obs = civnav::displacement::PredictAll(g, p, 0.0005);
  {
    lcm::LogFile log(d / "spots.lcmlog", "w");
    std::vector<uint8_t> buf;
    auto write = [&](int64_t utime, const char* source, civnav::convert::Screens screens) {
      const auto m = civnav::convert::ToSpotsMessage(utime, source, 0, obs, screens);
      buf.resize(static_cast<size_t>(m.getEncodedSize()));
      m.encode(buf.data(), 0, static_cast<int>(buf.size()));
      lcm::LogEvent ev{};
      ev.timestamp = utime;
      ev.channel = "CIVNAV_SPOTS";
      ev.datalen = static_cast<int32_t>(buf.size());
      ev.data = buf.data();
      ASSERT_EQ(log.writeEvent(&ev), 0);
    };
    const int64_t t0 = 1700000000000000;
    using civnav::convert::Screens;
    write(t0, "cam_a", Screens::kOnlyA);
    write(t0 + 100000, "cam_a", Screens::kOnlyA);
    write(t0 + 2000000, "cam_a", Screens::kOnlyA);  // releases t0 and t0 + 0.1 s, partial
    write(t0 + 5000, "cam_b", Screens::kOnlyB);     // host B lags by 2 s: late
    write(t0 + 105000, "cam_b", Screens::kOnlyB);   // late
    write(t0 + 2003000, "cam_b", Screens::kOnlyB);  // in time: pairs with A(t0 + 2 s)
  }
  std::string out;
  ASSERT_EQ(RunCmd(EstimatorCmd(Source("config/displacement_paper.ini"), d / "spots.lcmlog",
                                d / "o.lcmlog", d / "res"),
                   &out),
            0)
      << out;
  // 3 solves, 3 chains, 1 EKF state (the partial frames are rank deficient: no EKF start).
  EXPECT_NE(out.find("in 6, out 7, rejected 2 (late_part 2)"), std::string::npos) << out;
  civnav::CsvReader poses(d / "res/poses.csv");
  std::vector<std::string> f;
  std::vector<std::string> utimes;
  while (poses.Next(&f)) utimes.push_back(f[0]);
  // t0 and t0 + 0.1 s from screen A alone, t0 + 2 s from both.
  EXPECT_EQ(utimes,
            (std::vector<std::string>{"1700000000000000", "1700000000100000", "1700000002000000"}));
}

// z moving along the beams (drift and a thermal cycle, [motion] z_*): module 1 carries a distance
// meter and follows z; module 0 holds z at its prior and says so with the prior's sigma.
TEST(Programs, ZMovesAlongTheBeamsOnlyTheMeterFollowsIt) {
  Dir d("zmotion");
  WriteScenario(d, false);
  {
    std::ifstream in(d / "scenario.ini");
    std::stringstream t;
    t << in.rdbuf() << "z_drift_m_per_s = 0.001\nz_amplitude_m = 0.01\nz_period_s = 20\n";
    WriteText(d / "scenario.ini", t.str());
  }
  std::string out;
  ASSERT_EQ(RunCmd(SimCmd(d), &out), 0) << out;
  ASSERT_EQ(RunCmd(EstimatorCmd(d), &out), 0) << out;
  ASSERT_EQ(RunCmd(EvalCmd(d), &out), 0) << out;
  // The truth moved: z = 100 + 0.001 t + 0.01 sin(2 pi t / 20) over 20 s.
  std::map<int, double> z_err_sq, z_var, last_z;
  std::map<int, int> n;
  {
    lcm::LogFile log(d / "sim.lcmlog", "r");
    std::map<std::pair<int, int64_t>, double> truth_z;
    while (const lcm::LogEvent* ev = log.readNextEvent()) {
      if (ev->channel != "GT_DISPLACEMENT") continue;
      civnav::displacement_t m;
      ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
      truth_z[{m.module, m.utime}] = m.pose[2];
    }
    EXPECT_NEAR(truth_z.rbegin()->second, 100.02, 1e-9);  // t = 20 s: drift 2 cm, sine 0
    civnav::CsvReader poses(d / "res/poses.csv");
    std::vector<std::string> f;
    while (poses.Next(&f)) {
      const int module = std::stoi(f[1]);
      const double z = std::stod(f[poses.Column("z_m")]);
      const double e = z - truth_z.at({module, std::stoll(f[0])});
      z_err_sq[module] += e * e;
      z_var[module] += std::stod(f[poses.Column("c22")]);
      last_z[module] = z;
      ++n[module];
    }
  }
  ASSERT_EQ(n[0], 201);
  ASSERT_EQ(n[1], 201);
  const double rmse0 = std::sqrt(z_err_sq[0] / n[0]), sigma0 = std::sqrt(z_var[0] / n[0]);
  const double rmse1 = std::sqrt(z_err_sq[1] / n[1]), sigma1 = std::sqrt(z_var[1] / n[1]);
  // Without a meter: z stays at the nominal distance, the error is the motion (about 1.2 cm RMS
  // here), inside the prior's 5 cm.
  EXPECT_NEAR(last_z[0], 100.0, 1e-3);
  EXPECT_GT(rmse0, 0.005);
  EXPECT_NEAR(sigma0, 0.05, 0.001);
  // With a meter: z follows to about the meter's 1 mm, and its sigma says so.
  EXPECT_NEAR(last_z[1], 100.02, 0.004);
  EXPECT_LT(rmse1, 0.0015);
  EXPECT_NEAR(rmse1 / sigma1, 1.0, 0.2);
  // The report shows both, per module.
  std::ifstream report(d / "eval/report.md");
  std::stringstream r;
  r << report.rdbuf();
  EXPECT_NE(r.str().find("## Per module: z along the beams"), std::string::npos) << r.str();
  EXPECT_NE(r.str().find("| module 1 | 201 |"), std::string::npos) << r.str();
}

// Spots made outside civnav's simulator: written here by hand with PredictSpot at known poses and
// seeded uniform +-1 mm noise (the paper's), imported by civnav-import and solved by the
// estimator with the paper config. Mean NEES over the frames (z is true at the nominal distance,
// so its error is zero and the 6-dof NEES counts the 5 determined directions) must lie in the
// 99.9% band of 5 dof, with the sigma from the config (no sigma_m column) or from the column.
class ImportedSpots : public ::testing::Test {
 protected:
  static constexpr int kFrames = 200;
  static constexpr double kA = 0.001;

  static civnav::displacement::Vector6 Truth(int k) {
    civnav::displacement::Vector6 p;
    // The paper's disturbance x = 0.01 sin(0.1 t) (t in seconds, frames at 10 Hz), y and psi
    // moving alike: a motion the paper config's EKF process noise is tuned for.
    p << 0.1 + 0.01 * std::sin(0.01 * k), 1.02 - 0.002 * std::cos(0.007 * k), 100, 0.001, 0.002,
        0.003 + 0.001 * std::sin(0.005 * k);
    return p;
  }
  static int64_t Utime(int k) { return 1700000000000000 + 100000LL * k; }

  // The CSV; sigma_column: "" for none, else the value written in each row. With `outliers`,
  // every frame k with k % 10 == 5 has one coordinate (a seeded choice of spot and of u or v) off
  // by a seeded 10-50 mm of either sign, as in the outside check of issue 5.
  static void WriteCsv(const std::string& path, const std::string& sigma_column,
                       bool outliers = false) {
    using civnav::displacement::Screen;
    const auto g = civnav::displacement::ModuleGeometry::Paper();
    std::mt19937 rng(2010);
    std::mt19937 bad_rng(77);
    std::uniform_real_distribution<double> u(-kA, kA);
    std::uniform_int_distribution<int> which(0, 7);
    std::uniform_real_distribution<double> size(0.010, 0.050);
    std::bernoulli_distribution negative(0.5);
    std::ofstream out(path);
    out << "utime,module,screen,laser,u_m,v_m" << (sigma_column.empty() ? "" : ",sigma_m") << "\n";
    out.precision(17);
    for (int k = 0; k < kFrames; ++k) {
      const bool bad_frame = outliers && IsOutlierFrame(k);
      const int bad = bad_frame ? which(bad_rng) : -1;  // spot * 2 + (0: u, 1: v)
      const double off = bad_frame ? (negative(bad_rng) ? -1 : 1) * size(bad_rng) : 0.0;
      int spot = 0;
      for (Screen screen : {Screen::kA, Screen::kB})
        for (int laser = 0; laser < 2; ++laser, ++spot) {
          Eigen::Vector2d uv;
          ASSERT_TRUE(civnav::displacement::PredictSpot(g, Truth(k), screen, laser, &uv, nullptr));
          uv.x() += u(rng) + (bad == 2 * spot ? off : 0.0);
          uv.y() += u(rng) + (bad == 2 * spot + 1 ? off : 0.0);
          out << Utime(k) << ",0," << (screen == Screen::kA ? "A" : "B") << "," << laser << ","
              << uv.x() << "," << uv.y();
          if (!sigma_column.empty()) out << "," << sigma_column;
          out << "\n";
        }
    }
  }
  static bool IsOutlierFrame(int k) { return k % 10 == 5; }

  // Imports csv, runs the estimator with config, returns the mean NEES of the usable solves.
  static double MeanNees(const Dir& d, const std::string& csv, const std::string& config,
                         int* usable) {
    std::string out;
    EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " spots " + (d / csv) + " --out " + (d / "s.lcmlog"),
                     &out),
              0)
        << out;
    EXPECT_NE(out.find("messages 200, skipped 0, restamped 0"), std::string::npos) << out;
    fs::remove_all(d / "res");
    EXPECT_EQ(RunCmd(EstimatorCmd(config, d / "s.lcmlog", d / "o.lcmlog", d / "res"), &out), 0)
        << out;
    civnav::CsvReader poses(d / "res/poses.csv");
    std::vector<std::string> f;
    double sum = 0;
    *usable = 0;
    int k = 0;
    while (poses.Next(&f)) {
      EXPECT_EQ(std::stoll(f[0]), Utime(k));
      const std::string status = f[poses.Column("status")];
      if (status == "CONVERGED" || status == "RANK_DEFICIENT") {
        civnav::displacement::Vector6 e;
        civnav::displacement::Matrix6 c;
        for (int i = 0; i < 6; ++i) e[i] = std::stod(f[2 + i]) - Truth(k)[i];
        int col = 10;
        for (int i = 0; i < 6; ++i)
          for (int j = i; j < 6; ++j) c(i, j) = c(j, i) = std::stod(f[col++]);
        sum += e.dot(c.ldlt().solve(e));
        ++*usable;
      }
      ++k;
    }
    EXPECT_EQ(k, kFrames);
    return *usable > 0 ? sum / *usable : 0.0;
  }

  static std::string ConfigWithSigma(const Dir& d, const std::string& sigma) {
    std::ifstream in(Source("config/displacement_paper.ini"));
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    const std::string key = "spot_sigma_m = 0.00057735";
    const auto pos = text.find(key);
    EXPECT_NE(pos, std::string::npos);
    text.replace(pos, key.size(), "spot_sigma_m = " + sigma);
    WriteText(d / ("paper_" + sigma + ".ini"), text);
    return d / ("paper_" + sigma + ".ini");
  }

  // The 99.9% band of the mean of n chi-square(5) values.
  static void ExpectConsistent(double nees, int n) {
    EXPECT_GT(nees, civnav::ChiSquareQuantile(0.0005, 5 * n) / n) << n;
    EXPECT_LT(nees, civnav::ChiSquareQuantile(0.9995, 5 * n) / n) << n;
  }
};

TEST_F(ImportedSpots, NeesWithoutASigmaColumnThroughThePaperConfig) {
  Dir d("nees_plain");
  WriteCsv(d / "spots.csv", "");
  int usable = 0;
  const double nees = MeanNees(d, "spots.csv", Source("config/displacement_paper.ini"), &usable);
  EXPECT_EQ(usable, kFrames);
  RecordProperty("mean_nees", std::to_string(nees));
  ExpectConsistent(nees, usable);
  // The old default (1 mm for +-1 mm uniform noise) makes the variance three times too large.
  const double old = MeanNees(d, "spots.csv", ConfigWithSigma(d, "0.001"), &usable);
  RecordProperty("mean_nees_old_default", std::to_string(old));
  EXPECT_NEAR(old, nees / 3.0, 0.05 * nees);
  EXPECT_LT(old, civnav::ChiSquareQuantile(0.0005, 5 * usable) / usable);
}

TEST_F(ImportedSpots, NeesWithASigmaColumnOverridesTheConfig) {
  Dir d("nees_sigma");
  WriteCsv(d / "spots.csv", "0.000577350269");
  int usable = 0;
  // The config's default is wrong on purpose: each spot's own sigma_m wins.
  const double nees = MeanNees(d, "spots.csv", ConfigWithSigma(d, "0.001"), &usable);
  EXPECT_EQ(usable, kFrames);
  RecordProperty("mean_nees", std::to_string(nees));
  ExpectConsistent(nees, usable);
  // A bad sigma is a reported row, not a silent default.
  WriteText(d / "bad.csv",
            "utime,module,screen,laser,u_m,v_m,sigma_m\n"
            "1000,0,A,0,0.1,-0.02,0.0005\n1000,0,A,1,0.1,-0.12,-1\n1000,0,B,0,-0.1,-0.02,\n"
            "1000,0,B,1,-0.1,-0.12,nan\n");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "bad.csv") + " --out " + (d / "b.lcmlog"),
             &out),
      0)
      << out;
  EXPECT_NE(out.find("bad.csv:3: sigma_m '-1'"), std::string::npos) << out;
  EXPECT_NE(out.find("bad.csv:5: sigma_m 'nan'"), std::string::npos) << out;
  EXPECT_NE(out.find("rows 4, messages 1, skipped 2"), std::string::npos) << out;
  lcm::LogFile log(d / "b.lcmlog", "r");
  const lcm::LogEvent* ev = log.readNextEvent();
  ASSERT_NE(ev, nullptr);
  civnav::laser_spots_t m;
  ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
  ASSERT_EQ(m.n_spots, 2);
  EXPECT_DOUBLE_EQ(m.spots[0].sigma_m, 0.0005);
  EXPECT_DOUBLE_EQ(m.spots[1].sigma_m, 0.0);  // empty: the estimator's default
}

// The outside check of issue 5, through the programs: one coordinate 10-50 mm off in every tenth
// frame of the paper's module (2+2 parallel lasers). Such an outlier cannot be located from one
// frame (a u error spreads over all four spots, a v error over both spots of its screen), so the
// solve must say UNRESOLVED_OUTLIER, never CONVERGED, and the chain must not use it; the EKF,
// whose prediction gives every spot redundancy, locates it and stays within its bound.
TEST_F(ImportedSpots, OneBadCoordinateIsNeverReportedAsAGoodDisplacement) {
  Dir d("outliers");
  WriteCsv(d / "spots.csv", "", /*outliers=*/true);
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "spots.csv") + " --out " + (d / "s.lcmlog"),
             &out),
      0)
      << out;
  ASSERT_EQ(RunCmd(EstimatorCmd(Source("config/displacement_paper.ini"), d / "s.lcmlog",
                                d / "o.lcmlog", d / "res"),
                   &out),
            0)
      << out;
  const int bad_frames = kFrames / 10;
  EXPECT_NE(out.find("counted (ekf_gated_spot " + std::to_string(bad_frames) +
                     ", unresolved_outlier " + std::to_string(bad_frames) + ")"),
            std::string::npos)
      << out;

  // Reads poses.csv or tracks.csv: status and the 5-dof NEES given z, by frame.
  auto read = [&](const std::string& file, std::vector<std::string>* status,
                  std::vector<double>* nees) {
    civnav::CsvReader rows(d / ("res/" + file));
    std::vector<std::string> f;
    while (rows.Next(&f)) {
      const int k = static_cast<int>((std::stoll(f[0]) - Utime(0)) / 100000);
      ASSERT_GE(k, 0);
      ASSERT_LT(k, kFrames);
      civnav::displacement::Vector6 e;
      civnav::displacement::Matrix6 c;
      for (int i = 0; i < 6; ++i) e[i] = std::stod(f[2 + i]) - Truth(k)[i];
      int col = 10;
      for (int i = 0; i < 6; ++i)
        for (int j = i; j < 6; ++j) c(i, j) = c(j, i) = std::stod(f[col++]);
      (*status)[k] = f[rows.Column("status")];
      (*nees)[k] = civnav::eval::NeesGivenZ(e, c);
    }
  };
  std::vector<std::string> status(kFrames), track_status(kFrames);
  std::vector<double> nees(kFrames, -1), track_nees(kFrames, -1);
  read("poses.csv", &status, &nees);
  read("tracks.csv", &track_status, &track_nees);
  const double bound = civnav::ChiSquareQuantile(0.999, 5);
  int clean_usable = 0;
  double clean_nees = 0;
  for (int k = 0; k < kFrames; ++k) {
    if (IsOutlierFrame(k)) {
      EXPECT_EQ(status[k], "UNRESOLVED_OUTLIER") << "frame " << k << " NEES " << nees[k];
      // Outlier frames after the EKF settled: it used the frame without the bad spot.
      if (k > 20) {
        EXPECT_LT(track_nees[k], bound) << "EKF at frame " << k;
      }
    } else if (status[k] == "CONVERGED" || status[k] == "RANK_DEFICIENT") {
      ++clean_usable;
      clean_nees += nees[k];
    }
  }
  EXPECT_GE(clean_usable, kFrames - bad_frames - 1);  // a false alarm is 1 in 1000
  ExpectConsistent(clean_nees / clean_usable, clean_usable);
  // The chain (one module: station 1) has no epoch at an unresolved frame.
  civnav::CsvReader chain(d / "res/chain.csv");
  std::vector<std::string> f;
  int epochs = 0;
  while (chain.Next(&f)) {
    const int k = static_cast<int>((std::stoll(f[0]) - Utime(0)) / 100000);
    EXPECT_FALSE(IsOutlierFrame(k)) << "chain epoch at outlier frame " << k;
    ++epochs;
  }
  EXPECT_GT(epochs, 0);
}

TEST(Programs, VersionAndHelp) {
  std::string out;
  EXPECT_EQ(RunCmd(std::string(ESTIMATOR_EXE) + " --version", &out), 0);
  EXPECT_NE(out.find("displacement-estimator 0.1.0"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(std::string(ESTIMATOR_EXE) + " --help", &out), 0);
  EXPECT_NE(out.find("CIVNAV_SPOTS"), std::string::npos) << out;
}

TEST(Programs, LiveUdpMulticastInsidePrivateNamespace) {
  std::string out;
  if (RunCmd("unshare -n true", &out) != 0 || RunCmd("command -v ip", &out) != 0) {
    GTEST_SKIP() << "network namespaces unavailable here (unshare -n or ip failed): " << out;
  }
  Dir d("udpm");
  WriteText(
      d / "spots.csv",
      "utime,module,screen,laser,u_m,v_m\n"
      "1000,0,A,0,0.1,-0.02\n1000,0,A,1,0.1,-0.12\n1000,0,B,0,-0.1,-0.02\n1000,0,B,1,-0.1,-0.12\n"
      "2000,0,A,0,0.1,-0.02\n2000,0,A,1,0.1,-0.12\n2000,0,B,0,-0.1,-0.02\n2000,0,B,1,-0.1,-0.12\n");
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const std::string script =
      "set -e; ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo; " +
      std::string(ESTIMATOR_EXE) + " --config " + Source("config/displacement_paper.ini") +
      " --in '" + url + "' --out '" + url + "' --results " + (d / "res") + " > " + (d / "est.out") +
      " 2>&1 & pid=$!; " + WaitForUdpPort(7667) + IMPORT_EXE + " spots " + (d / "spots.csv") +
      " --out '" + url + "'; sleep 2; " + StopWithSigint();
  WriteText(d / "live.sh", script);
  ASSERT_EQ(RunCmd("unshare -n bash " + (d / "live.sh"), &out), 0) << out;
  std::ifstream est(d / "est.out");
  std::stringstream s;
  s << est.rdbuf();
  EXPECT_NE(s.str().find("displacement-estimator: in 2, out 6"), std::string::npos) << s.str();
  civnav::CsvReader poses(d / "res/poses.csv");
  std::vector<std::string> f;
  int rows = 0;
  while (poses.Next(&f)) ++rows;
  EXPECT_EQ(rows, 2);
}

}  // namespace
