// Calibration of the structured-light sensor: the camera's intrinsics by Zhang's method and the
// laser plane from the stripe on a calibration board (or on a flat target at known distances).
//
// Camera (CalibrateCamera): cv::calibrateCamera on the board points of every view where the board
// was found (Zhang's closed form, then Levenberg-Marquardt on the reprojection error), the
// plumb_bob model k1 k2 p1 p2 k3 (options fix k3 = 0, the aspect ratio, p1 = p2 = 0). The RMS
// reprojection error is sqrt(sum of squared residuals / number of points), in pixels, as
// calibrateCamera returns it.
//
// Laser plane:
//   1. the board's pose camera_T_board from its pattern (EstimateBoardPose: solvePnP, iterative,
//      on the raw pixels with the camera's distortion), so its plane n_b.X + d_b = 0 in the camera
//      frame; or, for a flat target perpendicular to the optical axis at distance z_k, the plane
//      z = z_k (FlatTarget);
//   2. the stripe's centres in the stripe image (DetectStripe, one per column; with a board image
//      of the same pose taken with the laser off, on the difference stripe - board), undistorted
//      to rays and intersected with the target's plane (StripeOnTarget). A point whose board-frame
//      position lies outside the pattern's extent grown by a margin is off the board (the stripe
//      on the wall behind it, or on the board's holder) and rejected, and so is a ray that misses
//      the target's plane (parallel, behind the camera);
//   3. a robust plane fit through the points of every view (FitLaserPlane): RANSAC on three
//      points (deterministic, seeded), the inliers within a threshold of the plane, then
//      least-squares refinement (the plane through the inliers' centroid with the normal of their
//      smallest singular vector) and re-selection of the inliers until the set stops changing.
//      Reflections (points on the target but off the laser plane) fall out as outliers. The
//      points of one view lie on one line, so the plane needs at least two views with inliers
//      whose lines are not parallel (checked: the inliers' second singular value).
// The plane is A x + B y + C z + D = 0 in the camera frame, metres, (A, B, C) a unit vector and
// D >= 0 (the camera centre on the positive side): what `--laser-plane` takes.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "civnav/structured_light/board.h"
#include "civnav/structured_light/camera.h"
#include "civnav/structured_light/detect.h"

namespace civnav::structured_light {

// A calibration that cannot be done (too few views, degenerate geometry), with the reason.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraCalibrationOptions {
  bool fix_k3 = false;            // k3 = 0
  bool fix_aspect_ratio = false;  // fx / fy fixed at 1 (OpenCV's CALIB_FIX_ASPECT_RATIO)
  bool zero_tangential = false;   // p1 = p2 = 0
  int min_views = 3;              // views with the board found, >= 3
};

struct CameraCalibration {
  CameraIntrinsics intrinsics;      // with the image size
  double rms_px = 0;                // RMS reprojection error over every point
  std::vector<double> view_rms_px;  // per view, in the order given
};

// Zhang's method on `views` (the board points of each view, as DetectBoard gives them) of
// width x height images. Throws CalibrationError for fewer than min_views views, a view with the
// wrong number of points, or a calibration that fails or is not finite.
CameraCalibration CalibrateCamera(const std::vector<std::vector<Eigen::Vector2d>>& views,
                                  const BoardSpec& board, int width, int height,
                                  const CameraCalibrationOptions& options = {});

// camera_T_board: X_camera = R X_board + t.
struct BoardPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double rms_px = 0;  // reprojection error of the pose
};
// The board's pose from its detected points (solvePnP), or nullopt when it fails.
std::optional<BoardPose> EstimateBoardPose(const Camera& camera, const BoardSpec& board,
                                           const std::vector<Eigen::Vector2d>& points);

// The plane the stripe lies on in one view: n.X + d = 0 in the camera frame (n unit), with the
// board's pose and extent when it is a board.
struct TargetPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
  std::optional<BoardPose> pose;                     // board only
  Eigen::Vector4d extent = Eigen::Vector4d::Zero();  // x_min x_max y_min y_max, board frame
};
// The board's plane; the extent is the pattern's grown by margin_m on every side.
TargetPlane BoardTarget(const BoardPose& pose, const BoardSpec& board, double margin_m);
// A flat target perpendicular to the optical axis at z = distance_m (> 0).
TargetPlane FlatTarget(double distance_m);

struct StripeOnTarget {
  std::vector<Eigen::Vector3d> points;             // camera frame, metres
  std::vector<Eigen::Vector2d> pixels;             // their raw stripe centres
  int columns = 0, found = 0;                      // image columns, columns with a centre
  int off_target = 0;                              // outside the board's extent
  std::vector<Eigen::Vector2d> off_target_pixels;  // their raw stripe centres
  int no_ray = 0;  // undistortion failed, or the ray misses the plane
};
// The stripe intensity of one view: the stripe image's (by `colour`), minus the board image's
// when `board_image` is given (same size and format; the laser-off view of the same pose),
// clamped at 0. Throws std::invalid_argument for invalid views or a size mismatch.
IntensityImage StripeIntensity(const ImageView& stripe, const ImageView* board_image,
                               const LaserColour& colour);
// Steps 2 above for one view. The camera's image size must be the image's.
StripeOnTarget StripePointsOnTarget(const Camera& camera, const IntensityImage& stripe,
                                    const DetectorSettings& detector, const TargetPlane& target);

struct PlaneFitOptions {
  double inlier_threshold_m = 0.002;  // distance to the plane, > 0
  int iterations = 2000;              // RANSAC samples, >= 1
  unsigned seed = 1;
};
struct PlaneFit {
  Eigen::Vector4d abcd = Eigen::Vector4d::Zero();  // (A, B, C) unit, D >= 0
  double rms_m = 0;                                // of the inliers' distances
  int inliers = 0, outliers = 0;
  int views_used = 0;  // views with at least one inlier
  std::vector<int> view_inliers, view_outliers;
};
// The robust fit through the points of every view. Throws CalibrationError when there are too
// few points, fewer than two views with inliers, or the inliers do not span a plane (one line).
PlaneFit FitLaserPlane(const std::vector<std::vector<Eigen::Vector3d>>& views,
                       const PlaneFitOptions& options = {});

}  // namespace civnav::structured_light
