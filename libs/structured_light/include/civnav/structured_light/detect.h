// Stripe detection: one stripe centre per image column, in raw pixel coordinates.
//
// Both paths first turn the image into a stripe intensity I(u, v) in [0, 255]: a grey image is
// its own intensity; a colour image is weighted by the laser's colour, I = clamp(w_r R + w_g G +
// w_b B, 0, 255), e.g. red (1, 0, 0) or red minus green (1, -1, 0), which keeps a red stripe and
// drops warm (red and green) backgrounds that a red channel alone would keep.
//
// Fast path (DetectStripe), on the raw image, per column u:
//   1. regions: maximal runs of rows with I > threshold, each split into lobes (a stripe and a
//      reflection close to it make one run): from the highest row not yet taken, outwards while I
//      rises no more than valley_depth * (I_p - threshold) above the lowest value met on that
//      side; repeated on the rows left;
//   2. per region: its peak row p and value I_p, the local background b = the lower of the mean
//      levels of the `background_margin_px` rows above and below it, expected_width_px/2 away
//      from it (clear of the stripe's tails), the width w = the
//      full width at half height within the region (rows with I >= b + (I_p - b)/2, edges
//      interpolated linearly), saturated = I_p >= saturation_level;
//   3. the chosen region maximises the score (stated, not by size alone):
//        S = (I_p - threshold)/(I_max - threshold)                        amplitude, (0, 1]
//            - width_weight * min(1, |w - expected_width_px| / expected_width_px)
//            - continuity_weight * min(1, |c - c_ref| / continuity_px)
//      where I_max is the column's highest region peak and c_ref the median of the centres chosen
//      in the neighbouring columns (u - continuity_columns .. u + continuity_columns, u itself
//      left out) by a first pass without the continuity term (no c_ref: no continuity term).
//      A region whose centre lies outside the column's range gate [v_min, v_max] (optional, from
//      the geometry) is not a candidate. A secondary reflection that is brighter (amplitude 1
//      against 0.8) but wider (width term) and away from the neighbours (continuity term) loses;
//      With continuity = path the neighbours' median is replaced by one path through the frame:
//      per column either one candidate or "no stripe", chosen to maximise over all columns
//        sum_u S0(u)  -  sum_u min(2 break_cost, continuity_weight |c_u - c_{u-1}| /
//                                   continuity_px)
//                     -  break_cost * (ends of stripe pieces inside the image)
//      where S0 is the score above without the continuity term and with its amplitude relative
//      to the frame's typical brightest region (the median over columns of I_max, capped at 1),
//      and a column left without a stripe scores gap_score (exact, by dynamic programming over
//      the columns). A piece must
//      earn its two ends: an isolated bright column, or a textured object whose lobes jump from
//      column to column, loses to "no stripe" or to a continuous stripe beside it; such columns
//      are counted as unsupported;
//   4. the centre: the centroid of I - threshold over the peak +- max(expected, measured) width
//      (kCentroid), or the vertex of a least-squares parabola through ln(I - b) (kGaussian) or I
//      (kParabola) over the rows at or above half height (at least the peak and its two
//      neighbours); a
//      saturated plateau (two or more rows at saturation_level around the peak) gives the middle
//      of the plateau instead, flagged saturated.
// Reference path (DetectReference), as the paper does it: undistort the whole image (bilinear,
// the same K), convolve each column with a box kernel of `kernel_rows` rows (the stripe's
// thickness), threshold, keep the largest region of each column, take its intensity-weighted
// row centre, and map it back to the raw image.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "civnav/structured_light/camera.h"

namespace civnav::structured_light {

// An 8-bit image the caller owns (no copy). Row v starts at data + v * stride.
struct ImageView {
  enum class Format { kGray8, kRgb8, kBgr8 };
  int width = 0, height = 0;
  int stride = 0;  // bytes per row, >= width * channels
  Format format = Format::kGray8;
  const uint8_t* data = nullptr;
  int channels() const { return format == Format::kGray8 ? 1 : 3; }
  // Non-null data, positive size, stride large enough.
  bool IsValid(std::string* error) const;
};

// The laser's colour as weights on (R, G, B); ignored for grey images.
struct LaserColour {
  double r = 0.299, g = 0.587, b = 0.114;  // default: luminance
  // "grey" (luminance), "red", "green", "blue", or a difference "red-green", "green-red",
  // "red-blue", "blue-red", "green-blue", "blue-green". False with the reason for anything else.
  static std::optional<LaserColour> Parse(const std::string& name, std::string* error);
};

// A single-channel intensity image, row-major, stride = width.
struct IntensityImage {
  int width = 0, height = 0;
  std::vector<uint8_t> data;
  uint8_t at(int u, int v) const { return data[static_cast<size_t>(v) * width + u]; }
};
// Throws std::invalid_argument for an invalid view.
IntensityImage ToIntensity(const ImageView& image, const LaserColour& colour);

struct DetectorSettings {
  enum class Centre { kCentroid, kParabola, kGaussian };
  double threshold = 40;           // intensity units, [0, 255)
  double expected_width_px = 4;    // the stripe's full width at half maximum, > 0
  double width_weight = 0.5;       // >= 0
  double continuity_px = 6;        // > 0
  double continuity_weight = 0.6;  // >= 0
  int continuity_columns = 7;      // >= 0; 0 disables the continuity term
  enum class Continuity { kNeighbours, kPath };
  Continuity continuity = Continuity::kNeighbours;  // the reference: neighbours' median, or path
  double break_cost = 0.5;                          // path: per end of a stripe piece, >= 0
  double gap_score = 0;                             // path: score of a column left empty
  double background_margin_px = 8;                  // >= 1
  double saturation_level = 255;                    // (threshold, 255]
  double valley_depth = 0.2;  // (0, 1], of the lobe's height above the threshold
  int max_regions = 16;       // per column, the highest peaks kept as candidates, >= 1
  Centre centre = Centre::kCentroid;
  LaserColour colour;

  bool IsValid(std::string* error) const;
};

struct StripeCentre {
  bool found = false;
  double row = 0;            // raw sub-pixel row v of the centre
  double peak_contrast = 0;  // I_p - b
  double width_px = 0;       // full width at half height
  bool saturated = false;
  double score = 0;
  int region_begin = 0, region_end = 0;  // rows [begin, end)
};

struct Detection {
  std::vector<StripeCentre> columns;  // one per image column
  int64_t found = 0;                  // columns with a centre
  int64_t empty = 0;                  // columns with no region above the threshold
  int64_t gated = 0;                  // columns whose every region lay outside the range gate
  int64_t unsupported = 0;            // path: columns with candidates the path left empty
};

// The per-column row interval [v_min, v_max] a centre must lie in (e.g. from a range gate).
using RowGate = std::vector<std::pair<double, double>>;

// The fast path. `gate`, when given, has one interval per column. Throws std::invalid_argument
// for invalid settings, a gate of the wrong size.
Detection DetectStripe(const IntensityImage& image, const DetectorSettings& settings,
                       const RowGate* gate = nullptr);

// The same fast path with its working memory kept from frame to frame (no allocation once the
// first frame of a size has been seen), reading a grey image where the caller keeps it (no copy)
// and turning a colour one into its intensity (settings.colour) in a buffer it keeps. Results
// equal DetectStripe's on ToIntensity(image, settings.colour).
class StripeDetector {
 public:
  // Throws std::invalid_argument for invalid settings.
  explicit StripeDetector(const DetectorSettings& settings);
  ~StripeDetector();
  StripeDetector(StripeDetector&&) noexcept;
  StripeDetector& operator=(StripeDetector&&) noexcept;

  const DetectorSettings& settings() const { return settings_; }
  // Into `out` (its storage reused). Throws std::invalid_argument for an invalid image or a gate
  // of the wrong size.
  void Detect(const ImageView& image, const RowGate* gate, Detection* out);
  // A grey image: row v at data + v * stride.
  void Detect(const uint8_t* data, int width, int height, size_t stride, const RowGate* gate,
              Detection* out);

 private:
  struct Scratch;
  DetectorSettings settings_;
  std::unique_ptr<Scratch> scratch_;
};

// ToIntensity into `out` (its storage reused).
void ToIntensity(const ImageView& image, const LaserColour& colour, IntensityImage* out);

struct ReferenceSettings {
  int kernel_rows = 5;    // odd, >= 1: the stripe's thickness in rows
  double threshold = 40;  // on the filtered intensity, [0, 255)
  bool IsValid(std::string* error) const;
};

struct ReferenceCentre {
  int column = 0;        // column of the undistorted image
  double ideal_row = 0;  // its centre row in the undistorted image
  Eigen::Vector2d raw;   // the same point in the raw image
  int region_rows = 0;   // the size of the kept region
};

// The reference path; the camera's image size must equal the image's. Throws
// std::invalid_argument otherwise or for invalid settings.
std::vector<ReferenceCentre> DetectReference(const IntensityImage& image, const Camera& camera,
                                             const ReferenceSettings& settings);

}  // namespace civnav::structured_light
