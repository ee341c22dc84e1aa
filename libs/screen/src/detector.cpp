// Sub-pixel laser-spot detection: median background, threshold, 8-connected blobs (OpenCV),
// background-subtracted intensity-weighted centroids.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The intensity used for detection, one unsigned 16-bit value per pixel (no padding).
cv::Mat Intensity(const ImageView& image) {
  cv::Mat out(image.height, image.width, CV_16U);
  for (int r = 0; r < image.height; ++r) {
    const uint8_t* row = image.data + static_cast<size_t>(r) * image.row_stride;
    uint16_t* dst = out.ptr<uint16_t>(r);
    switch (image.format) {
      case PixelFormat::kGray8:
        for (int c = 0; c < image.width; ++c) dst[c] = row[c];
        break;
      case PixelFormat::kRgb8:  // red is the first byte
        for (int c = 0; c < image.width; ++c) dst[c] = row[3 * c];
        break;
      case PixelFormat::kBgr8:  // red is the third byte
        for (int c = 0; c < image.width; ++c) dst[c] = row[3 * c + 2];
        break;
      case PixelFormat::kGray16:  // little-endian, whatever the host's byte order
        for (int c = 0; c < image.width; ++c) {
          dst[c] = static_cast<uint16_t>(row[2 * c] | (row[2 * c + 1] << 8));
        }
        break;
    }
  }
  return out;
}

// Background (median), noise (MAD: median of |value - median|) and maximum of an image, from its
// histogram. The median is the upper one (sorted index count / 2).
struct Levels {
  int median = 0, mad = 0, max = 0;
};

Levels ImageLevels(const cv::Mat& I) {
  std::vector<uint32_t> hist(65536, 0);
  Levels out;
  for (int r = 0; r < I.rows; ++r) {
    const uint16_t* row = I.ptr<uint16_t>(r);
    for (int c = 0; c < I.cols; ++c) {
      ++hist[row[c]];
      out.max = std::max<int>(out.max, row[c]);
    }
  }
  const uint64_t rank = static_cast<uint64_t>(I.total()) / 2;  // 0-based index sought
  uint64_t seen = 0;
  for (int v = 0; v <= out.max; ++v) {
    seen += hist[v];
    if (seen > rank) {
      out.median = v;
      break;
    }
  }
  seen = hist[out.median];  // values within mad of the median
  while (seen <= rank) {
    ++out.mad;
    if (out.median - out.mad >= 0) seen += hist[out.median - out.mad];
    if (out.median + out.mad <= 65535) seen += hist[out.median + out.mad];
  }
  return out;
}

void CheckImage(const ImageView& image) {
  std::ostringstream why;
  if (image.width <= 0 || image.height <= 0) {
    why << "image size " << image.width << " x " << image.height << " is not positive";
  } else if (image.data == nullptr) {
    why << "image data is null";
  } else if (image.row_stride < image.width * BytesPerPixel(image.format)) {
    why << "row_stride " << image.row_stride
        << " is less than width * bytes per pixel = " << image.width * BytesPerPixel(image.format);
  } else {
    return;
  }
  throw std::invalid_argument("DetectSpots: " + why.str());
}

}  // namespace

int BytesPerPixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGray8:
      return 1;
    case PixelFormat::kRgb8:
    case PixelFormat::kBgr8:
      return 3;
    case PixelFormat::kGray16:
      return 2;
  }
  throw std::invalid_argument("BytesPerPixel: unknown PixelFormat");
}

bool DetectorOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(threshold > 0.0 && threshold < 1.0)) {
    why << "threshold = " << threshold << " must be in (0, 1)";
  } else if (!(min_contrast_sigmas >= 0.0 && std::isfinite(min_contrast_sigmas))) {
    why << "min_contrast_sigmas = " << min_contrast_sigmas << " must be finite and >= 0";
  } else if (min_area_px < 1) {
    why << "min_area_px = " << min_area_px << " must be >= 1";
  } else if (max_area_px < min_area_px) {
    why << "max_area_px = " << max_area_px << " must be >= min_area_px = " << min_area_px;
  } else if (max_spots < 1) {
    why << "max_spots = " << max_spots << " must be >= 1";
  } else if (!(pixel_sigma > 0.0 && std::isfinite(pixel_sigma))) {
    why << "pixel_sigma = " << pixel_sigma << " must be finite and > 0";
  } else {
    return true;
  }
  if (error != nullptr) *error = "DetectorOptions: " + why.str();
  return false;
}

std::vector<DetectedSpot> DetectSpots(const ImageView& image, const Homography& h,
                                      const DetectorOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument("DetectSpots: " + error);
  CheckImage(image);

  const cv::Mat I = Intensity(image);
  const int W = image.width, Hh = image.height;
  const Levels levels = ImageLevels(I);
  const double max_value = levels.max, background = levels.median;
  if (!(max_value > background)) return {};
  const double noise = std::max(1.4826 * levels.mad, 1.0);
  const double level =
      background + std::max(o.threshold * (max_value - background), o.min_contrast_sigmas * noise);
  if (!(max_value > level)) return {};

  // Integer intensities: I > level exactly when I > floor(level).
  cv::Mat mask;
  cv::compare(I, cv::Scalar(std::floor(level)), mask, cv::CMP_GT);  // 255 where I > level
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);

  std::vector<DetectedSpot> spots;
  for (int label = 1; label < n; ++label) {
    const int left = stats.at<int>(label, cv::CC_STAT_LEFT);
    const int top = stats.at<int>(label, cv::CC_STAT_TOP);
    const int right = left + stats.at<int>(label, cv::CC_STAT_WIDTH) - 1;
    const int bottom = top + stats.at<int>(label, cv::CC_STAT_HEIGHT) - 1;
    const int area = stats.at<int>(label, cv::CC_STAT_AREA);
    if (left == 0 || top == 0 || right == W - 1 || bottom == Hh - 1) continue;  // cut off
    if (area < o.min_area_px || area > o.max_area_px) continue;

    const bool blob_only = o.window_margin_px == 0;
    int margin = o.window_margin_px;
    if (margin < 0) {
      margin = static_cast<int>(std::ceil(1.5 * std::sqrt(area / kPi))) + 1;
    }
    // Clip the margin so the window stays inside the image, the same on every side (a one-sided
    // cut would pull the centroid).
    margin = std::min({margin, left, top, W - 1 - right, Hh - 1 - bottom});

    double sum = 0.0, sx = 0.0, sy = 0.0, peak = 0.0;
    for (int r = top - margin; r <= bottom + margin; ++r) {
      const uint16_t* row = I.ptr<uint16_t>(r);
      const int* lab = labels.ptr<int>(r);
      for (int c = left - margin; c <= right + margin; ++c) {
        if (lab[c] != label && (lab[c] != 0 || blob_only)) continue;  // another blob's pixel
        const double w = row[c] - background;
        sum += w;
        sx += w * c;
        sy += w * r;
        if (lab[c] == label) peak = std::max(peak, w);
      }
    }
    if (!(sum > 0.0)) continue;
    DetectedSpot s;
    s.px = Eigen::Vector2d(sx / sum, sy / sum);
    s.uv_m = h.PixelToScreen(s.px);
    const Eigen::Matrix2d J = h.JacobianAt(s.px);
    s.covariance_m = o.pixel_sigma * o.pixel_sigma * J * J.transpose();
    s.sigma_m = std::sqrt(0.5 * s.covariance_m.trace());
    s.peak = peak;
    s.intensity = sum;
    s.area_px = area;
    spots.push_back(s);
  }
  std::stable_sort(spots.begin(), spots.end(), [](const DetectedSpot& a, const DetectedSpot& b) {
    return a.intensity > b.intensity;
  });
  if (static_cast<int>(spots.size()) > o.max_spots) spots.resize(o.max_spots);
  return spots;
}

}  // namespace civnav::screen
