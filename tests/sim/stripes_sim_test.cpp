// The stripe renderer (civnav/sim/stripes_sim.h): a pixel-integrated stripe's values and centroid,
// the reflection distribution's statistics on a seed, and the truth against the geometry of
// civnav/structured_light (a flat wall's stripe from the forward projection alone, the true point
// re-projected to the true centre, a step's points on the scene and first hits).
#include "civnav/sim/stripes_sim.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../structured_light/test_util.h"

namespace {

namespace sim = civnav::sim;
namespace sl = civnav::structured_light;
constexpr double kAlpha = 20 * M_PI / 180, kPy = 0.1;

// The tests' distorted camera (k1 = -0.30, ...; it does not fold in the image).
sl::Triangulator Tri() {
  return {sl::Camera(sl::testing::DistortedCamera()), sl::LaserPlane::Paper(kAlpha, kPy)};
}

std::vector<sim::Segment2> Wall(double z, double x0 = -20, double x1 = 20) {
  return {{Eigen::Vector2d(x0, z), Eigen::Vector2d(x1, z)}};
}

TEST(StripesSim, PixelIntegratedGaussianSumsToTheIntegralAndCentresOnTheTruth) {
  for (double s : {0.7, 1.0, 2.0, 3.0})
    for (double c : {100.0, 100.25, 100.5, 100.83}) {
      double sum = 0, sv = 0;
      for (int v = 0; v < 200; ++v) {
        const double I = sim::PixelIntegratedGaussian(v, c, s, 200);
        sum += I;
        sv += I * v;
      }
      EXPECT_NEAR(sum, 200 * s * std::sqrt(2 * M_PI), 1e-9 * sum) << s << " " << c;
      // The centroid of the pixel masses is the true centre up to the aliasing term of a sampled
      // Gaussian, of the order exp(-2 pi^2 s^2): 6e-5 at s = 0.7, 3e-9 at s = 1.
      EXPECT_NEAR(sv / sum, c, s < 1 ? 1e-4 : 1e-8) << s << " " << c;
    }
  // Not point-sampled: at s = 1 the centre pixel holds 0.9598 A, not A.
  EXPECT_NEAR(sim::PixelIntegratedGaussian(100, 100, 1, 1), 0.95985, 1e-5);
}

TEST(StripesSim, RenderedColumnCentroidIsTheTrueCentre) {
  // Noise-free, no ambient light, no reflections: the 8-bit rounded columns' centroids.
  std::vector<sim::StripeColumnTruth> cols(64);
  for (int u = 0; u < 64; ++u) {
    cols[u].stripe = true;
    cols[u].v_px = 60 + u / 64.0;  // every sub-pixel phase
  }
  sim::StripeRenderOptions o;
  o.amplitude = 200;
  o.stripe_sigma_px = 2;
  o.noise_sigma = 0;
  o.ambient = 0;
  o.reflection_fraction = 0;
  const auto im = sim::RenderStripeImage(&cols, 120, o, 1);
  ASSERT_EQ(im.size(), 64u * 120u);
  double worst = 0;
  for (int u = 0; u < 64; ++u) {
    double sum = 0, sv = 0;
    for (int v = 0; v < 120; ++v) {
      ASSERT_EQ(im[v * 64 + u], std::lround(sim::PixelIntegratedGaussian(v, cols[u].v_px, 2, 200)));
      sum += im[v * 64 + u];
      sv += double(im[v * 64 + u]) * v;
    }
    worst = std::max(worst, std::abs(sv / sum - cols[u].v_px));
    EXPECT_FALSE(cols[u].reflection);
  }
  EXPECT_LT(worst, 0.02);  // 8-bit rounding only
}

TEST(StripesSim, ReflectionDistributionOnASeed) {
  const int w = 20000, h = 240;
  std::vector<sim::StripeColumnTruth> cols(w);
  for (auto& c : cols) {
    c.stripe = true;
    c.v_px = 120.3;
  }
  sim::StripeRenderOptions o;  // 20% of columns, 30-120%, 1-3x, 10-100 px
  o.stripe_sigma_px = 1.5;
  sim::RenderStripeImage(&cols, h, o, 42);
  int n = 0, above = 0;
  double amp = 0, wid = 0, dist = 0, amin = 1e9, amax = 0, wmin = 1e9, wmax = 0, dmin = 1e9,
         dmax = 0;
  for (const auto& c : cols) {
    if (!c.reflection) continue;
    ++n;
    const double a = c.reflection_amplitude / o.amplitude, s = c.reflection_sigma_px / 1.5,
                 d = std::abs(c.reflection_v_px - c.v_px);
    amp += a;
    wid += s;
    dist += d;
    above += c.reflection_v_px < c.v_px;
    amin = std::min(amin, a), amax = std::max(amax, a);
    wmin = std::min(wmin, s), wmax = std::max(wmax, s);
    dmin = std::min(dmin, d), dmax = std::max(dmax, d);
  }
  // Binomial(20000, 0.2): sd 57 columns; uniform means 0.75, 2, 55.
  EXPECT_NEAR(n, 4000, 200);
  EXPECT_NEAR(amp / n, 0.75, 0.02);
  EXPECT_NEAR(wid / n, 2.0, 0.04);
  EXPECT_NEAR(dist / n, 55, 2);
  EXPECT_NEAR(double(above) / n, 0.5, 0.04);
  EXPECT_GE(amin, 0.3);
  EXPECT_LE(amax, 1.2);
  EXPECT_LT(amin, 0.32);
  EXPECT_GT(amax, 1.18);
  EXPECT_GE(wmin, 1.0);
  EXPECT_LE(wmax, 3.0);
  EXPECT_GE(dmin, 10.0);
  EXPECT_LE(dmax, 100.0);
  // Seeded: the same seed the same image and reflections, another seed others.
  std::vector<sim::StripeColumnTruth> a(cols.begin(), cols.begin() + 100), b = a, c = a;
  EXPECT_EQ(sim::RenderStripeImage(&a, h, o, 7), sim::RenderStripeImage(&b, h, o, 7));
  EXPECT_NE(sim::RenderStripeImage(&a, h, o, 7), sim::RenderStripeImage(&c, h, o, 8));
}

TEST(StripesSim, FlatWallTruthMatchesTheForwardProjection) {
  const sl::Triangulator tri = Tri();
  for (double z : {0.5, 1.0, 2.5}) {
    const auto t = sim::TrueStripe(Wall(z), tri, 10);
    int n = 0;
    for (int u = 0; u < 640; u += 7) {
      ASSERT_TRUE(t[u].stripe) << u;
      ++n;
      // Independent of the root search: points of the profile line z_p = z projected forward.
      const double v = sl::testing::StripeRow(tri.camera(), tri.plane(), z, u);
      EXPECT_NEAR(t[u].v_px, v, 2e-3) << z << " " << u;
      EXPECT_NEAR(t[u].z_m, z, 1e-6);
      // The true point re-projects to (u, v_px) through the camera and the plane.
      const Eigen::Vector3d X = tri.plane().ToCamera({t[u].x_m, 0, t[u].z_m});
      const Eigen::Vector2d px = tri.camera().Distort(X.head<2>() / X.z());
      EXPECT_NEAR(px.x(), u, 1e-5);
      EXPECT_NEAR(px.y(), t[u].v_px, 1e-5);
      EXPECT_NEAR((X - t[u].camera).norm(), 0, 1e-6);
      // r(k) is the triangulator's at that pixel.
      const auto p = tri.Triangulate(Eigen::Vector2d(u, t[u].v_px));
      ASSERT_TRUE(p);
      EXPECT_NEAR(t[u].resolution_m, p->resolution_m, 1e-9);
    }
    EXPECT_GT(n, 90);
  }
  // Beyond max_range: no stripe.
  const auto far = sim::TrueStripe(Wall(3), tri, 2.5);
  for (const auto& c : far) EXPECT_FALSE(c.stripe);
}

TEST(StripesSim, StepAndBoxPointsLieOnTheSceneAndAreFirstHits) {
  // A wall at 2 m, a box face at 0.8 m in front of its left half, the box's side wall.
  std::vector<sim::Segment2> scene = Wall(2.0);
  scene.push_back({Eigen::Vector2d(-1, 0.8), Eigen::Vector2d(0.2, 0.8)});
  scene.push_back({Eigen::Vector2d(0.2, 0.8), Eigen::Vector2d(0.2, 1.2)});
  const auto t = sim::TrueStripe(scene, Tri(), 10);
  int near = 0, far = 0;
  for (const auto& c : t) {
    if (!c.stripe) continue;
    const Eigen::Vector2d q(c.x_m, c.z_m);
    EXPECT_NEAR(sim::CastRay(scene, q.normalized()), q.norm(), 1e-6);  // the first hit
    const bool on_box = std::abs(c.z_m - 0.8) < 1e-6 || std::abs(c.x_m - 0.2) < 1e-6;
    EXPECT_TRUE(on_box || std::abs(c.z_m - 2.0) < 1e-6) << c.x_m << " " << c.z_m;
    near += std::abs(c.z_m - 0.8) < 1e-6;
    far += std::abs(c.z_m - 2.0) < 1e-6;
  }
  EXPECT_GT(near, 100);
  EXPECT_GT(far, 100);
}

TEST(StripesSim, RoomInProfileFrame) {
  sim::RoomWorld w;
  w.walls = {{Eigen::Vector2d(1, 3), Eigen::Vector2d(2, 3)}};
  // At (1, 1) heading +y: z_p = y - 1, x_p = x - 1 (x_p to the right of the heading).
  const auto s = sim::RoomInProfileFrame(w, Eigen::Vector3d(1, 1, M_PI / 2));
  EXPECT_NEAR(s[0].a.x(), 0, 1e-12);
  EXPECT_NEAR(s[0].a.y(), 2, 1e-12);
  EXPECT_NEAR(s[0].b.x(), 1, 1e-12);
  EXPECT_NEAR(s[0].b.y(), 2, 1e-12);
}

}  // namespace
