// The laser plane of the line laser, the profile frame on it, and ray-plane triangulation.
//
// General form: the plane A x + B y + C z + D = 0 in the camera frame (x right, y down, z
// forward; metres). The four values need not be normalised and may be negative. With
// n = (A, B, C)/|(A, B, C)| and d = D/|(A, B, C)| the plane is n.X + d = 0 and |d| is the
// camera centre's distance to it.
//
// The profile frame (x_p, y_p, z_p) on that plane, as camera-frame unit vectors:
//   origin  O = -d n                      the foot of the perpendicular from the camera centre
//   x_p  = normalise(e_x - (e_x.n) n)     the camera x axis projected into the plane
//   z_p  = +-(n x x_p)                    in the plane, perpendicular to x_p, with the sign that
//                                         points away from the camera: z_p . e_z > 0 (where the
//                                         camera looks; if z_p . e_z = 0, z_p . e_y > 0)
//   y_p  = z_p x x_p                      the plane's normal (a right-handed frame)
//   X_p  = R (X_c - O),  R = [x_p^T; y_p^T; z_p^T]   and y_p(X_p) = 0 on the plane.
// Refused: a plane through the camera centre (|d| < 1e-9 m: every ray meets it at the centre or
// lies in it) and a plane whose normal is the camera x axis (x_p undefined; the stripe would be
// an image column).
//
// The paper's form (section 2.1): the laser plane is y_p = 0 of the profile frame, and a camera
// point maps to it by
//   X_p = Rx(alpha) X_c + (0, P_Y, 0),   Rx(alpha) = [1 0 0; 0 cos(a) -sin(a); 0 sin(a) cos(a)],
// with the camera point on the ray of the (undistorted) sensor position (x_s, y_s), measured from
// the principal point, s_x f = fx and s_y f = fy in pixels:
//   X_c = z_c (x_s/(s_x f), y_s/(s_y f), 1).
// Its y_p row, y_p = cos(a) y_c - sin(a) z_c + P_Y = 0, gives
//   z_c = P_Y / (sin(a) - cos(a) y_s/(s_y f)) = P_Y s_y f / (s_y f sin(a) - y_s cos(a)),
//   x_p = z_c x_s/(s_x f),   z_p = sin(a) y_c + cos(a) z_c = z_c (sin(a) y_s/(s_y f) + cos(a)).
// Signs: alpha is a right-handed rotation about the camera x axis (alpha > 0 tilts the plane's
// z_p axis (0, sin(a), cos(a)) down, towards +y_c); the camera centre is at y_p = P_Y (its
// signed distance to the plane). With P_Y > 0 and alpha > 0 the plane passes above the camera
// centre (y_c = -P_Y/cos(a) at z_c = 0) and descends forward, crossing the optical axis at
// z_c = P_Y/sin(a): a laser mounted above the camera and tilted down towards the scene.
// In general form this plane is
//   (A, B, C, D) = (0, cos(a), -sin(a), P_Y),
// and its profile frame is the paper's (LaserPlane::Paper; tested) for |alpha| < 90 deg.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

namespace civnav::structured_light {

// Parses "A,B,C,D": exactly four comma-separated finite numbers (whitespace around each allowed;
// signs and exponents as strtod reads them, e.g. "0.003,1,-0.018,-2.65e-02"). Returns false and
// says why in `error` (which value, what is wrong).
bool ParsePlane(const std::string& text, Eigen::Vector4d* abcd, std::string* error);

// Why a ray gives no point.
enum class RayStatus { kOk = 0, kParallel, kBehind };
const char* ToString(RayStatus s);

class LaserPlane {
 public:
  // Throws std::invalid_argument for impossible geometry (non-finite, (A,B,C) = 0, the plane
  // through the camera centre, the camera x axis normal to the plane).
  explicit LaserPlane(const Eigen::Vector4d& abcd);
  // The paper's geometry: (0, cos(alpha), -sin(alpha), P_Y).
  static LaserPlane Paper(double alpha_rad, double p_y_m);
  // As the constructor, with the reason in `error` instead of throwing.
  static std::optional<LaserPlane> Create(const Eigen::Vector4d& abcd, std::string* error);

  const Eigen::Vector4d& abcd() const { return abcd_; }  // as given
  const Eigen::Vector3d& normal() const { return n_; }   // unit
  double offset() const { return d_; }                   // n.X + d = 0, metres
  const Eigen::Vector3d& origin() const { return origin_; }
  // Rows x_p, y_p, z_p in the camera frame.
  const Eigen::Matrix3d& rotation() const { return R_; }

  Eigen::Vector3d ToProfile(const Eigen::Vector3d& camera_point) const;
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& profile_point) const;

  // The camera point where the ray (x, y, 1) meets the plane: X = t (x, y, 1), t = -d / (n.ray).
  // kParallel when |n.ray| < 1e-12 |ray|, kBehind when t <= 0 (the plane is behind the camera
  // along that ray). `dX_dq`, when given, is the 3x2 derivative of X with respect to (x, y).
  std::optional<Eigen::Vector3d> Intersect(const Eigen::Vector2d& ray, RayStatus* status = nullptr,
                                           Eigen::Matrix<double, 3, 2>* dX_dq = nullptr) const;

 private:
  LaserPlane() = default;
  static std::string Check(const Eigen::Vector4d& abcd);
  void Init(const Eigen::Vector4d& abcd);
  Eigen::Vector4d abcd_;
  Eigen::Vector3d n_, origin_;
  double d_ = 0;
  Eigen::Matrix3d R_;
};

// The paper's closed form above for an undistorted normalised ray (x_s/(s_x f), y_s/(s_y f)):
// the profile point (x_p, z_p), or nullopt where the ray meets the plane behind the camera or
// runs parallel to it.
std::optional<Eigen::Vector2d> PaperProfilePoint(double alpha_rad, double p_y_m,
                                                 const Eigen::Vector2d& ray);

}  // namespace civnav::structured_light
