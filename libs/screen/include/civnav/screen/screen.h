// Screen cameras of the dual laser-vision module: each station has a translucent screen (the
// plane z = 0 of its station frame; screen coordinates (u, v) in metres are that frame's x, y)
// and a camera behind it. This library maps pixels to screen metres through a homography
// calibrated from the screen's four corner marks, finds laser spots with sub-pixel accuracy and
// states which detected spot belongs to which laser.
//
// Pixel convention (everywhere in this library): px = (x, y) = (column, row), with integer values
// at pixel centres; (0, 0) is the centre of the top-left pixel (OpenCV's convention). Corner marks
// given in a configuration must use the same convention.
//
// Nothing here prints; bad parameters throw std::invalid_argument with a message naming them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace civnav::screen {

enum class PixelFormat {
  kGray8,   // 1 byte per pixel
  kRgb8,    // 3 bytes per pixel, R G B
  kBgr8,    // 3 bytes per pixel, B G R (OpenCV's order)
  kGray16,  // 2 bytes per pixel, little-endian
};

// Bytes per pixel of a format (1, 3 or 2).
int BytesPerPixel(PixelFormat format);

// A non-owning view of an image. row_stride is in bytes (>= width * BytesPerPixel(format));
// padding bytes at the end of a row are never read.
struct ImageView {
  int width = 0, height = 0, row_stride = 0;
  PixelFormat format = PixelFormat::kGray8;
  const uint8_t* data = nullptr;
};

// The projective map between a screen's pixels and its metres, calibrated from four marks.
// H() maps pixels to metres: [u v 1]^T ~ H [x y 1]^T. From FromCorners it is scaled so that the
// third homogeneous coordinate w = H.row(2) . [x y 1]^T is 1 at the centroid of the four corner
// pixels (w is then positive over the whole screen); FromMatrix scales its input to a largest
// singular value of 1.
class Homography {
 public:
  // Identity (pixels = metres); mostly useful for tests.
  Homography();

  // From the four corner marks: their pixel positions and their screen positions (metres),
  // corners_px[i] <-> corners_m[i]. A camera behind the screen sees it mirrored; that is fine
  // (any orientation is accepted). Throws std::invalid_argument, with a message saying why, when
  // a coordinate is not finite, two corners coincide, three corners are collinear (in either
  // set), or the two orderings are inconsistent (the map would fold the screen through the line
  // at infinity, e.g. two corners swapped).
  static Homography FromCorners(const std::array<Eigen::Vector2d, 4>& corners_px,
                                const std::array<Eigen::Vector2d, 4>& corners_m);

  // From a 3x3 matrix mapping pixels to metres (any non-zero scale). Throws
  // std::invalid_argument if it is not finite or singular.
  static Homography FromMatrix(const Eigen::Matrix3d& screen_H_px);

  Eigen::Vector2d PixelToScreen(const Eigen::Vector2d& px) const;
  Eigen::Vector2d ScreenToPixel(const Eigen::Vector2d& uv_m) const;

  // 2x2 Jacobian d(uv)/d(px) at a pixel (metres per pixel), to turn a pixel sigma into metres:
  // cov_m = J cov_px J^T.
  Eigen::Matrix2d JacobianAt(const Eigen::Vector2d& px) const;

  const Eigen::Matrix3d& H() const { return H_; }            // px -> m
  const Eigen::Matrix3d& HInverse() const { return Hinv_; }  // m -> px

 private:
  Eigen::Matrix3d H_;
  Eigen::Matrix3d Hinv_;
};

// Spot detector settings.
//
// Threshold rule: with b = the image's median intensity (the background) and M its maximum,
// spot pixels are those with intensity > b + max(threshold * (M - b), min_contrast_sigmas * n),
// where n = max(1.4826 * MAD, 1 intensity unit) is a robust estimate of the noise's 1-sigma (MAD
// = median absolute deviation from b). The second term keeps a dark image of pure noise from
// producing spots; it is inactive for real spots (threshold * (M - b) is larger).
struct DetectorOptions {
  double threshold = 0.5;            // in (0, 1): fraction of (max - median) above the median
  double min_contrast_sigmas = 6.0;  // >= 0; 0 disables the noise floor
  int min_area_px = 3;               // blob size limits (pixels above the threshold), inclusive
  int max_area_px = 2000;
  int max_spots = 16;        // >= 1; the brightest are kept
  double pixel_sigma = 0.3;  // assumed 1-sigma of a centroid in pixels (per axis), > 0
  // Centroid window: the blob's bounding box grown by this many pixels on each side (clipped
  // symmetrically so it stays inside the image). < 0 chooses it from the blob: ceil(1.5 r) + 1
  // with r = sqrt(area / pi), which reaches ~3.5 sigma of a Gaussian spot at threshold 0.5.
  // 0 uses the blob's own pixels only (the plain thresholded centroid, biased by up to ~0.1 px
  // when edge pixels cross the threshold).
  int window_margin_px = -1;

  // False with a message naming the option, its value and the violated constraint.
  bool IsValid(std::string* error) const;
};

struct DetectedSpot {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();    // sub-pixel centroid (pixel convention above)
  Eigen::Vector2d uv_m = Eigen::Vector2d::Zero();  // the centroid on the screen, metres
  Eigen::Matrix2d covariance_m = Eigen::Matrix2d::Zero();  // J (pixel_sigma^2 I) J^T, m^2
  double sigma_m = 0.0;    // sqrt(trace(covariance_m) / 2): the per-axis RMS sigma, metres
  double peak = 0.0;       // the blob's highest intensity minus the background (raw units)
  double intensity = 0.0;  // total intensity minus background over the centroid window
  int area_px = 0;         // pixels above the threshold (8-connected)
};

// Finds laser spots. Spots are 8-connected blobs of pixels above the threshold (rule above). Each
// spot's position is the centroid of the intensity minus the background level, weighted over the
// blob's centroid window (see window_margin_px); pixels of other blobs in the window are left
// out. Blobs that touch the image border are rejected (the spot is cut off, its centroid would be
// biased), as are blobs outside [min_area_px, max_area_px]. Results are sorted by decreasing total
// intensity, at most max_spots of them. Returns an empty vector for a flat image (max = median,
// e.g. all dark) or one with nothing above the noise floor.
// The background is one level for the whole image (its median): uneven illumination across the
// screen is not modelled.
// Colour images: only the red channel is used (the lasers are red line lasers), for kRgb8 the
// first byte of a pixel, for kBgr8 the third. kGray16 is read little-endian.
// Throws std::invalid_argument for invalid options or an inconsistent image view (non-positive
// size, null data, row_stride too small).
std::vector<DetectedSpot> DetectSpots(const ImageView& image, const Homography& h,
                                      const DetectorOptions& o);

// Which detection belongs to which laser.
//
// Rule: each laser i has a predicted spot position predicted_m[i] on this screen (metres, from
// the current pose estimate or the nominal pose). All (laser, detection) pairs with Euclidean
// distance <= gate_m are sorted by increasing distance (ties: lower laser index, then lower
// detection index) and taken greedily, one-to-one: a pair is accepted when neither its laser nor
// its detection is already matched. A pair farther apart than gate_m is never matched.
// Detections left over are extras (reflections, the other module's lasers, noise) and lasers left
// over are missing (spot off the screen, blocked or too dim); the caller counts them.
struct Assignment {
  std::vector<std::pair<int, int>> pairs;  // (laser index, detection index), by laser index
  std::vector<int> unmatched_detections;   // ascending
  std::vector<int> unmatched_lasers;       // ascending
};

// Throws std::invalid_argument if gate_m is negative or NaN (+infinity is allowed: no gate) or a
// prediction or a detection's uv_m is not finite.
Assignment AssignSpots(const std::vector<Eigen::Vector2d>& predicted_m,
                       const std::vector<DetectedSpot>& detected, double gate_m);

// For simulators and tests: a GRAY8 image (row_stride = width) of circular Gaussian spots in the
// image, intensity background + sum_k peak * exp(-|px - px_k|^2 / (2 spot_sigma_px^2)) sampled at
// pixel centres, px_k = h.ScreenToPixel(spots_m[k]), plus additive Gaussian noise (noise_sigma),
// rounded to the nearest integer and clamped to [0, 255]. The noise comes from std::mt19937 seeded
// with seed through the polar method on its raw output, so images are the same on every
// platform. Throws std::invalid_argument for non-positive sizes or spot_sigma_px, negative
// noise_sigma or non-finite values.
struct RenderOptions {
  int width = 640, height = 480;
  double spot_sigma_px = 2.0;
  double peak = 200;
  double background = 10;
  double noise_sigma = 2.0;
  uint32_t seed = 1;
};

std::vector<uint8_t> RenderSpots(const std::vector<Eigen::Vector2d>& spots_m, const Homography& h,
                                 const RenderOptions& o);

// An ImageView of a RenderSpots result.
ImageView Gray8View(const std::vector<uint8_t>& pixels, int width, int height);

}  // namespace civnav::screen
