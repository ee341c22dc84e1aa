// The rooms simulator's ground truth on rooms written by hand (tests/features/rooms.h: the
// rectangular room with a turned square pillar and its five true corners, written out there by
// hand), a doorway written here, and the profiles' noise.
#include "civnav/sim/rooms_sim.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../features/rooms.h"

namespace {

using civnav::sim::RoomWorld;
using civnav::sim::SensorModel;
using civnav::sim::TruthCorner;
using V2 = Eigen::Vector2d;
namespace ft = civnav::features::testing;

// The sensor at the origin looking along +y: x_p = x, z_p = y.
const Eigen::Vector3d kPose(0, 0, M_PI / 2);

void AddClosed(const std::vector<V2>& poly, RoomWorld* w) {
  for (size_t i = 0; i < poly.size(); ++i) {
    const V2& p = poly[i];
    const V2& next = poly[(i + 1) % poly.size()];
    const V2& prev = poly[(i + poly.size() - 1) % poly.size()];
    w->vertices.push_back({p, (next - p).normalized(), (prev - p).normalized(), false});
  }
}

RoomWorld WorldOf(const ft::Room& r) {
  RoomWorld w;
  w.walls = r.Walls();
  AddClosed({{r.w, -r.d}, {r.w, r.d}, {-r.w, r.d}, {-r.w, -r.d}}, &w);
  AddClosed({{0, r.z0}, {r.h, r.z0 + r.h}, {0, r.z0 + 2 * r.h}, {-r.h, r.z0 + r.h}}, &w);
  return w;
}

double AngleDiff(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

void ExpectSame(const std::vector<TruthCorner>& got, const std::vector<ft::TrueCorner>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE("corner " + std::to_string(i));
    EXPECT_NEAR(got[i].x_m, want[i].p.x(), 1e-9);
    EXPECT_NEAR(got[i].z_m, want[i].p.y(), 1e-9);
    EXPECT_EQ(got[i].wild1, want[i].wild1);
    EXPECT_EQ(got[i].wild2, want[i].wild2);
    if (!want[i].wild1) {
      EXPECT_LT(AngleDiff(got[i].theta1_rad, want[i].theta1), 1e-9);
    }
    if (!want[i].wild2) {
      EXPECT_LT(AngleDiff(got[i].theta2_rad, want[i].theta2), 1e-9);
    }
  }
}

SensorModel Lidar() {
  SensorModel s;
  s.kind = SensorModel::Kind::kLidar;
  s.max_range_m = 10;
  return s;
}

TEST(RoomsSim, CastRayHitsTheNearestWall) {
  const std::vector<civnav::sim::Segment2> walls{{V2(-1, 2), V2(1, 2)}, {V2(-1, 1), V2(1, 1)}};
  EXPECT_NEAR(civnav::sim::CastRay(walls, V2(0, 1)), 1.0, 1e-12);
  EXPECT_NEAR(civnav::sim::CastRay(walls, V2(0, 1), V2(0, 1.5)), 0.5, 1e-12);
  EXPECT_TRUE(std::isinf(civnav::sim::CastRay(walls, V2(0, -1))));
  EXPECT_TRUE(std::isinf(civnav::sim::CastRay(walls, V2(1, 0))));
}

// Lidar (beams from +x_p to -x_p): the two far room corners, the pillar's convex front corner
// and its two occluding side corners (the hidden back faces are wildcards); the near room corners
// are behind the 180 deg field of view.
TEST(RoomsSim, LidarGroundTruthOfTheHandWrittenRoom) {
  for (double scale : {1.0, 2.0}) {
    const ft::Room room = ft::Room().Scaled(scale);
    ExpectSame(civnav::sim::VisibleCorners(WorldOf(room), Lidar(), kPose),
               ft::TrueCorners(room, true));
  }
}

// Structured light (columns from -x_p to +x_p, so the order and the angle slots swap).
TEST(RoomsSim, StructuredLightGroundTruthOfTheHandWrittenRoom) {
  for (double d : {1.0, 2.0, 4.0}) {
    const ft::Room room{0.45 * d, d, 0.5 * d, 0.1 * d};
    ExpectSame(civnav::sim::VisibleCorners(WorldOf(room), SensorModel(), kPose),
               ft::TrueCorners(room, false));
  }
  // Beyond max range (5 m) nothing is a corner: with the room at 6 m only the pillar's front
  // corner (3 m) is; its side corners have no return past them, so they are not occlusion
  // corners (a profile cannot tell them from the end of what it sees).
  const ft::Room far{0.45 * 6, 6, 0.5 * 6, 0.1 * 6};
  const auto c = civnav::sim::VisibleCorners(WorldOf(far), SensorModel(), kPose);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].z_m, 3.0, 1e-12);
  EXPECT_FALSE(c[0].wild1 || c[0].wild2);
}

// A doorway: wall y = 2 with a gap at |x| < 0.5, a corridor wall at y = 3 behind it. The jambs
// are occlusion corners whose door side is the wildcard; the corridor wall's ends seen through
// the door are the far sides of the jumps, not corners.
TEST(RoomsSim, DoorwayJambsAreOcclusionCornersWithTheDoorSideWild) {
  RoomWorld w;
  w.walls = {{V2(-3, 2), V2(-0.5, 2)}, {V2(0.5, 2), V2(3, 2)}, {V2(-4, 3), V2(4, 3)}};
  w.vertices = {{V2(0.5, 2), V2(1, 0), V2::Zero(), true},
                {V2(-0.5, 2), V2(-1, 0), V2::Zero(), true}};
  const auto lidar = civnav::sim::VisibleCorners(w, Lidar(), kPose);
  ASSERT_EQ(lidar.size(), 2u);
  // Lidar columns run from +x: the jamb at +0.5 first, its wall arm (towards +x) on the lower side.
  EXPECT_NEAR(lidar[0].x_m, 0.5, 1e-12);
  EXPECT_FALSE(lidar[0].wild1);
  EXPECT_TRUE(lidar[0].wild2);
  EXPECT_LT(AngleDiff(lidar[0].theta1_rad, 0), 1e-12);
  EXPECT_NEAR(lidar[1].x_m, -0.5, 1e-12);
  EXPECT_TRUE(lidar[1].wild1);
  EXPECT_LT(AngleDiff(lidar[1].theta2_rad, M_PI), 1e-12);
  const auto sl = civnav::sim::VisibleCorners(w, SensorModel(), kPose);
  ASSERT_EQ(sl.size(), 2u);
  EXPECT_NEAR(sl[0].x_m, -0.5, 1e-12);
  EXPECT_FALSE(sl[0].wild1);
  EXPECT_TRUE(sl[0].wild2);
  EXPECT_LT(AngleDiff(sl[0].theta1_rad, M_PI), 1e-12);
  // A box in front of the jamb at +0.5 hides it: then only the other one remains.
  w.walls.push_back({V2(0.3, 1.0), V2(0.7, 1.0)});
  EXPECT_EQ(civnav::sim::VisibleCorners(w, SensorModel(), kPose).size(), 1u);
}

// Structured-light noise is along the camera ray with sigma_px r(k), r(k) = z^2 / (f b).
TEST(RoomsSim, StructuredLightNoiseIsAlongTheRayWithSigmaPxTimesResolution) {
  RoomWorld w;
  w.walls = {{V2(-5, 2), V2(5, 2)}};
  SensorModel s;
  s.stripe_sigma_px = 0.5;
  double sum_sq = 0, across = 0;
  int n = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    for (const auto& p : civnav::sim::SimulateProfile(w, s, kPose, seed)) {
      ASSERT_TRUE(p.valid);
      EXPECT_NEAR(p.resolution_m, 4.0 / 60, 1e-12);
      const V2 ray = V2((p.column - 319.5) / 600, 1).normalized();
      const V2 q = V2(p.x_m, p.z_m);
      const V2 truth = 2.0 / ray.y() * ray;
      sum_sq += std::pow((q - truth).dot(ray) / (0.5 * 4.0 / 60), 2);
      const V2 e = q - truth;
      across = std::max(across, std::abs(e.x() * ray.y() - e.y() * ray.x()));
      ++n;
    }
  }
  EXPECT_NEAR(sum_sq / n, 1.0, 0.05);  // 12,800 samples: sd of the mean square 0.0125
  EXPECT_LT(across, 1e-12);
}

TEST(RoomsSim, GeneratedRoomsAreSeededAndHaveEveryKindOfCorner) {
  civnav::sim::RoomsScenario s;
  s.rooms = 5;
  s.profiles_per_room = 20;
  s.sensor = Lidar();
  std::string error;
  ASSERT_TRUE(s.IsValid(&error)) << error;
  const auto a = civnav::sim::SimulateRooms(s);
  const auto b = civnav::sim::SimulateRooms(s);
  ASSERT_EQ(a.size(), 100u);
  size_t two_line = 0, occlusion = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].points.size(), b[i].points.size());
    EXPECT_EQ(a[i].points[100].x_m, b[i].points[100].x_m);
    for (const auto& c : a[i].corners) (c.wild1 || c.wild2 ? occlusion : two_line)++;
  }
  EXPECT_GT(two_line, 100u);
  EXPECT_GT(occlusion, 100u);
  s.seed = 2;
  EXPECT_NE(civnav::sim::SimulateRooms(s)[0].points[100].x_m, a[0].points[100].x_m);
}

}  // namespace
