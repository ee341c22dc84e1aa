#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

// The identity homography: "metres" are pixels, so detection is tested in pixels.
const Homography kIdentity;

std::vector<DetectedSpot> Detect(const std::vector<uint8_t>& pixels, const RenderOptions& r,
                                 const DetectorOptions& o = DetectorOptions()) {
  return DetectSpots(Gray8View(pixels, r.width, r.height), kIdentity, o);
}

// RMS over `n` random sub-pixel positions of the centroid error (pixels), one spot per image.
double CentroidRms(int n, const DetectorOptions& o, int* misses) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> x(30.0, 290.0), y(30.0, 210.0);
  double sum2 = 0.0;
  *misses = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d truth(x(rng), y(rng));
    RenderOptions r;  // a 320 x 240 crop keeps the test quick
    r.width = 320;
    r.height = 240;
    r.noise_sigma = 2.0;
    r.seed = 1000 + k;
    const auto spots = Detect(RenderSpots({truth}, kIdentity, r), r, o);
    if (spots.size() != 1) {
      ++*misses;
      continue;
    }
    sum2 += (spots[0].px - truth).squaredNorm();
  }
  return std::sqrt(sum2 / (n - *misses));
}

TEST(DetectSpots, SubPixelAccuracyOverRandomPositions) {
  int misses = 0;
  const double rms = CentroidRms(200, DetectorOptions(), &misses);
  DetectorOptions plain;
  plain.window_margin_px = 0;  // the blob's own pixels only, for comparison
  int plain_misses = 0;
  const double plain_rms = CentroidRms(200, plain, &plain_misses);
  RecordProperty("rms_px", std::to_string(rms));
  RecordProperty("rms_px_blob_pixels_only", std::to_string(plain_rms));
  std::printf(
      "[ measured ] centroid RMS error over 200 random positions (sigma 2 px, peak 200, "
      "noise 2): %.4f px (window), %.4f px (blob pixels only)\n",
      rms, plain_rms);
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(plain_misses, 0);
  EXPECT_LT(rms, 0.1);
  // The window is the better estimator; this keeps the default honest.
  EXPECT_LT(rms, plain_rms);
}

TEST(DetectSpots, NoiseFreeSpotIsFoundToAHundredthOfAPixel) {
  RenderOptions r;
  r.noise_sigma = 0.0;
  for (const Eigen::Vector2d& truth :
       {Eigen::Vector2d(100.25, 200.75), Eigen::Vector2d(321.5, 99.1),
        Eigen::Vector2d(500.0, 400.0)}) {
    const auto spots = Detect(RenderSpots({truth}, kIdentity, r), r);
    ASSERT_EQ(spots.size(), 1u);
    EXPECT_LT((spots[0].px - truth).norm(), 0.01) << truth.transpose();
  }
}

TEST(DetectSpots, TwoSpotsSortedByIntensity) {
  RenderOptions r;
  const Eigen::Vector2d a(150.3, 120.7), b(420.6, 330.2);
  std::vector<uint8_t> img = RenderSpots({a}, kIdentity, r);
  r.peak = 120;  // b is dimmer
  r.seed = 2;
  const std::vector<uint8_t> dim = RenderSpots({b}, kIdentity, r);
  for (size_t i = 0; i < img.size(); ++i) img[i] = std::max(img[i], dim[i]);
  const auto spots = Detect(img, r);
  ASSERT_EQ(spots.size(), 2u);
  EXPECT_LT((spots[0].px - a).norm(), 0.1);
  EXPECT_LT((spots[1].px - b).norm(), 0.15);
  EXPECT_GT(spots[0].intensity, spots[1].intensity);
  EXPECT_NEAR(spots[0].peak, 190.0, 12.0);
  EXPECT_GT(spots[0].area_px, 10);
  EXPECT_LT((spots[0].uv_m - spots[0].px).norm(), 1e-12);  // identity homography
  EXPECT_NEAR(spots[0].sigma_m, 0.3, 1e-12);               // pixel_sigma through J = I
}

TEST(DetectSpots, MaxSpotsKeepsTheBrightest) {
  RenderOptions r;
  r.noise_sigma = 0.0;
  std::vector<uint8_t> img(static_cast<size_t>(r.width) * r.height, 0);
  for (int k = 0; k < 5; ++k) {
    r.peak = 60.0 + 30.0 * k;
    const auto one = RenderSpots({Eigen::Vector2d(80.0 + 100.0 * k, 240.0)}, kIdentity, r);
    for (size_t i = 0; i < img.size(); ++i) img[i] = std::max(img[i], one[i]);
  }
  DetectorOptions o;
  o.threshold = 0.1;  // all five above it
  o.max_spots = 3;
  const auto spots = Detect(img, r, o);
  ASSERT_EQ(spots.size(), 3u);
  EXPECT_NEAR(spots[0].px.x(), 480.0, 0.01);
  EXPECT_NEAR(spots[1].px.x(), 380.0, 0.01);
  EXPECT_NEAR(spots[2].px.x(), 280.0, 0.01);
}

TEST(DetectSpots, SpotOnTheBorderIsRejected) {
  RenderOptions r;
  const Eigen::Vector2d inside(300.4, 200.6);
  for (const Eigen::Vector2d& edge :
       {Eigen::Vector2d(1.0, 240.0), Eigen::Vector2d(320.0, 478.5), Eigen::Vector2d(639.0, 0.0)}) {
    const auto spots = Detect(RenderSpots({inside, edge}, kIdentity, r), r);
    ASSERT_EQ(spots.size(), 1u) << edge.transpose();
    EXPECT_LT((spots[0].px - inside).norm(), 0.1);
  }
}

TEST(DetectSpots, FlatOrDarkImagesGiveNothing) {
  RenderOptions r;
  for (const int value : {0, 10, 255}) {
    const std::vector<uint8_t> flat(static_cast<size_t>(r.width) * r.height, value);
    EXPECT_TRUE(Detect(flat, r).empty()) << value;
  }
  // A dark image of pure noise: the noise floor keeps it empty.
  for (const double noise : {0.3, 2.0, 5.0}) {
    r.noise_sigma = noise;
    EXPECT_TRUE(Detect(RenderSpots({}, kIdentity, r), r).empty()) << noise;
  }
}

TEST(DetectSpots, ColourImagesUseTheRedChannel) {
  RenderOptions r;
  r.noise_sigma = 0.0;
  const Eigen::Vector2d red(200.3, 150.8), green(400.1, 300.4);
  const auto red_img = RenderSpots({red}, kIdentity, r);
  r.peak = 250;  // brighter, but not red
  const auto green_img = RenderSpots({green}, kIdentity, r);
  const size_t n = red_img.size();
  std::vector<uint8_t> rgb(3 * n), bgr(3 * n);
  for (size_t i = 0; i < n; ++i) {
    rgb[3 * i + 0] = red_img[i];
    rgb[3 * i + 1] = green_img[i];
    rgb[3 * i + 2] = green_img[i];
    bgr[3 * i + 0] = green_img[i];
    bgr[3 * i + 1] = green_img[i];
    bgr[3 * i + 2] = red_img[i];
  }
  for (const auto& [format, bytes] :
       {std::make_pair(PixelFormat::kRgb8, &rgb), std::make_pair(PixelFormat::kBgr8, &bgr)}) {
    ImageView v;
    v.width = r.width;
    v.height = r.height;
    v.row_stride = 3 * r.width;
    v.format = format;
    v.data = bytes->data();
    const auto spots = DetectSpots(v, kIdentity, DetectorOptions());
    ASSERT_EQ(spots.size(), 1u) << static_cast<int>(format);
    EXPECT_LT((spots[0].px - red).norm(), 0.01) << static_cast<int>(format);
  }
}

TEST(DetectSpots, Gray16LittleEndian) {
  RenderOptions r;
  const Eigen::Vector2d truth(250.7, 190.2);
  const auto img8 = RenderSpots({truth}, kIdentity, r);
  // A 12-bit-style image: value * 16 + 5, so the low byte matters.
  std::vector<uint8_t> img16(2 * img8.size());
  for (size_t i = 0; i < img8.size(); ++i) {
    const uint16_t v = static_cast<uint16_t>(img8[i] * 16 + 5);
    img16[2 * i] = static_cast<uint8_t>(v & 0xff);
    img16[2 * i + 1] = static_cast<uint8_t>(v >> 8);
  }
  ImageView v;
  v.width = r.width;
  v.height = r.height;
  v.row_stride = 2 * r.width;
  v.format = PixelFormat::kGray16;
  v.data = img16.data();
  const auto s16 = DetectSpots(v, kIdentity, DetectorOptions());
  const auto s8 = Detect(img8, r);
  ASSERT_EQ(s16.size(), 1u);
  ASSERT_EQ(s8.size(), 1u);
  EXPECT_LT((s16[0].px - truth).norm(), 0.1);
  EXPECT_LT((s16[0].px - s8[0].px).norm(), 1e-6);  // an affine change of intensity
  EXPECT_NEAR(s16[0].peak, 16.0 * s8[0].peak, 1e-3);
}

TEST(DetectSpots, RowStrideLargerThanWidth) {
  RenderOptions r;
  const Eigen::Vector2d truth(100.6, 380.3);
  const auto img = RenderSpots({truth}, kIdentity, r);
  const int stride = r.width + 13;
  std::vector<uint8_t> padded(static_cast<size_t>(stride) * r.height, 255);  // bright padding
  for (int row = 0; row < r.height; ++row) {
    std::copy_n(img.begin() + static_cast<size_t>(row) * r.width, r.width,
                padded.begin() + static_cast<size_t>(row) * stride);
  }
  ImageView v = Gray8View(img, r.width, r.height);
  v.row_stride = stride;
  v.data = padded.data();
  const auto strided = DetectSpots(v, kIdentity, DetectorOptions());
  const auto packed = Detect(img, r);
  ASSERT_EQ(strided.size(), 1u);
  ASSERT_EQ(packed.size(), 1u);
  EXPECT_EQ(strided[0].px, packed[0].px);
  EXPECT_EQ(strided[0].area_px, packed[0].area_px);
}

TEST(DetectSpots, AreaFilters) {
  RenderOptions r;
  r.noise_sigma = 0.0;
  const Eigen::Vector2d big(200.0, 200.0), small(450.0, 250.0);
  r.spot_sigma_px = 4.0;  // half-max radius ~4.7 px: ~70 pixels
  std::vector<uint8_t> img = RenderSpots({big}, kIdentity, r);
  r.spot_sigma_px = 1.0;  // ~5 pixels
  const auto small_img = RenderSpots({small}, kIdentity, r);
  for (size_t i = 0; i < img.size(); ++i) img[i] = std::max(img[i], small_img[i]);

  DetectorOptions o;
  auto both = Detect(img, r, o);
  ASSERT_EQ(both.size(), 2u);
  const int big_area = both[0].area_px, small_area = both[1].area_px;
  EXPECT_GT(big_area, 40);
  EXPECT_LT(small_area, 10);
  EXPECT_GE(small_area, 3);

  o.min_area_px = small_area + 1;
  auto spots = Detect(img, r, o);
  ASSERT_EQ(spots.size(), 1u);
  EXPECT_LT((spots[0].px - big).norm(), 0.05);

  o.min_area_px = 1;
  o.max_area_px = big_area - 1;
  spots = Detect(img, r, o);
  ASSERT_EQ(spots.size(), 1u);
  EXPECT_LT((spots[0].px - small).norm(), 0.05);

  o.min_area_px = small_area;  // inclusive limits keep both
  o.max_area_px = big_area;
  EXPECT_EQ(Detect(img, r, o).size(), 2u);
}

TEST(DetectSpots, SigmaMetresFollowTheJacobian) {
  // 2 mm per pixel in u, 1 mm in v.
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(0, 0) = 0.002;
  H(1, 1) = 0.001;
  const Homography h = Homography::FromMatrix(H);
  RenderOptions r;
  const auto img = RenderSpots({Eigen::Vector2d(0.6, 0.25)}, h, r);
  DetectorOptions o;
  o.pixel_sigma = 0.5;
  const auto spots = DetectSpots(Gray8View(img, r.width, r.height), h, o);
  ASSERT_EQ(spots.size(), 1u);
  EXPECT_NEAR(spots[0].covariance_m(0, 0), std::pow(0.5 * 0.002, 2), 1e-15);
  EXPECT_NEAR(spots[0].covariance_m(1, 1), std::pow(0.5 * 0.001, 2), 1e-15);
  EXPECT_NEAR(spots[0].sigma_m, std::sqrt(0.5 * (1e-6 + 0.25e-6)), 1e-12);
  EXPECT_LT((spots[0].uv_m - Eigen::Vector2d(0.6, 0.25)).norm(), 0.0002);
}

TEST(DetectorOptions, IsValidNamesTheOption) {
  const auto message = [](const DetectorOptions& o) {
    std::string e;
    EXPECT_FALSE(o.IsValid(&e));
    return e;
  };
  std::string e;
  EXPECT_TRUE(DetectorOptions().IsValid(&e));
  DetectorOptions o;
  o.threshold = 1.0;
  EXPECT_NE(message(o).find("threshold"), std::string::npos);
  o = DetectorOptions();
  o.min_area_px = 0;
  EXPECT_NE(message(o).find("min_area_px"), std::string::npos);
  o = DetectorOptions();
  o.max_area_px = 2;
  EXPECT_NE(message(o).find("max_area_px"), std::string::npos);
  o = DetectorOptions();
  o.max_spots = 0;
  EXPECT_NE(message(o).find("max_spots"), std::string::npos);
  o = DetectorOptions();
  o.pixel_sigma = -1;
  EXPECT_NE(message(o).find("pixel_sigma"), std::string::npos);
  o = DetectorOptions();
  o.min_contrast_sigmas = -1;
  EXPECT_NE(message(o).find("min_contrast_sigmas"), std::string::npos);
  EXPECT_FALSE(o.IsValid(nullptr));

  RenderOptions r;
  const auto img = RenderSpots({}, kIdentity, r);
  EXPECT_THROW(Detect(img, r, o), std::invalid_argument);
}

TEST(DetectSpots, BadImageViewsThrow) {
  std::vector<uint8_t> bytes(100, 0);
  ImageView v;
  v.width = 10;
  v.height = 10;
  v.row_stride = 10;
  v.data = nullptr;
  EXPECT_THROW(DetectSpots(v, kIdentity, DetectorOptions()), std::invalid_argument);
  v.data = bytes.data();
  v.row_stride = 9;
  EXPECT_THROW(DetectSpots(v, kIdentity, DetectorOptions()), std::invalid_argument);
  v.row_stride = 10;
  v.format = PixelFormat::kGray16;  // needs 20 bytes a row
  EXPECT_THROW(DetectSpots(v, kIdentity, DetectorOptions()), std::invalid_argument);
  v.format = PixelFormat::kGray8;
  v.width = 0;
  EXPECT_THROW(DetectSpots(v, kIdentity, DetectorOptions()), std::invalid_argument);
}

TEST(RenderSpots, DeterministicAndValidated) {
  RenderOptions r;
  const auto a = RenderSpots({Eigen::Vector2d(10, 10)}, kIdentity, r);
  const auto b = RenderSpots({Eigen::Vector2d(10, 10)}, kIdentity, r);
  EXPECT_EQ(a, b);
  r.seed = 2;
  EXPECT_NE(RenderSpots({Eigen::Vector2d(10, 10)}, kIdentity, r), a);
  r.noise_sigma = 0.0;
  const auto clean = RenderSpots({Eigen::Vector2d(10, 10)}, kIdentity, r);
  EXPECT_EQ(clean[10 * r.width + 10], 210);  // background + peak
  EXPECT_EQ(clean[0], 10);
  r.spot_sigma_px = 0.0;
  EXPECT_THROW(RenderSpots({}, kIdentity, r), std::invalid_argument);
  r = RenderOptions();
  r.width = 0;
  EXPECT_THROW(RenderSpots({}, kIdentity, r), std::invalid_argument);
  r = RenderOptions();
  r.noise_sigma = -1;
  EXPECT_THROW(RenderSpots({}, kIdentity, r), std::invalid_argument);
}

}  // namespace
}  // namespace civnav::screen
