#include "civnav/core/normal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace civnav::core {
namespace {

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// 400,000 variates of a seeded engine: moments, the tails beyond the ziggurat's last layer
// (r = 3.44) and the Kolmogorov-Smirnov distance to the normal CDF. For n = 400,000 the KS
// distance of a true normal sample exceeds 0.0026 with probability about 1e-3, so a table
// mistake (a layer too wide or too narrow shifts the CDF by its share, about 1/128) fails.
TEST(ZigguratNormal, MomentsTailsAndDistributionOfASeededSample) {
  std::mt19937_64 engine(20261222);
  const ZigguratNormal& n = ZigguratNormal::Get();
  const size_t count = 400000;
  std::vector<double> x(count);
  double sum = 0, sq = 0, quad = 0;
  size_t beyond3 = 0, beyond_r = 0;
  for (double& v : x) {
    v = n(engine);
    ASSERT_TRUE(std::isfinite(v));
    sum += v;
    sq += v * v;
    quad += v * v * v * v;
    beyond3 += std::fabs(v) > 3.0;
    beyond_r += std::fabs(v) > 3.442619855899;
  }
  const double mean = sum / count, var = sq / count - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5 * std::sqrt(1.0 / count));
  EXPECT_NEAR(var, 1.0, 5 * std::sqrt(2.0 / count));
  EXPECT_NEAR(quad / count, 3.0, 5 * std::sqrt(96.0 / count));
  // P(|x| > 3) = 0.0026998, P(|x| > r) = 0.000576: within 5 binomial sigma.
  EXPECT_NEAR(beyond3, 0.0026998 * count, 5 * std::sqrt(0.0027 * count));
  EXPECT_NEAR(beyond_r, 0.000576 * count, 5 * std::sqrt(0.000576 * count));
  std::sort(x.begin(), x.end());
  double ks = 0;
  for (size_t i = 0; i < count; ++i) {
    const double c = NormalCdf(x[i]);
    ks = std::max({ks, std::fabs(c - static_cast<double>(i) / count),
                   std::fabs(c - static_cast<double>(i + 1) / count)});
  }
  EXPECT_LT(ks, 0.0026);
}

TEST(ZigguratNormal, ScaledDrawsAndNoDrawForZeroSigma) {
  std::mt19937_64 a(7), b(7);
  const ZigguratNormal& n = ZigguratNormal::Get();
  EXPECT_EQ(n(a, 0.0), 0.0);
  EXPECT_EQ(n(a, -1.0), 0.0);
  EXPECT_EQ(a(), b());  // no draw was taken
  const double unit = n(b);
  std::mt19937_64 c(7);
  c();
  EXPECT_DOUBLE_EQ(n(c, 2.5), 2.5 * unit);
}

}  // namespace
}  // namespace civnav::core
