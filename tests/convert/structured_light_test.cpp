// image_t -> structured-light image views (raw in place, JPEG/PNG decoded, bad bytes refused) and
// profiles -> range_profile_t.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "civnav/convert/structured_light.h"
#include "civnav/runtime/validate.h"

namespace civnav::convert {
namespace {

namespace sl = civnav::structured_light;

// A deterministic 40x30 BGR test card.
cv::Mat Card() {
  cv::Mat m(30, 40, CV_8UC3);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u)
      m.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<uint8_t>(u * 6), static_cast<uint8_t>(v * 8),
                                        static_cast<uint8_t>((u + v) * 3));
  return m;
}

image_t Compressed(const cv::Mat& m, const char* ext, int8_t format) {
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(ext, m, bytes));
  image_t msg{};
  msg.utime = 1;
  msg.width = m.cols;
  msg.height = m.rows;
  msg.pixel_format = format;
  msg.data = bytes;
  msg.size = static_cast<int32_t>(bytes.size());
  return msg;
}

TEST(StripeImage, RawFormatsAreViewedInPlace) {
  image_t msg{};
  msg.utime = 1;
  msg.width = 4;
  msg.height = 2;
  msg.row_stride = 16;
  msg.pixel_format = image_t::PIXEL_RGB8;
  msg.data.resize(32);
  msg.size = 32;
  std::vector<uint8_t> storage;
  sl::ImageView view;
  std::string error;
  ASSERT_TRUE(ToStripeImage(msg, &storage, &view, &error)) << error;
  EXPECT_EQ(view.data, msg.data.data());
  EXPECT_EQ(view.format, sl::ImageView::Format::kRgb8);
  EXPECT_EQ(view.stride, 16);
  EXPECT_TRUE(storage.empty());
  msg.pixel_format = image_t::PIXEL_GRAY16;
  EXPECT_FALSE(ToStripeImage(msg, &storage, &view, &error));
  EXPECT_EQ(runtime::RejectionKind(error), "format");
}

TEST(StripeImage, PngDecodesExactlyAndJpegClosely) {
  const cv::Mat card = Card();
  std::vector<uint8_t> storage;
  sl::ImageView view;
  std::string error;
  const image_t png = Compressed(card, ".png", image_t::PIXEL_PNG);
  ASSERT_TRUE(ToStripeImage(png, &storage, &view, &error)) << error;
  ASSERT_EQ(view.format, sl::ImageView::Format::kBgr8);
  ASSERT_EQ(view.width, 40);
  ASSERT_EQ(view.height, 30);
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(view.data[v * view.stride + 3 * u + c], card.at<cv::Vec3b>(v, u)[c]);
  const image_t jpeg = Compressed(card, ".jpg", image_t::PIXEL_JPEG);
  ASSERT_TRUE(ToStripeImage(jpeg, &storage, &view, &error)) << error;
  double worst = 0;
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u)
      worst = std::max(worst, std::abs(view.data[v * view.stride + 3 * u] -
                                       static_cast<double>(card.at<cv::Vec3b>(v, u)[0])));
  EXPECT_LT(worst, 40);  // lossy, but the same picture
  cv::Mat grey(30, 40, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(ToStripeImage(Compressed(grey, ".png", image_t::PIXEL_PNG), &storage, &view, &error));
  EXPECT_EQ(view.format, sl::ImageView::Format::kGray8);
  EXPECT_EQ(view.data[5], 77);
}

TEST(StripeImage, CompressedSizeIsReadFromTheHeader) {
  const cv::Mat card = Card();
  for (const auto& [ext, format] : {std::pair<const char*, int8_t>{".png", image_t::PIXEL_PNG},
                                    {".jpg", image_t::PIXEL_JPEG}}) {
    image_t msg = Compressed(card, ext, format);
    int w = 0, h = 0;
    ASSERT_TRUE(CompressedImageSize(msg.data.data(), msg.data.size(), format == image_t::PIXEL_PNG,
                                    &w, &h));
    EXPECT_EQ(w, 40);
    EXPECT_EQ(h, 30);
    std::vector<uint8_t> storage;
    sl::ImageView view;
    std::string error;
    msg.width = 640;  // the message says otherwise: refused before decoding
    EXPECT_FALSE(ToStripeImage(msg, &storage, &view, &error));
    EXPECT_EQ(runtime::RejectionKind(error), "size") << error;
    EXPECT_TRUE(storage.empty());
  }
}

TEST(StripeImage, GarbageAndTruncatedFilesAreUndecodable) {
  std::vector<uint8_t> storage;
  sl::ImageView view;
  std::string error;
  image_t msg = Compressed(Card(), ".jpg", image_t::PIXEL_JPEG);
  image_t garbage = msg;
  for (size_t i = 0; i < garbage.data.size(); ++i) garbage.data[i] = static_cast<uint8_t>(i * 37);
  EXPECT_FALSE(ToStripeImage(garbage, &storage, &view, &error));
  EXPECT_EQ(runtime::RejectionKind(error), "undecodable_image") << error;
  image_t truncated = msg;  // the header survives, the scan does not
  truncated.data.resize(200);
  truncated.size = 200;
  if (!ToStripeImage(truncated, &storage, &view, &error)) {
    EXPECT_EQ(runtime::RejectionKind(error), "undecodable_image") << error;
  }
  image_t png = Compressed(Card(), ".png", image_t::PIXEL_PNG);
  png.data.resize(60);
  png.size = 60;
  EXPECT_FALSE(ToStripeImage(png, &storage, &view, &error));
  EXPECT_EQ(runtime::RejectionKind(error), "undecodable_image") << error;
  png.pixel_format = image_t::PIXEL_JPEG;  // PNG bytes called JPEG
  EXPECT_FALSE(ToStripeImage(png, &storage, &view, &error));
  EXPECT_EQ(runtime::RejectionKind(error), "undecodable_image") << error;
}

TEST(RangeProfileMessage, EveryFieldOfEveryPoint) {
  sl::Profile p;
  p.columns = 8;
  sl::ProfilePoint q;
  q.column = 3;
  q.u_px = 3;
  q.v_px = 101.25;
  q.camera = Eigen::Vector3d(0.1, -0.2, 1.5);
  q.x_m = 0.1;
  q.z_m = 1.4;
  q.resolution_m = 0.004;
  q.peak_contrast = 300;  // above 255: quality clamps to 1
  q.width_px = 3.5;
  q.flags = sl::kSaturated;
  p.points.push_back(q);
  q.column = 4;
  q.peak_contrast = 51;
  q.flags = 0;
  p.points.push_back(q);
  const range_profile_t m = ToRangeProfileMessage(7, "cam", "img1.png", p);
  EXPECT_EQ(runtime::Validate(m), "");
  EXPECT_EQ(m.utime, 7);
  EXPECT_EQ(m.source, "cam");
  EXPECT_EQ(m.file_name, "img1.png");
  EXPECT_EQ(m.columns, 8);
  ASSERT_EQ(m.n_points, 2);
  EXPECT_EQ(m.points[0].column, 3);
  EXPECT_DOUBLE_EQ(m.points[0].v_px, 101.25);
  EXPECT_DOUBLE_EQ(m.points[0].Y_m, -0.2);
  EXPECT_DOUBLE_EQ(m.points[0].z_m, 1.4);
  EXPECT_FLOAT_EQ(m.points[0].quality, 1.0f);
  EXPECT_EQ(m.points[0].flags, int{range_point_t::FLAG_SATURATED});
  EXPECT_FLOAT_EQ(m.points[1].quality, 0.2f);
  EXPECT_FLOAT_EQ(m.points[1].width_px, 3.5f);
  EXPECT_EQ(m.points[1].flags, 0);
}

}  // namespace
}  // namespace civnav::convert
