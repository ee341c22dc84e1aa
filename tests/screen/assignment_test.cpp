#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

std::vector<DetectedSpot> Spots(const std::vector<Eigen::Vector2d>& uv) {
  std::vector<DetectedSpot> out(uv.size());
  for (size_t i = 0; i < uv.size(); ++i) out[i].uv_m = uv[i];
  return out;
}

using Pairs = std::vector<std::pair<int, int>>;

TEST(AssignSpots, DetectionsInSwappedOrder) {
  const std::vector<Eigen::Vector2d> predicted = {{-0.10, -0.02}, {-0.10, -0.12}};
  const auto detected = Spots({{-0.101, -0.118}, {-0.099, -0.021}});
  const Assignment a = AssignSpots(predicted, detected, 0.02);
  EXPECT_EQ(a.pairs, (Pairs{{0, 1}, {1, 0}}));
  EXPECT_TRUE(a.unmatched_detections.empty());
  EXPECT_TRUE(a.unmatched_lasers.empty());
}

TEST(AssignSpots, FarExtraDetectionIsLeftUnmatched) {
  const std::vector<Eigen::Vector2d> predicted = {{0.0, 0.0}, {0.1, 0.0}};
  const auto detected = Spots({{0.25, 0.15}, {0.101, 0.001}, {0.002, -0.001}});
  const Assignment a = AssignSpots(predicted, detected, 0.02);
  EXPECT_EQ(a.pairs, (Pairs{{0, 2}, {1, 1}}));
  EXPECT_EQ(a.unmatched_detections, std::vector<int>{0});
  EXPECT_TRUE(a.unmatched_lasers.empty());
}

TEST(AssignSpots, MissingLaser) {
  const std::vector<Eigen::Vector2d> predicted = {{0.0, 0.0}, {0.1, 0.0}, {0.0, 0.1}};
  const auto detected = Spots({{0.003, 0.099}, {0.001, 0.0}});
  const Assignment a = AssignSpots(predicted, detected, 0.02);
  EXPECT_EQ(a.pairs, (Pairs{{0, 1}, {2, 0}}));
  EXPECT_TRUE(a.unmatched_detections.empty());
  EXPECT_EQ(a.unmatched_lasers, std::vector<int>{1});
}

TEST(AssignSpots, GateIsInclusiveAndBlocksFarPairs) {
  const std::vector<Eigen::Vector2d> predicted = {{0.0, 0.0}};
  const auto detected = Spots({{0.03, 0.04}});  // 0.05 m away
  EXPECT_TRUE(AssignSpots(predicted, detected, 0.049).pairs.empty());
  const Assignment blocked = AssignSpots(predicted, detected, 0.049);
  EXPECT_EQ(blocked.unmatched_lasers, std::vector<int>{0});
  EXPECT_EQ(blocked.unmatched_detections, std::vector<int>{0});
  EXPECT_EQ(AssignSpots(predicted, detected, 0.05).pairs, (Pairs{{0, 0}}));
  EXPECT_EQ(AssignSpots(predicted, detected, std::numeric_limits<double>::infinity()).pairs,
            (Pairs{{0, 0}}));
}

TEST(AssignSpots, GreedyTakesTheGloballyClosestPairFirst) {
  // Laser 0's nearest detection is 0, but laser 1 is closer to it: 1 gets 0, 0 gets 1.
  const std::vector<Eigen::Vector2d> predicted = {{0.0, 0.0}, {0.012, 0.0}};
  const auto detected = Spots({{0.010, 0.0}, {-0.015, 0.0}});
  const Assignment a = AssignSpots(predicted, detected, 0.02);
  EXPECT_EQ(a.pairs, (Pairs{{0, 1}, {1, 0}}));
}

TEST(AssignSpots, EmptyInputsAndBadArguments) {
  const Assignment none = AssignSpots({}, {}, 0.01);
  EXPECT_TRUE(none.pairs.empty());
  const Assignment no_spots = AssignSpots({{0.0, 0.0}, {1.0, 0.0}}, {}, 0.01);
  EXPECT_EQ(no_spots.unmatched_lasers, (std::vector<int>{0, 1}));
  EXPECT_THROW(AssignSpots({{0.0, 0.0}}, {}, -0.01), std::invalid_argument);
  EXPECT_THROW(AssignSpots({{0.0, 0.0}}, {}, std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
  EXPECT_THROW(AssignSpots({{std::numeric_limits<double>::quiet_NaN(), 0.0}}, {}, 0.01),
               std::invalid_argument);
}

}  // namespace
}  // namespace civnav::screen
