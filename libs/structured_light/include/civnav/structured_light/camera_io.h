// Reading a camera (CameraIntrinsics) from the files calibration tools write.
//
// LoadCamera(spec) takes what `--camera` takes:
//   "FILE"            an OpenCV FileStorage file (YAML or XML) or a ROS camera_info YAML;
//   "K_FILE,D_FILE"   two plain-text matrices as numpy.savetxt writes them (whitespace- or
//                     comma-separated numbers, `#` comments): K 3x3, the distortion 1xN (or Nx1,
//                     as savetxt writes a 1-D array), N = 4 (k1 k2 p1 p2) or 5 (k1 k2 p1 p2 k3).
//                     A plain-text pair has no image size: it is unknown until the first image.
// (A FILE whose name itself contains a comma is taken as one file when it exists.)
//
// Keys, first match wins (names are case-sensitive, as in the files):
//   camera matrix  camera_matrix | cameraMatrix | K | k        3x3 (9 values)
//   distortion     distortion_coefficients | distCoeffs | D | d   4 or 5 values (longer lists,
//                  OpenCV's rational/thin-prism models, are accepted only when the extra terms are
//                  0)
//   image size     image_width + image_height | width + height (optional: else unknown)
//   model          distortion_model, when present: plumb_bob | radtan | rational_polynomial
// A matrix may be an OpenCV `!!opencv-matrix` (rows, cols, dt, data), a ROS map
// `{rows, cols, data}`, or a flat sequence `[...]` (ROS's `K: [...]` / `D: [...]` style).
// K must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew) with fx, fy > 0.
//
// ROS camera_info: only K and D are used. R (rectification_matrix) and P (projection_matrix) are
// NOT applied: the stripe is triangulated on the raw camera's rays, and the laser plane is given
// in that raw camera's frame. For a monocular camera R is the identity and P is K (or the
// optimal new camera matrix of the undistorted image), neither of which changes a ray; for one
// camera of a stereo pair R rotates into the rectified frame and P adds the baseline, which would
// move the plane's frame, so they must not be mixed in silently.
//
// Every error is a CameraFileError whose what() names the file and the key:
//   "cam.yaml: camera_matrix: expected 3x3 (9 values), got 2x3"
#pragma once

#include <stdexcept>
#include <string>

#include "civnav/structured_light/camera.h"

namespace civnav::structured_light {

class CameraFileError : public std::runtime_error {
 public:
  CameraFileError(std::string file, std::string key, const std::string& what);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_, key_;
};

// FILE or K_FILE,D_FILE as above. Throws CameraFileError. The result passes IsValid.
CameraIntrinsics LoadCamera(const std::string& spec);

// The two forms on their own.
CameraIntrinsics LoadCameraFileStorage(const std::string& path);
CameraIntrinsics LoadCameraText(const std::string& k_path, const std::string& d_path);

}  // namespace civnav::structured_light
