#include "civnav/structured_light/triangulate.h"

#include <gtest/gtest.h>

#include "test_util.h"

#include <cmath>
#include <random>

namespace civnav::structured_light {
namespace {

CameraIntrinsics Distorted() { return testing::DistortedCamera(); }

// The paper's form with a laser above the camera tilted down 20 deg, 0.1 m off the camera.
Triangulator PaperGeometry(const CameraIntrinsics& k) {
  return Triangulator(Camera(k), LaserPlane::Paper(20 * M_PI / 180, 0.1));
}

TEST(Triangulate, PointLiesOnThePlaneAndOnThePixelsRay) {
  const Triangulator t(Camera(Distorted()), LaserPlane({0.003, 1, -0.018, -2.65e-02}));
  for (double u : {10.0, 320.0, 630.0})
    for (double v : {290.0, 400.0, 470.0}) {
      PointStatus st;
      const auto p = t.Triangulate({u, v}, &st);
      ASSERT_TRUE(p) << ToString(st) << " at " << u << "," << v;
      EXPECT_NEAR(p->profile.y(), 0, 1e-12);
      const Eigen::Vector2d back = t.camera().Distort(p->camera.head<2>() / p->camera.z());
      EXPECT_LT((back - Eigen::Vector2d(u, v)).norm(), 1e-8);
    }
  PointStatus st;
  EXPECT_FALSE(t.Triangulate({320, 10}, &st));  // above the horizon of a plane below the camera
  EXPECT_EQ(st, PointStatus::kBehind);
  EXPECT_FALSE(t.Triangulate({NAN, 10}, &st));
  EXPECT_EQ(st, PointStatus::kUndistortFailed);
}

TEST(Triangulate, ResolutionMatchesAnIndependentCentralDifference) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uu(5, 635), uv(5, 475);
  const Triangulator t(Camera(Distorted()), LaserPlane({0.003, 1, -0.018, -2.65e-02}));
  int checked = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector2d px(uu(rng), uv(rng));
    const auto p = t.Triangulate(px);
    if (!p || p->camera.norm() > 5) continue;  // near the horizon r is huge and fast-varying
    // The difference goes through Undistort, Intersect and ToProfile only (no Jacobian).
    auto profile_at = [&](double dv) -> std::optional<Eigen::Vector2d> {
      const auto q = t.camera().Undistort(px + Eigen::Vector2d(0, dv));
      if (!q) return std::nullopt;
      const auto X = t.plane().Intersect(*q);
      if (!X) return std::nullopt;
      const Eigen::Vector3d Xp = t.plane().ToProfile(*X);
      return Eigen::Vector2d(Xp.x(), Xp.z());
    };
    const double h = 1e-3;
    const auto a = profile_at(+h), b = profile_at(-h);
    if (!a || !b) continue;
    const double fd = (*a - *b).norm() / (2 * h);
    EXPECT_NEAR(p->resolution_m, fd, 1e-5 * fd) << px.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(Triangulate, ResolutionGrowsNonlinearlyWithRangeForThePapersGeometry) {
  CameraIntrinsics k = Distorted();
  const Triangulator t = PaperGeometry(k);
  // Down the centre column: the lower the row, the farther the point (the plane descends from
  // above the camera and meets the optical axis at 0.1 m / sin(20 deg) = 0.29 m).
  std::vector<double> range, r;
  for (int v = 0; v < 480; ++v) {
    const auto p = t.Triangulate({320, static_cast<double>(v)});
    if (!p || p->profile.z() > 10) continue;
    range.push_back(p->profile.z());
    r.push_back(p->resolution_m);
  }
  ASSERT_GT(range.size(), 100u);
  for (size_t i = 1; i < range.size(); ++i) {
    EXPECT_GT(range[i], range[i - 1]);
    EXPECT_GT(r[i], r[i - 1]) << "at range " << range[i];
  }
  // Nonlinear: r / range^2 stays within a factor 2 over a range span of > 5x, and r / range
  // does not: it grows with range.
  const size_t n = range.size() - 1;
  EXPECT_GT(range[n] / range[0], 5.0);
  EXPECT_GT((r[n] / range[n]) / (r[0] / range[0]), 3.0);
  const double q0 = r[0] / (range[0] * range[0]), qn = r[n] / (range[n] * range[n]);
  EXPECT_LT(std::max(q0, qn) / std::min(q0, qn), 2.0);
}

// The fast path's ray table against the exact undistortion, on the strongly distorted test camera
// and on one that folds inside the image (k3 large): every tabled ray within the table's stated
// pixel tolerance (re-distorted), dq/dv and so r within 1e-5 relative of the exact ones, and
// untabled segments (where the camera folds) refused so that the caller undistorts exactly; the
// triangulated point within kTolerancePx * r and r within 1e-5 relative (up to 100 m).
TEST(ColumnRayTable, MatchesTheExactUndistortionWithinItsTolerance) {
  CameraIntrinsics folding = Distorted();
  folding.k1 = 0.0;
  folding.k2 = 0.0;
  folding.k3 = -0.8;  // folds at r = 0.74: the image corners are beyond it
  for (const CameraIntrinsics& k : {Distorted(), folding}) {
    const Camera cam(k);
    const ColumnRayTable table(cam);
    const Triangulator t(cam, LaserPlane({0.003, 1, -0.018, -2.65e-02}));
    EXPECT_GT(table.plain_segments() + table.newton_segments(), 0);
    EXPECT_LE(table.max_residual_px(), ColumnRayTable::kTolerancePx);
    int64_t tabled = 0, refused = 0, worse_r = 0;
    double worst = 0;
    for (int u = 0; u < k.width; u += 3)
      for (double v = -0.5; v <= k.height - 0.5; v += 0.37) {
        Eigen::Vector2d q, dq;
        Eigen::Matrix2d J;
        const auto exact = cam.Undistort({double(u), v}, nullptr, &J);
        if (!table.Ray(u, v, &q, &dq)) {
          ++refused;
          continue;
        }
        // Where the table answers, the pixel undistorts and the table's ray re-distorts onto it.
        ASSERT_TRUE(exact) << u << "," << v;
        ++tabled;
        worst = std::max(worst, (cam.Distort(q) - Eigen::Vector2d(u, v)).norm());
        EXPECT_LT((dq - J.col(1)).norm(), 1e-5 * J.col(1).norm()) << u << "," << v;
        const auto a = t.FromRay({double(u), v}, q, dq), b = t.Triangulate({double(u), v});
        ASSERT_EQ(a.has_value(), b.has_value());
        // Near the plane's horizon r amplifies any ray error (1.5e-5 at 1.7 km): up to 100 m.
        if (a && b->camera.norm() < 100 &&
            std::abs(a->resolution_m - b->resolution_m) > 1e-5 * b->resolution_m)
          ++worse_r;
        if (a && b->camera.norm() < 100)
          EXPECT_LT((a->camera - b->camera).norm(), ColumnRayTable::kTolerancePx * b->resolution_m)
              << u << "," << v;
      }
    EXPECT_LE(worst, ColumnRayTable::kTolerancePx);
    EXPECT_EQ(worse_r, 0);
    EXPECT_GT(tabled, 80000);
    if (k.k3 == folding.k3)
      EXPECT_GT(refused, 0);  // the folded corners are not tabled
    else
      EXPECT_EQ(table.untabled_segments(), 0);
  }
}

}  // namespace
}  // namespace civnav::structured_light
