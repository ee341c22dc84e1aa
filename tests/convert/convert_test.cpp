#include <gtest/gtest.h>

#include <random>

#include "civnav/convert/displacement.h"
#include "civnav/convert/mrpt_pose.h"
#include "civnav/convert/screen.h"

namespace civnav::convert {
namespace {

using displacement::Vector6;

TEST(MrptPose, SameTransformOtherAngles) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> t(-5, 5), a(-0.5, 0.5);
  for (int k = 0; k < 100; ++k) {
    Vector6 p;
    p << t(rng), t(rng), t(rng), a(rng), a(rng), a(rng);
    const mrpt::poses::CPose3D c = ToCPose3D(p);
    // A point maps the same way through both.
    const Eigen::Vector3d q(0.3, -1.2, 7.0);
    const Eigen::Vector3d ours = displacement::toTransform(p) * q;
    double gx = 0, gy = 0, gz = 0;
    c.composePoint(q.x(), q.y(), q.z(), gx, gy, gz);
    EXPECT_NEAR(ours.x(), gx, 1e-12);
    EXPECT_NEAR(ours.y(), gy, 1e-12);
    EXPECT_NEAR(ours.z(), gz, 1e-12);
    EXPECT_LT((FromCPose3D(c) - p).norm(), 1e-12);
  }
}

TEST(MrptPose, AnglesDifferFromYawPitchRoll) {
  Vector6 p;
  p << 0, 0, 0, 0.1, 0.2, 0.3;  // theta, phi, psi about x, y, z, applied x first
  const mrpt::poses::CPose3D c = ToCPose3D(p);
  // A pure rotation about one axis has the same angle in both conventions...
  EXPECT_NEAR(ToCPose3D((Vector6() << 0, 0, 0, 0, 0, 0.3).finished()).yaw(), 0.3, 1e-12);
  // ...but a combined one does not: yaw is not psi.
  EXPECT_GT(std::abs(c.yaw() - 0.3), 1e-3);
}

TEST(Convert, SpotsRoundTripAndBadLaserIndex) {
  const auto g = displacement::ModuleGeometry::Paper();
  Vector6 p;
  p << 0.1, 1.02, 100, 0.001, 0.002, 0.003;
  const auto obs = displacement::PredictAll(g, p, 0.001);
  const laser_spots_t msg = ToSpotsMessage(5, "s", 2, obs, Screens::kBoth);
  EXPECT_EQ(msg.n_spots, 4);
  EXPECT_EQ(msg.module, 2);
  displacement::Observation back;
  std::string error;
  ASSERT_TRUE(ToObservation(msg, g, 0.002, &back, &error)) << error;
  ASSERT_EQ(back.spots.size(), 4u);
  EXPECT_EQ(back.spots[3].uv_m, obs.spots[3].uv_m);
  EXPECT_EQ(ToSpotsMessage(5, "s", 2, obs, Screens::kOnlyA).n_spots, 2);
  laser_spots_t bad = msg;
  bad.spots[0].laser = 7;
  EXPECT_FALSE(ToObservation(bad, g, 0.002, &back, &error));
  EXPECT_NE(error.find("laser 7"), std::string::npos) << error;
  laser_spots_t dup = msg;
  dup.spots[1] = dup.spots[0];
  EXPECT_FALSE(ToObservation(dup, g, 0.002, &back, &error));
  laser_spots_t range = msg;
  range.n_distances = 1;
  range.distances.push_back({100.0, 0.001});
  EXPECT_FALSE(ToObservation(range, g, 0.002, &back, &error));  // no distance meter configured
}

// ToObservation applies displacement::CheckObservation, the solver's and the EKF's own rules:
// what it accepts, the solver takes; what it refuses, the solver refuses with the same message.
TEST(Convert, ToObservationUsesTheOneSpotValidation) {
  const auto g = displacement::ModuleGeometry::Paper();
  Vector6 p;
  p << 0.1, 1.02, 100, 0.001, 0.002, 0.003;
  const laser_spots_t msg =
      ToSpotsMessage(5, "s", 0, displacement::PredictAll(g, p, 0.001), Screens::kBoth);
  const displacement::Solver solver(g, displacement::SolverOptions{});
  struct Case {
    void (*spoil)(laser_spots_t*);
    const char* problem;
  };
  const Case cases[] = {
      {[](laser_spots_t* m) { m->spots[2].sigma_m = -1e-3; }, "sigma out of range"},
      {[](laser_spots_t* m) { m->spots[2].sigma_m = 1e300; }, "sigma out of range"},
      {[](laser_spots_t* m) { m->spots[1] = m->spots[0]; }, "two spots of the same laser"},
      {[](laser_spots_t* m) { m->spots[0].laser = -1; }, "laser index out of range"},
  };
  for (const Case& c : cases) {
    laser_spots_t bad = msg;
    c.spoil(&bad);
    displacement::Observation obs;
    std::string error;
    EXPECT_FALSE(ToObservation(bad, g, 0.002, &obs, &error)) << c.problem;
    EXPECT_NE(error.find(c.problem), std::string::npos) << error;
    EXPECT_TRUE(obs.spots.empty());
    // The same spots handed to the solver directly fail the same rule.
    displacement::Observation direct;
    for (const auto& s : bad.spots)
      direct.spots.push_back(
          {s.screen == laser_spot_t::SCREEN_A ? displacement::Screen::kA : displacement::Screen::kB,
           s.laser,
           {s.u_m, s.v_m},
           s.sigma_m});
    Vector6 est;
    const auto sum = solver.Solve(direct, p, &est);
    EXPECT_EQ(sum.status, displacement::SolveStatus::kInvalidInput) << c.problem;
    EXPECT_NE(std::string(sum.message).find(c.problem), std::string::npos) << sum.message;
  }
}

TEST(Convert, EveryStatusHasItsOwnCode) {
  using S = displacement::SolveStatus;
  EXPECT_EQ(ToStatusCode(S::kConverged), +displacement_t::STATUS_CONVERGED);
  EXPECT_EQ(ToStatusCode(S::kRankDeficient), +displacement_t::STATUS_RANK_DEFICIENT);
  EXPECT_EQ(ToStatusCode(S::kUnresolvedOutlier), +displacement_t::STATUS_UNRESOLVED_OUTLIER);
  EXPECT_EQ(ToStatusCode(S::kStuck), +displacement_t::STATUS_STUCK);
  const S all[] = {S::kConverged,   S::kRankDeficient, S::kMaxIterations,     S::kDiverged,
                   S::kTooFewSpots, S::kInvalidInput,  S::kUnresolvedOutlier, S::kStuck};
  for (S a : all)
    for (S b : all)
      if (a != b) {
        EXPECT_NE(ToStatusCode(a), ToStatusCode(b)) << ToString(a) << " " << ToString(b);
      }
}

TEST(Convert, ImageViewOfEveryFormat) {
  image_t img = ToImageMessage(1, "cam", 0, 4, 2, std::vector<uint8_t>(8, 7));
  auto v = ToImageView(img);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->format, screen::PixelFormat::kGray8);
  EXPECT_EQ(v->row_stride, 4);
  img.pixel_format = image_t::PIXEL_BGR8;
  EXPECT_EQ(ToImageView(img)->format, screen::PixelFormat::kBgr8);
  img.pixel_format = 99;
  EXPECT_FALSE(ToImageView(img).has_value());
}

}  // namespace
}  // namespace civnav::convert
