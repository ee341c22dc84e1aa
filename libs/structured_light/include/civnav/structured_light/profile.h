// One image -> one range profile: detection (detect.h), the validity mask and undistortion
// (camera.h), triangulation and range resolution (triangulate.h), per image column.
//
// Per column with a stripe centre (u, v) (raw pixels) the builder gives the camera point X_c,
// the profile point (x_p, z_p), r, and the quality (peak contrast, width, saturated flag), or
// counts why not:
//   masked    the centre's pixel (rounded) is masked by the camera's validity mask (folded
//             distortion): never a point from it;
//   empty     no region above the threshold in that column;
//   gated     every region lay outside the range gate, or the centre's range did;
//   rejected  the centre has no ray or its ray misses the plane (parallel or behind);
//   unsupported  ([detector] continuity = path) the column had candidates, but the path through
//             the frame left it without a stripe (an isolated or jumping bright region).
// The range gate is on the distance |X_c| from the camera centre, [min_range_m, max_range_m];
// before detection it becomes a row interval per column (the rows whose pixels triangulate into
// the gate, and the masked rows, so that a centre there is counted as masked), so a reflection
// outside it is no candidate.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "civnav/core/config.h"
#include "civnav/structured_light/detect.h"
#include "civnav/structured_light/triangulate.h"

namespace civnav::structured_light {

struct ProfileSettings {
  DetectorSettings detector;
  double min_range_m = 0.02;  // > 0
  double max_range_m = 50;    // > min_range_m, finite
  bool IsValid(std::string* error) const;
};

enum PointFlags : uint32_t { kSaturated = 1u << 0 };

struct ProfilePoint {
  int column = 0;   // the raw image column u
  double u_px = 0;  // raw sub-pixel position (u = column for the fast path)
  double v_px = 0;
  Eigen::Vector3d camera = Eigen::Vector3d::Zero();  // X_c, metres
  double x_m = 0, z_m = 0;                           // profile frame, metres
  double resolution_m = 0;                           // r, metres per pixel
  double peak_contrast = 0;                          // intensity units
  double width_px = 0;                               // full width at half height
  uint32_t flags = 0;                                // PointFlags
};

struct Profile {
  std::vector<ProfilePoint> points;  // in column order
  int64_t columns = 0, masked = 0, empty = 0, gated = 0, rejected = 0, unsupported = 0;
};

class ProfileBuilder {
 public:
  // Throws std::invalid_argument for invalid settings. The camera's image size may be unknown:
  // the first image sets it.
  ProfileBuilder(Camera camera, LaserPlane plane, ProfileSettings settings);

  // The profile of one image. False, with the reason in `error` and `out` untouched, for an
  // invalid image or one whose size is not the camera's. A grey image is read where it is (no
  // copy); `out`'s storage is reused. Each centre's ray comes from a ColumnRayTable (built with
  // the first image; within ColumnRayTable::kTolerancePx of the exact undistortion) where it
  // is tabled, from Camera::Undistort elsewhere.
  bool Build(const ImageView& image, Profile* out, std::string* error);

  // The same from the reference path (DetectReference: the paper's, on the whole undistorted
  // image): each centre's raw point becomes a ProfilePoint with column = the raw column nearest
  // u_px, (u_px, v_px) the raw position, peak_contrast the stripe intensity at that raw pixel
  // above the reference threshold, width_px the kept region's rows, saturated when that pixel is
  // at the detector's saturation_level; counts as above (`empty`: undistorted columns without a
  // region; a raw point outside the image counts as masked). Points in order of u_px.
  bool BuildReference(const ImageView& image, const ReferenceSettings& reference, Profile* out,
                      std::string* error);

  const Triangulator& triangulator() const { return triangulator_; }
  const ProfileSettings& settings() const { return settings_; }
  // Built with the first image (empty before).
  const ValidityMask& mask() const { return mask_; }
  const RowGate& row_gate() const { return gate_; }

 private:
  void Prepare();
  // The point of a raw stripe centre, or the count it goes to (false).
  // `start_ray` (optional) starts the undistortion; `ray` (optional) receives the undistorted ray,
  // NaN when there is none; `tabled`: an integer column's ray may come from the ColumnRayTable.
  bool MakePoint(int width, int height, const Eigen::Vector2d& raw, Profile* p, ProfilePoint* q,
                 const Eigen::Vector2d* start_ray = nullptr, Eigen::Vector2d* ray = nullptr,
                 bool tabled = false);
  Triangulator triangulator_;
  ProfileSettings settings_;
  ValidityMask mask_;
  RowGate gate_;
  StripeDetector detector_;
  Detection detection_;  // reused from frame to frame
  ColumnRayTable rays_;
};

// Everything a stripe-to-scan configuration holds, read strictly from `config`:
//   [detector]  threshold, expected_width_px, width_weight, continuity_px, continuity_weight,
//               continuity_columns, continuity (neighbours|path), break_cost, gap_score,
//               background_margin_px, saturation_level, valley_depth,
//               max_regions, centre = centroid|parabola|gaussian,
//               colour = grey|red|green|blue|red-green|...   (all optional: DetectorSettings)
//   [range]     min_m, max_m                                  (optional)
//   [reference] kernel_rows, threshold                        (optional: ReferenceSettings)
//   [camera]    file = FILE | K_FILE,D_FILE                   (optional; relative paths are kept
//                                                              as written)
//   [laser]     plane = A,B,C,D                                (optional; metres, camera frame)
// Throws ConfigError naming the file, section and key.
struct StripeSettings {
  ProfileSettings profile;
  ReferenceSettings reference;
  std::optional<std::string> camera;
  std::optional<Eigen::Vector4d> plane;
};
StripeSettings LoadStripeSettings(const Config& config);

}  // namespace civnav::structured_light
