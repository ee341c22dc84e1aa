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

TEST(Validate, CompressedImagesCarryTheirFileAndNoStride) {
  image_t img{};
  img.utime = 1;
  img.width = 640;
  img.height = 480;
  img.row_stride = 0;
  img.pixel_format = image_t::PIXEL_JPEG;
  img.data.assign(100, 0xff);  // whether it decodes is the reader's check
  img.size = 100;
  EXPECT_EQ(Validate(img), "");
  img.pixel_format = image_t::PIXEL_PNG;
  EXPECT_EQ(Validate(img), "");
  img.row_stride = 640;
  EXPECT_EQ(RejectionKind(Validate(img)), "size");
  img.row_stride = 0;
  img.data.clear();
  img.size = 0;
  EXPECT_EQ(RejectionKind(Validate(img)), "size");
  img.width = 0;
  EXPECT_EQ(RejectionKind(Validate(img)), "value");
}

TEST(Validate, RangeProfilePointsAreFiniteAndFewerThanColumns) {
  range_profile_t p{};
  p.utime = 1;
  p.columns = 2;
  p.points.resize(2);
  p.n_points = 2;
  EXPECT_EQ(Validate(p), "");
  p.columns = 0;  // not stated (a lidar importer may leave it)
  EXPECT_EQ(Validate(p), "");
  p.columns = 1;
  EXPECT_EQ(RejectionKind(Validate(p)), "value");
  p.columns = 2;
  p.points[1].v_px = std::nan("");
  EXPECT_EQ(RejectionKind(Validate(p)), "nan");
  p.points[1].v_px = 3;
  p.points[0].Y_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RejectionKind(Validate(p)), "nan");
  p.points[0].Y_m = 0;
  p.points[0].width_px = std::nanf("");
  EXPECT_EQ(RejectionKind(Validate(p)), "nan");
  p.points[0].width_px = 3;
  p.points[0].resolution_m = -1;
  EXPECT_EQ(RejectionKind(Validate(p)), "value");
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
