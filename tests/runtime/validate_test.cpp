#include "civnav/runtime/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace civnav::runtime {
namespace {

laser_spots_t GoodSpots() {
  laser_spots_t m{};
  m.utime = 10;
  m.source = "s";
  m.module = 0;
  m.n_spots = 1;
  m.spots.resize(1);
  m.spots[0].screen = laser_spot_t::SCREEN_B;
  m.spots[0].laser = 0;
  m.n_distances = 0;
  return m;
}

TEST(Validate, GoodSpotsPass) { EXPECT_EQ(Validate(GoodSpots()), ""); }

TEST(Validate, NanSpotIsRejectedAsNan) {
  auto m = GoodSpots();
  m.spots[0].v_m = std::numeric_limits<double>::quiet_NaN();
  const std::string why = Validate(m);
  EXPECT_EQ(RejectionKind(why), "nan") << why;
  EXPECT_NE(why.find("spots.v_m"), std::string::npos) << why;
}

TEST(Validate, InfDistanceIsRejected) {
  auto m = GoodSpots();
  m.n_distances = 1;
  m.distances.resize(1);
  m.distances[0].range_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RejectionKind(Validate(m)), "nan");
}

TEST(Validate, LengthMismatchIsSize) {
  auto m = GoodSpots();
  m.n_spots = 2;
  EXPECT_EQ(RejectionKind(Validate(m)), "size");
}

TEST(Validate, UnknownScreenIsValue) {
  auto m = GoodSpots();
  m.spots[0].screen = 7;
  EXPECT_EQ(RejectionKind(Validate(m)), "value");
}

TEST(Validate, DisplacementWithNanCovarianceIsRejected) {
  displacement_t d{};
  d.utime = 1;
  EXPECT_EQ(Validate(d), "");
  d.covariance[5][5] = std::nan("");
  EXPECT_EQ(RejectionKind(Validate(d)), "nan");
}

TEST(Validate, ImageSizesMustAgree) {
  image_t img{};
  img.utime = 1;
  img.width = 4;
  img.height = 2;
  img.row_stride = 4;
  img.pixel_format = image_t::PIXEL_GRAY8;
  img.size = 8;
  img.data.resize(8);
  EXPECT_EQ(Validate(img), "");
  img.row_stride = 3;  // less than width
  EXPECT_EQ(RejectionKind(Validate(img)), "value");
  img.row_stride = 4;
  img.pixel_format = 42;
  EXPECT_EQ(RejectionKind(Validate(img)), "value");
  img.pixel_format = image_t::PIXEL_RGB8;  // 4x2 RGB needs 24 bytes
  EXPECT_EQ(RejectionKind(Validate(img)), "value");
}

TEST(Validate, NegativeUtimeIsValue) {
  odometry_t o{};
  o.utime = -5;
  EXPECT_EQ(RejectionKind(Validate(o)), "value");
}

TEST(Validate, OdometryPoseMustBeFinite) {
  odometry_t o{};
  o.utime = 5;
  EXPECT_EQ(Validate(o), "");
  o.theta_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(RejectionKind(Validate(o)), "nan");
}

}  // namespace
}  // namespace civnav::runtime
