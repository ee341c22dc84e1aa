// civnav-sim's rooms stream -> corner-extractor -> civnav-eval through file:// logs, with the
// shipped scenarios (fewer rooms, as the test writes them) and corner configs; the table's
// precision and recall against stated floors, and a scenario mistake stopping the simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "apps_test_util.h"
#include "civnav/core/csv.h"

namespace {

using civnav::apps_test::Dir;
using civnav::apps_test::ReadText;
using civnav::apps_test::RunCmd;
using civnav::apps_test::WriteText;

std::string Source(const std::string& rel) { return std::string(CIVNAV_SOURCE_DIR) + "/" + rel; }

// The shipped scenario with `rooms` rooms.
std::string Scenario(const Dir& d, const std::string& shipped, int rooms) {
  const std::string text =
      std::regex_replace(ReadText(Source(shipped)), std::regex("\nrooms = [0-9]+"),
                         "\nrooms = " + std::to_string(rooms));
  const std::string path = d / "scenario.ini";
  WriteText(path, text);
  return path;
}

struct Row {
  double precision, recall, f1, median;
  long truths, detections;
};

std::map<std::string, Row> Table(const std::string& csv) {
  civnav::CsvReader r(csv);
  std::map<std::string, Row> out;
  std::vector<std::string> f;
  while (r.Next(&f))
    out[f[0]] = {std::stod(f[7]),  std::stod(f[8]), std::stod(f[9]),
                 std::stod(f[10]), std::stol(f[3]), std::stol(f[4])};
  return out;
}

Row RunChain(const Dir& d, const std::string& scenario, const std::string& corners, int rooms,
             std::string* report) {
  const std::string sim = d / "sim.lcmlog", run = d / "corners.lcmlog";
  std::string out;
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + Scenario(d, scenario, rooms) +
                       " --out 'file://" + sim + "?mode=w'",
                   &out),
            0)
      << out;
  EXPECT_EQ(RunCmd(std::string(CORNERS_EXE) + " --config " + Source(corners) + " --in 'file://" +
                       sim + "?speed=0' --out 'file://" + run + "?mode=w' --results " + (d / "ce"),
                   &out),
            0)
      << out;
  EXPECT_EQ(RunCmd(std::string(EVAL_EXE) + " --truth " + sim + " --run " + run + " --results " +
                       (d / "ev"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("civnav-eval: corners: " + std::to_string(rooms * 20) + " profiles"),
            std::string::npos)
      << out;
  *report = ReadText(d / "ev/report.md");
  for (const char* f : {"corners_f1_range.png", "corners_f1_range.csv", "corner_matches.csv",
                        "corner_misses.csv", "provenance.ini"})
    EXPECT_TRUE(std::filesystem::exists(d / ("ev/" + std::string(f)))) << f;
  const auto t = Table(d / "ev/corners_bands.csv");
  EXPECT_EQ(t.count("< 1 m") + t.count("1-3 m") + t.count("> 3 m"), 3u);
  return t.at("all");
}

// Floors below the figures of docs/corners.md (measured on 20 rooms), for 6 rooms (measured with
// the shipped configs on these 6: structured light P 1.000 R 0.986, lidar P 0.986 R 0.964).
TEST(RoomsPrograms, StructuredLightRoomsScoreAboveFloors) {
  Dir d("rooms_sl");
  std::string report;
  const Row all = RunChain(d, "config/rooms_sl_scenario.ini", "config/corners_sl.ini", 6, &report);
  EXPECT_GT(all.truths, 100);
  EXPECT_GE(all.precision, 0.95) << report;
  EXPECT_GE(all.recall, 0.95) << report;
  EXPECT_LE(all.median, 0.01) << report;
  EXPECT_NE(report.find("wildcards right"), std::string::npos);
}

TEST(RoomsPrograms, LidarRoomsScoreAboveFloors) {
  Dir d("rooms_lidar");
  std::string report;
  const Row all =
      RunChain(d, "config/rooms_lidar_scenario.ini", "config/corners_lidar.ini", 6, &report);
  EXPECT_GT(all.truths, 200);
  EXPECT_GE(all.precision, 0.93) << report;
  EXPECT_GE(all.recall, 0.93) << report;
}

TEST(RoomsPrograms, ALidarKeyInAStructuredLightScenarioStopsTheSimulator) {
  Dir d("rooms_bad");
  const std::string bad = d / "bad.ini";
  WriteText(bad, ReadText(Source("config/rooms_sl_scenario.ini")) + "\n[sensor]\nbeams = 361\n");
  std::string out;
  EXPECT_EQ(RunCmd(std::string(SIM_EXE) + " --config " + bad + " --out 'file://" +
                       (d / "x.lcmlog") + "?mode=w'",
                   &out),
            2);
  EXPECT_NE(out.find("beams"), std::string::npos) << out;
}

}  // namespace
