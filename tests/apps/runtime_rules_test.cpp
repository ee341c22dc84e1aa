// The runtime rules seen from the programs themselves: civnav-sim's --seed, logs written on the
// scenario clock and replayed by lcm-logplayer at their own pace (the one timing test: it checks
// pacing, ~10 s), a live program on UDP multicast in a private network namespace receiving every
// message played, exit statuses and the provenance file.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <map>
#include <set>

#include <civnav/chain_t.hpp>
#include <civnav/displacement_t.hpp>
#include <civnav/laser_spots_t.hpp>

#include "apps_test_util.h"

namespace civnav {
namespace {

using apps_test::Dir;
using apps_test::ReadText;
using apps_test::RunCmd;
using apps_test::StopWithSigint;
using apps_test::WaitForUdpPort;
using apps_test::WriteText;

const std::string kSim = SIM_EXE;
const std::string kEstimator = ESTIMATOR_EXE;

// One module of the paper's layout, `duration_s` at `rate_hz`, moving in x.
void WriteScenario(const Dir& d, double duration_s, double rate_hz, int seed) {
  WriteText(d / "est.ini",
            ReadText(std::string(CIVNAV_SOURCE_DIR) + "/config/displacement_paper.ini"));
  WriteText(d / "scenario.ini",
            "[scenario]\nestimator_config = est.ini\nduration_s = " + std::to_string(duration_s) +
                "\nrate_hz = " + std::to_string(rate_hz) + "\nseed = " + std::to_string(seed) +
                "\n[motion]\namplitude = 0.01 0 0 0 0 0\n"
                "omega_rad_s = 0.5 0 0 0 0 0\n");
}

std::string Sim(const Dir& d, const std::string& log, const std::string& extra = "") {
  return kSim + " --config " + (d / "scenario.ini") + " --out 'file://" + (d / log) + "?mode=w' " +
         extra;
}

// The utime of a civnav message (every type starts with it, after the 8-byte type hash).
int64_t Utime(const lcm::LogEvent& ev) {
  if (ev.channel == "CIVNAV_SPOTS") {
    laser_spots_t m;
    EXPECT_GT(m.decode(ev.data, 0, ev.datalen), 0);
    return m.utime;
  }
  if (ev.channel == "GT_CHAIN" || ev.channel == "CIVNAV_CHAIN") {
    chain_t m;
    EXPECT_GT(m.decode(ev.data, 0, ev.datalen), 0);
    return m.utime;
  }
  displacement_t m;
  EXPECT_GT(m.decode(ev.data, 0, ev.datalen), 0) << ev.channel;
  return m.utime;
}

// Events of a log by channel: (event time, message utime).
std::map<std::string, std::vector<std::pair<int64_t, int64_t>>> ReadLog(const std::string& path) {
  std::map<std::string, std::vector<std::pair<int64_t, int64_t>>> out;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  while (const lcm::LogEvent* ev = log.readNextEvent())
    out[ev->channel].emplace_back(ev->timestamp, Utime(*ev));
  return out;
}

TEST(RuntimeRulesPrograms, SimSeedOptionOverridesTheScenarioSeed) {
  Dir d("seed");
  std::string out;
  WriteScenario(d, 1, 10, 3);
  ASSERT_EQ(RunCmd(Sim(d, "a.lcmlog", "--seed 5 --results " + (d / "res")), &out), 0) << out;
  ASSERT_EQ(RunCmd(Sim(d, "c.lcmlog"), &out), 0) << out;  // seed 3
  WriteScenario(d, 1, 10, 5);
  ASSERT_EQ(RunCmd(Sim(d, "b.lcmlog"), &out), 0) << out;
  // Event times are the scenario clock: the same seed gives the same log, byte for byte.
  EXPECT_EQ(ReadText(d / "a.lcmlog"), ReadText(d / "b.lcmlog"));
  EXPECT_NE(ReadText(d / "a.lcmlog"), ReadText(d / "c.lcmlog"));
  EXPECT_NE(ReadText(d / "res/provenance.ini").find("seed = 5  ; --seed (overrides line 5)"),
            std::string::npos);
  EXPECT_EQ(RunCmd(Sim(d, "x.lcmlog", "--seed -1"), &out), 2);
  EXPECT_NE(out.find("--seed: [scenario] seed: -1 is out of range"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(kSim + " --help", &out), 0);
  EXPECT_NE(out.find("--seed N"), std::string::npos) << out;
}

TEST(RuntimeRulesPrograms, LogsCarryTheEventTimesOfTheScenarioAndOfTheirInput) {
  Dir d("clock");
  std::string out;
  WriteScenario(d, 2, 10, 1);
  ASSERT_EQ(RunCmd(Sim(d, "sim.lcmlog"), &out), 0) << out;
  const auto sim = ReadLog(d / "sim.lcmlog");
  ASSERT_EQ(sim.at("CIVNAV_SPOTS").size(), 21u);
  for (const auto& [channel, events] : sim)
    for (const auto& [t, utime] : events) EXPECT_EQ(t, utime) << channel;
  EXPECT_EQ(sim.at("CIVNAV_SPOTS").back().first - sim.at("CIVNAV_SPOTS").front().first, 2000000);

  ASSERT_EQ(
      RunCmd(kEstimator + " --config " + (d / "est.ini") + " --in 'file://" + (d / "sim.lcmlog") +
                 "?speed=0' --out 'file://" + (d / "est.lcmlog") + "?mode=w'",
             &out),
      0)
      << out;
  EXPECT_NE(out.find("displacement-estimator: in 21, out 63, rejected 0, accepted 21, unsent 0"),
            std::string::npos)
      << out;
  // A frame is solved when a later spots message (more than the pairing latency + window after it)
  // releases it, or at the end of the log: its outputs carry that input event's time, never a
  // wall-clock time, and never a time before the frame's own utime.
  std::set<int64_t> input_times;
  for (const auto& [t, utime] : sim.at("CIVNAV_SPOTS")) input_times.insert(t);
  const auto est = ReadLog(d / "est.lcmlog");
  for (const char* channel : {"CIVNAV_DISPLACEMENT", "CIVNAV_DISPLACEMENT_TRACK", "CIVNAV_CHAIN"}) {
    ASSERT_EQ(est.count(channel), 1u) << channel;
    EXPECT_EQ(est.at(channel).size(), 21u) << channel;
    for (const auto& [t, utime] : est.at(channel)) {
      EXPECT_EQ(input_times.count(t), 1u) << channel << " event time " << t;
      EXPECT_GE(t, utime) << channel;
      EXPECT_LE(t - utime, 1000000) << channel;  // latency + window (0.52 s) + a period (0.1 s)
    }
  }
}

TEST(RuntimeRulesPrograms, RepeatsAndABadStampLeaveTheResultsAsTheyWere) {
  Dir d("repeat");
  std::string out;
  WriteScenario(d, 2, 10, 4);
  ASSERT_EQ(RunCmd(Sim(d, "sim.lcmlog"), &out), 0) << out;
  // Every spots message twice; after the fifth, one stamped ten days ahead.
  int spots = 0;
  {
    lcm::LogFile in(d / "sim.lcmlog", "r");
    lcm::LogFile bad(d / "bad.lcmlog", "w");
    while (const lcm::LogEvent* ev = in.readNextEvent()) {
      lcm::LogEvent copy = *ev;
      ASSERT_EQ(bad.writeEvent(&copy), 0);
      if (ev->channel != "CIVNAV_SPOTS") continue;
      ASSERT_EQ(bad.writeEvent(&copy), 0);
      if (++spots == 5) {
        laser_spots_t m;
        ASSERT_GT(m.decode(ev->data, 0, ev->datalen), 0);
        m.utime += 10LL * 86400 * 1000000;
        std::vector<uint8_t> b(m.getEncodedSize());
        m.encode(b.data(), 0, static_cast<int>(b.size()));
        copy.data = b.data();
        copy.datalen = static_cast<int32_t>(b.size());
        ASSERT_EQ(bad.writeEvent(&copy), 0);
      }
    }
  }
  auto estimate = [&](const std::string& in, const std::string& log) {
    EXPECT_EQ(RunCmd(kEstimator + " --config " + (d / "est.ini") + " --in 'file://" + (d / in) +
                         "?speed=0' --out 'file://" + (d / log) + "?mode=w'",
                     &out),
              0)
        << out;
    return out;
  };
  estimate("sim.lcmlog", "a.lcmlog");
  const std::string summary = estimate("bad.lcmlog", "b.lcmlog");
  const std::string n = std::to_string(spots);
  EXPECT_NE(summary.find("displacement-estimator: in " + std::to_string(2 * spots + 1) + ", out " +
                         std::to_string(3 * spots) + ", rejected " + std::to_string(spots + 1) +
                         " (duplicate " + n + ", jump 1), accepted " + n + ", unsent 0"),
            std::string::npos)
      << summary;
  // The same estimates at the same event times: byte for byte the same log.
  EXPECT_EQ(ReadText(d / "a.lcmlog"), ReadText(d / "b.lcmlog"));
}

TEST(RuntimeRulesPrograms, LogplayerReplaysASimulatedLogAtItsOwnPace) {
  std::string out;
  if (RunCmd("command -v lcm-logplayer", &out) != 0) GTEST_SKIP() << "lcm-logplayer not installed";
  Dir d("pace");
  WriteScenario(d, 10, 10, 1);
  ASSERT_EQ(RunCmd(Sim(d, "sim.lcmlog"), &out), 0) << out;
  // memq:// is LCM's in-process queue: nothing leaves the process.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(RunCmd("lcm-logplayer --speed 1 --lcm-url memq:// " + (d / "sim.lcmlog"), &out), 0)
      << out;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(s, 9.0);
  EXPECT_LT(s, 11.0);
}

TEST(RuntimeRulesPrograms, SimPublishingLiveKeepsTheScenarioPaceAndStopsOnSigint) {
  Dir d("livesim");
  std::string out;
  WriteScenario(d, 1, 10, 1);
  // memq:// is LCM's in-process queue: nothing leaves the process. A lower bound only: the
  // pacing waits for each message's utime.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(RunCmd(kSim + " --config " + (d / "scenario.ini") + " --out memq://", &out), 0) << out;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 1.0);
  EXPECT_NE(out.find("civnav-sim: in 0, out 33,"), std::string::npos) << out;
  // A 60-second scenario stopped after a moment ends cleanly, with what it sent so far.
  WriteScenario(d, 60, 10, 1);
  ASSERT_EQ(RunCmd("{ " + kSim + " --config " + (d / "scenario.ini") + " --out memq:// & pid=$!; " +
                       StopWithSigint() + "; }",
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("civnav-sim: in 0, out "), std::string::npos) << out;
  EXPECT_EQ(out.find("out 1803,"), std::string::npos) << out;
}

TEST(RuntimeRulesPrograms, LiveProgramReceivesEveryMessageLogplayerPlays) {
  std::string out;
  if (RunCmd("unshare -n true", &out) != 0 || RunCmd("command -v ip", &out) != 0)
    GTEST_SKIP() << "network namespaces unavailable here (unshare -n or ip failed): " << out;
  if (RunCmd("command -v lcm-logplayer", &out) != 0) GTEST_SKIP() << "lcm-logplayer not installed";
  Dir d("live");
  WriteScenario(d, 3, 20, 2);
  ASSERT_EQ(RunCmd(Sim(d, "sim.lcmlog"), &out), 0) << out;
  const size_t spots = ReadLog(d / "sim.lcmlog").at("CIVNAV_SPOTS").size();
  ASSERT_EQ(spots, 61u);
  // Loopback only, inside a namespace of its own: nothing reaches any other network.
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  WriteText(d / "live.sh",
            "set -e; ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo; " +
                kEstimator + " --config " + (d / "est.ini") + " --in '" + url + "' --out '" + url +
                "' --results " + (d / "res") + " > " + (d / "est.out") + " 2>&1 & pid=$!; " +
                WaitForUdpPort(7667) + "lcm-logplayer --speed 1 --lcm-url '" + url + "' " +
                (d / "sim.lcmlog") + "; " + StopWithSigint());
  ASSERT_EQ(RunCmd("unshare -n bash " + (d / "live.sh"), &out), 0)
      << out << ReadText(d / "est.out");
  const std::string n = std::to_string(spots);
  const std::string summary = ReadText(d / "est.out");
  EXPECT_NE(summary.find("displacement-estimator: in " + n + ", out " + std::to_string(3 * spots) +
                         ", rejected 0, accepted " + n + ", unsent 0"),
            std::string::npos)
      << summary;
  // The provenance file ends with the same summary line.
  EXPECT_NE(ReadText(d / "res/provenance.ini").find("summary = displacement-estimator: in " + n),
            std::string::npos);
}

TEST(RuntimeRulesPrograms, StartupErrorsExitWithTwo) {
  Dir d("exit");
  std::string out;
  WriteScenario(d, 1, 10, 1);
  WriteText(d / "file", "x");
  const std::string est = kEstimator + " --config " + (d / "est.ini");
  EXPECT_EQ(RunCmd(est + " --in 'file://" + (d / "missing.lcmlog") + "?speed=0' --out 'file://" +
                       (d / "o.lcmlog") + "?mode=w'",
                   &out),
            2);
  EXPECT_NE(
      out.find("cannot open input log '" + (d / "missing.lcmlog") + "': No such file or directory"),
      std::string::npos)
      << out;
  ASSERT_EQ(RunCmd(Sim(d, "sim.lcmlog"), &out), 0) << out;
  EXPECT_EQ(RunCmd(est + " --in 'file://" + (d / "sim.lcmlog") + "?speed=0' --out 'file://" +
                       (d / "o.lcmlog") + "?mode=w' --results " + (d / "file/res"),
                   &out),
            2);
  EXPECT_NE(out.find("cannot create results folder"), std::string::npos) << out;
  EXPECT_EQ(
      RunCmd(est + " --in 'file://" + (d / "sim.lcmlog") + "?speed=0' --out 'nonsense://x'", &out),
      2);
  EXPECT_EQ(RunCmd(est + " --bogus", &out), 2);
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + (d / "missing.lcmlog") + " --run " +
                       (d / "sim.lcmlog") + " --results " + (d / "ev"),
                   &out),
            2);
  EXPECT_NE(out.find("cannot open '" + (d / "missing.lcmlog") + "'"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "missing.csv") + " --out " +
                       (d / "i.lcmlog"),
                   &out),
            2);
  EXPECT_NE(out.find("cannot open '" + (d / "missing.csv") + "'"), std::string::npos) << out;
}

// civnav-import writes a file:// URL like a plain path: events at the messages' utimes (two
// seconds apart here), not at the wall-clock time of writing, so the log replays at its pace.
TEST(RuntimeRulesPrograms, ImportedLogsCarryTheirUtimesAsEventTimes) {
  Dir d("import_clock");
  std::string out;
  WriteText(d / "spots.csv",
            "utime,module,screen,laser,u_m,v_m\n"
            "1000000,0,A,0,0.1,1.0\n"
            "3000000,0,A,0,0.1,1.0\n"
            "5000000,0,B,1,0.2,1.1\n");
  for (const std::string& target :
       {std::string("'file://") + (d / "u.lcmlog") + "?mode=w'", d / "p.lcmlog"}) {
    ASSERT_EQ(
        RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "spots.csv") + " --out " + target, &out),
        0)
        << out;
  }
  for (const char* name : {"u.lcmlog", "p.lcmlog"}) {
    const auto log = ReadLog(d / name);
    ASSERT_EQ(log.at("CIVNAV_SPOTS").size(), 3u) << name;
    for (const auto& [t, utime] : log.at("CIVNAV_SPOTS")) EXPECT_EQ(t, utime) << name;
    EXPECT_EQ(log.at("CIVNAV_SPOTS").front().first, 1000000) << name;
  }
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " spots " + (d / "spots.csv") + " --out 'file://" +
                       (d / "x.lcmlog") + "?speed=2'",
                   &out),
            2);
  EXPECT_NE(out.find("cannot open output"), std::string::npos) << out;
}

}  // namespace
}  // namespace civnav
