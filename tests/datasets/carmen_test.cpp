// The CARMEN reader on small logs the test writes: ROBOTLASER1 with 361 beams, FLASER with 180
// and 181 beams, a record without returns, VERTEX2 composed with the laser offset, errors named
// by file and line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "civnav/datasets/carmen.h"

namespace civnav::datasets {
namespace {

std::string TempLog(const std::string& name, const std::string& text) {
  const std::string p = (std::filesystem::temp_directory_path() /
                         ("civnav_carmen_" + name + "_" + std::to_string(::getpid()) + ".log"))
                            .string();
  std::ofstream(p) << text;
  return p;
}

// A ROBOTLASER1 record: `n` beams over [start, start + (n-1) step], ranges from `range(i)`.
template <class F>
std::string RobotLaser(int n, double start, double step, double max_range, F range,
                       const Pose2& laser, const Pose2& robot, double t) {
  std::ostringstream s;
  s.precision(10);
  s << "ROBOTLASER1 0 " << start << " " << (n - 1) * step << " " << step << " " << max_range
    << " 0.01 0 " << n;
  for (int i = 0; i < n; ++i) s << " " << range(i);
  s << " 0 " << laser.x_m << " " << laser.y_m << " " << laser.theta_rad << " " << robot.x_m << " " << robot.y_m
    << " " << robot.theta_rad << " 0 0 0 0 0 " << t << " host " << t + 0.5 << "\n";
  return s.str();
}

TEST(Carmen, RobotLaser1With361BeamsAndVertexComposedWithTheLaserOffset) {
  const Pose2 robot{1.0, 2.0, 0.5};
  const Pose2 offset{0.2, -0.1, 0.3};  // laser in the robot frame
  const Pose2 laser = Compose(robot, offset);
  const double step = M_PI / 360;
  std::string text = "# a comment\nPARAM robot_width 0.5 host 0\n";
  text += "VERTEX2 0 10 20 1.0\n";
  text += RobotLaser(
      361, -M_PI / 2, step, 8.0,
      [](int i) { return i == 7 ? std::string("81.83") : (i == 9 ? "0" : "2.25"); }, laser, robot,
      100.25);
  const std::string path = TempLog("rl361", text);
  const CarmenLog log = ReadCarmenLog(path);
  std::remove(path.c_str());
  ASSERT_EQ(log.lasers.size(), 1u);
  EXPECT_EQ(log.robotlaser1, 1);
  EXPECT_EQ(log.vertex2, 1);
  EXPECT_EQ(log.other_records, 2);
  const CarmenLaser& l = log.lasers[0];
  EXPECT_EQ(l.line, 4);
  ASSERT_EQ(l.ranges_m.size(), 361u);
  EXPECT_NEAR(l.Angle(360), M_PI / 2, 1e-9);
  EXPECT_DOUBLE_EQ(l.max_range_m, 8.0);
  EXPECT_DOUBLE_EQ(l.range_quantum_m, 0.01);
  EXPECT_FALSE(l.HasReturn(7));  // above the maximum range
  EXPECT_FALSE(l.HasReturn(9));  // zero
  EXPECT_TRUE(l.HasReturn(8));
  EXPECT_EQ(l.Returns(), 359);
  EXPECT_DOUBLE_EQ(l.timestamp_s, 100.25);
  EXPECT_DOUBLE_EQ(l.logger_timestamp_s, 100.75);
  const Pose2 o = l.LaserOffset();
  EXPECT_NEAR(o.x_m, offset.x_m, 1e-9);
  EXPECT_NEAR(o.y_m, offset.y_m, 1e-9);
  EXPECT_NEAR(o.theta_rad, offset.theta_rad, 1e-9);
  const Pose2 w = log.CorrectedLaserPose(0);
  const Pose2 expected = Compose({10, 20, 1.0}, offset);
  EXPECT_NEAR(w.x_m, expected.x_m, 1e-9);
  EXPECT_NEAR(w.y_m, expected.y_m, 1e-9);
  EXPECT_NEAR(w.theta_rad, 1.3, 1e-9);
}

TEST(Carmen, FlaserBeamConventionAndARecordWithoutReturns) {
  std::ostringstream s;
  s << "FLASER 180";
  for (int i = 0; i < 180; ++i) s << " 1.5";
  s << " 0 0 0 0 0 0 5.0 host 5.1\n";
  s << "FLASER 181";
  for (int i = 0; i < 181; ++i) s << " 90.0";  // every beam above the 80 m default: no return
  s << " 0 0 0 0 0 0 6.0 host 6.1\n";
  const std::string path = TempLog("flaser", s.str());
  const CarmenLog log = ReadCarmenLog(path);
  EXPECT_EQ(log.flaser, 2);
  ASSERT_EQ(log.lasers.size(), 2u);
  EXPECT_TRUE(log.vertices.empty());
  EXPECT_NEAR(log.lasers[0].Angle(0), -M_PI / 2, 1e-12);
  EXPECT_NEAR(log.lasers[0].angular_resolution_rad, M_PI / 180, 1e-12);  // even: pi / n
  EXPECT_NEAR(log.lasers[1].Angle(180), M_PI / 2, 1e-12);                // odd: both ends
  EXPECT_EQ(log.lasers[0].Returns(), 180);
  EXPECT_DOUBLE_EQ(log.lasers[0].range_quantum_m, 0.1);
  EXPECT_EQ(log.lasers[1].Returns(), 0);
  // With a larger maximum range the same beams are returns.
  CarmenOptions far;
  far.flaser_max_range_m = 100;
  EXPECT_EQ(ReadCarmenLog(path, far).lasers[1].Returns(), 181);
  std::remove(path.c_str());
}

TEST(Carmen, ErrorsNameTheFileAndLine) {
  auto message = [](const std::string& name, const std::string& text) {
    const std::string path = TempLog(name, text);
    std::string what;
    try {
      ReadCarmenLog(path);
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    std::remove(path.c_str());
    return what;
  };
  EXPECT_NE(message("short", "VERTEX2 0 1 2 3\nFLASER 3 1 2\n").find(":2: FLASER: ends before"),
            std::string::npos);
  EXPECT_NE(message("long", "FLASER 1 1 0 0 0 0 0 0 5 h 5 extra\n").find(":1: FLASER: 1 fields"),
            std::string::npos);
  EXPECT_NE(message("repeat", "VERTEX2 0 1 2 3\nVERTEX2 0 1 2 3\n").find("repeats"),
            std::string::npos);
  EXPECT_NE(message("orphan", "VERTEX2 3 1 2 3\n").find("has no laser record"), std::string::npos);
  EXPECT_NE(message("bad", "FLASER x\n").find("num_readings 'x'"), std::string::npos);
  EXPECT_THROW(ReadCarmenLog("/nonexistent/civnav.log"), std::runtime_error);
}

}  // namespace
}  // namespace civnav::datasets
