// The hardened lcm-gen decoders (cmake/civnavLcmGuard.cmake): corrupt length fields make decode()
// fail cleanly instead of allocating gigabytes, throwing, or reading outside the buffer.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include <civnav/image_t.hpp>
#include <civnav/laser_spots_t.hpp>
#include <civnav/range_profile_t.hpp>

namespace {

std::vector<uint8_t> Encode(const civnav::laser_spots_t& m) {
  std::vector<uint8_t> buf(m.getEncodedSize());
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

civnav::laser_spots_t TwoSpots() {
  civnav::laser_spots_t m{};
  m.utime = 1000;
  m.source = "cam";
  m.module = 3;
  m.n_spots = 2;
  m.spots.resize(2);
  m.spots[0].screen = civnav::laser_spot_t::SCREEN_A;
  m.spots[0].laser = 1;
  m.spots[0].u_m = 0.25;
  m.spots[1].screen = civnav::laser_spot_t::SCREEN_B;
  m.n_distances = 0;
  return m;
}

// Offset of n_spots: hash 8, utime 8, source length 4 + "cam\0" 4, module 4.
constexpr size_t kNSpotsOffset = 8 + 8 + 4 + 4 + 4;
constexpr size_t kSourceLenOffset = 8 + 8;

void PutBigEndian(std::vector<uint8_t>* buf, size_t offset, uint32_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) (*buf)[offset + i] = (value >> (8 * (bytes - 1 - i))) & 0xff;
}

TEST(DecodeGuard, RoundTripStillWorks) {
  const auto buf = Encode(TwoSpots());
  civnav::laser_spots_t out;
  ASSERT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  EXPECT_EQ(out.n_spots, 2);
  EXPECT_EQ(out.spots[0].laser, 1);
  EXPECT_DOUBLE_EQ(out.spots[0].u_m, 0.25);
  EXPECT_EQ(out.source, "cam");
}

TEST(DecodeGuard, HugeArrayLengthFailsWithoutAllocating) {
  auto buf = Encode(TwoSpots());
  PutBigEndian(&buf, kNSpotsOffset, 0x7fff, 2);  // 32767 spots claimed in a 100-byte message
  civnav::laser_spots_t out;
  EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  EXPECT_LT(out.spots.capacity(), 100u);
}

TEST(DecodeGuard, NegativeArrayLengthFailsWithoutThrowing) {
  auto buf = Encode(TwoSpots());
  PutBigEndian(&buf, kNSpotsOffset, 0xfffe, 2);  // -2
  civnav::laser_spots_t out;
  int r = 0;
  EXPECT_NO_THROW(r = out.decode(buf.data(), 0, static_cast<int>(buf.size())));
  EXPECT_LT(r, 0);
}

TEST(DecodeGuard, ZeroOrNegativeStringLengthFails) {
  for (uint32_t len : {0u, 0xffffffffu, 0x80000000u}) {
    auto buf = Encode(TwoSpots());
    PutBigEndian(&buf, kSourceLenOffset, len, 4);
    civnav::laser_spots_t out;
    int r = 0;
    EXPECT_NO_THROW(r = out.decode(buf.data(), 0, static_cast<int>(buf.size()))) << len;
    EXPECT_LT(r, 0) << len;
  }
}

TEST(DecodeGuard, TruncatedMessageFails) {
  const auto buf = Encode(TwoSpots());
  for (size_t n = 0; n < buf.size(); ++n) {
    civnav::laser_spots_t out;
    EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(n)), 0) << "length " << n;
  }
}

TEST(DecodeGuard, HugeImageByteCountFails) {
  civnav::image_t img{};
  img.utime = 5;
  img.source = "c";
  img.width = 2;
  img.height = 2;
  img.row_stride = 2;
  img.pixel_format = civnav::image_t::PIXEL_GRAY8;
  img.size = 4;
  img.data = {1, 2, 3, 4};
  std::vector<uint8_t> buf(img.getEncodedSize());
  ASSERT_GT(img.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  // size field: hash 8, utime 8, source 4+2, file_name 4+1, module 4, width 4, height 4,
  // stride 4, format 1.
  PutBigEndian(&buf, 8 + 8 + 6 + 5 + 4 + 4 + 4 + 4 + 1, 0x7fffffff, 4);
  civnav::image_t out;
  EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  EXPECT_LT(out.data.capacity(), 1000u);
}

TEST(DecodeGuard, HugeRangeProfilePointCountFails) {
  civnav::range_profile_t p{};
  p.utime = 5;
  p.source = "s";
  p.columns = 640;
  p.points.resize(1);
  p.n_points = 1;
  std::vector<uint8_t> buf(p.getEncodedSize());
  ASSERT_GT(p.encode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  // n_points: hash 8, utime 8, source 4+2, file_name 4+1, columns 4.
  PutBigEndian(&buf, 8 + 8 + 6 + 5 + 4, 0x7fffffff, 4);
  civnav::range_profile_t out;
  EXPECT_LT(out.decode(buf.data(), 0, static_cast<int>(buf.size())), 0);
  EXPECT_LT(out.points.capacity(), 1000u);
  PutBigEndian(&buf, 8 + 8 + 6 + 5 + 4, 1, 4);  // the true count decodes again
  EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  EXPECT_EQ(out.columns, 640);
}

}  // namespace
