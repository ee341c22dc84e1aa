#include "civnav/beacons/trilateration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace civnav::beacons {
namespace {

std::vector<RangeSample> Ranges(const std::vector<std::pair<double, double>>& path, double bx,
                                double by, double dz, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  std::vector<RangeSample> s;
  for (const auto& [x, y] : path) {
    s.push_back({x, y, std::sqrt((bx - x) * (bx - x) + (by - y) * (by - y) + dz * dz) + n(rng)});
  }
  return s;
}

TrilaterationOptions Options() {
  TrilaterationOptions o;
  o.dz_m = 1.0;
  o.sigma_m = 0.05;
  o.min_samples = 6;
  o.min_baseline_m = 3.0;
  return o;
}

TEST(Trilateration, StraightLineKeepsBothMirrorImages) {
  std::vector<std::pair<double, double>> line;
  for (int i = 0; i < 20; ++i) line.emplace_back(0.5 * i, 0.0);
  const auto r = Trilaterate(Ranges(line, 6.0, 4.0, 1.0, 0.05, 1), Options());
  ASSERT_EQ(r.status, TrilaterationStatus::kAmbiguous);
  ASSERT_EQ(r.count, 2);
  // One hypothesis at (6, 4), the other its mirror (6, -4).
  const auto& a = r.hypotheses[0];
  const auto& b = r.hypotheses[1];
  const auto& up = a.y > 0 ? a : b;
  const auto& down = a.y > 0 ? b : a;
  EXPECT_NEAR(up.x, 6.0, 0.2);
  EXPECT_NEAR(up.y, 4.0, 0.3);
  EXPECT_NEAR(down.x, 6.0, 0.2);
  EXPECT_NEAR(down.y, -4.0, 0.3);
}

TEST(Trilateration, ABendDecidesTheMirror) {
  std::vector<std::pair<double, double>> path;
  for (int i = 0; i < 15; ++i) path.emplace_back(0.5 * i, 0.0);
  for (int i = 1; i < 10; ++i) path.emplace_back(7.0, 0.5 * i);
  const auto r = Trilaterate(Ranges(path, 6.0, -4.0, 1.0, 0.05, 2), Options());
  ASSERT_EQ(r.status, TrilaterationStatus::kUnique);
  EXPECT_NEAR(r.hypotheses[0].x, 6.0, 0.1);
  EXPECT_NEAR(r.hypotheses[0].y, -4.0, 0.1);
  EXPECT_GT(r.hypotheses[0].sxx, 0.0);
  EXPECT_LT(std::sqrt(r.hypotheses[0].sxx + r.hypotheses[0].syy), 0.2);
}

TEST(Trilateration, NeverFromTooLittleBaseline) {
  std::vector<std::pair<double, double>> path;
  for (int i = 0; i < 30; ++i) path.emplace_back(0.05 * i, 0.02 * i);  // 1.6 m of travel
  const auto r = Trilaterate(Ranges(path, 6.0, 4.0, 1.0, 0.05, 3), Options());
  EXPECT_EQ(r.status, TrilaterationStatus::kTooLittleBaseline);
  EXPECT_EQ(r.count, 0);
  EXPECT_LT(r.baseline_m, 3.0);
  std::vector<RangeSample> few(Ranges({{0, 0}, {5, 0}, {5, 5}}, 2, 2, 1, 0.05, 4));
  EXPECT_EQ(Trilaterate(few, Options()).status, TrilaterationStatus::kTooFewSamples);
}

TEST(Trilateration, InconsistentRangesAreNotAccepted) {
  std::vector<std::pair<double, double>> path;
  for (int i = 0; i < 10; ++i) path.emplace_back(i, 0.0);
  for (int i = 1; i < 10; ++i) path.emplace_back(9.0, i);
  auto s = Ranges(path, 4.0, 6.0, 1.0, 0.05, 5);
  for (size_t i = 0; i < s.size(); i += 2) s[i].range_m += 3.0;  // half the readings NLOS
  EXPECT_EQ(Trilaterate(s, Options()).status, TrilaterationStatus::kInconsistent);
}

TEST(Trilateration, OptionsValidate) {
  TrilaterationOptions o = Options();
  std::string e;
  EXPECT_TRUE(o.IsValid(&e));
  o.min_samples = 2;
  EXPECT_FALSE(o.IsValid(&e));
  EXPECT_NE(e.find("min_samples"), std::string::npos);
}

}  // namespace
}  // namespace civnav::beacons
