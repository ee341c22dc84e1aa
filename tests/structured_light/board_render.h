// Rendered calibration views for the calibration tests and figures: a chessboard or circle grid
// at a known pose seen through a known (distorted) camera, optionally lit by a line laser from a
// known plane (on the board and on a wall behind it) and by a reflection from a second plane.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "civnav/structured_light/board.h"
#include "civnav/structured_light/calibrate.h"
#include "civnav/structured_light/camera.h"
#include "test_util.h"

namespace civnav::structured_light::testing {

// The rays of a 2 x 2 sub-pixel grid of every pixel (computed once per camera).
class RayMap {
 public:
  static constexpr int kSub = 2;
  explicit RayMap(const CameraIntrinsics& k) : w_(k.width), h_(k.height), f_(0.5 * (k.fx + k.fy)) {
    const Camera cam(k);
    rays_.resize(static_cast<size_t>(w_) * h_ * kSub * kSub);
    for (int v = 0; v < h_; ++v)
      for (int u = 0; u < w_; ++u)
        for (int j = 0; j < kSub; ++j)
          for (int i = 0; i < kSub; ++i) {
            const Eigen::Vector2d px(u - 0.5 + (i + 0.5) / kSub, v - 0.5 + (j + 0.5) / kSub);
            const auto q = cam.Undistort(px);
            rays_[Index(u, v, i, j)] =
                q ? Eigen::Vector3d(q->x(), q->y(), 1) : Eigen::Vector3d(NAN, NAN, NAN);
          }
  }
  const Eigen::Vector3d& ray(int u, int v, int i, int j) const { return rays_[Index(u, v, i, j)]; }
  int width() const { return w_; }
  int height() const { return h_; }
  double focal() const { return f_; }

 private:
  size_t Index(int u, int v, int i, int j) const {
    return ((static_cast<size_t>(v) * w_ + u) * kSub + j) * kSub + i;
  }
  int w_, h_;
  double f_;
  std::vector<Eigen::Vector3d> rays_;
};

// The rays of DistortedCamera() (test_util.h), built once.
inline const RayMap& DistortedCameraRays() {
  static const RayMap m(DistortedCamera());
  return m;
}

// camera_T_board from the board's centre in the camera frame and rotations about the camera's
// x, y and z axes (degrees) of a board facing the camera (board axes = camera axes).
inline BoardPose PoseFacing(const BoardSpec& b, const Eigen::Vector3d& centre, double rx_deg,
                            double ry_deg, double rz_deg) {
  const double k = M_PI / 180;
  BoardPose p;
  p.R = (Eigen::AngleAxisd(rx_deg * k, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(ry_deg * k, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rz_deg * k, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
  const Eigen::Vector4d e = b.Extent();
  const Eigen::Vector3d mid(0.5 * (e[0] + e[1]), 0.5 * (e[2] + e[3]), 0);
  p.t = centre - p.R * mid;
  return p;
}

// A board facing the camera whose centre lies on `plane` at (x, ., z): the plane's stripe
// crosses the board's middle.
inline BoardPose PoseOnPlane(const BoardSpec& b, const Eigen::Vector4d& plane, double x, double z,
                             double rx_deg, double ry_deg, double rz_deg) {
  const double y = -(plane[0] * x + plane[2] * z + plane[3]) / plane[1];
  return PoseFacing(b, {x, y, z}, rx_deg, ry_deg, rz_deg);
}

struct Scene {
  BoardSpec board;
  std::optional<BoardPose> pose;  // no board: the wall fills the view
  double wall_z_m = 1.5;          // a wall z = wall_z_m behind everything
  double white = 160, black = 30, wall = 90;
  double board_border = 2;               // board edge, in spacings beyond the outer points
  std::optional<Eigen::Vector4d> laser;  // the laser plane (need not be normalised)
  double stripe_amplitude = 90;          // on white; scaled by the surface's reflectance
  double stripe_sigma_m = 1.5e-3;        // across the plane
  // A reflection: a second plane lit only on the board, over board x in [x0, x1].
  std::optional<Eigen::Vector4d> reflection;
  double reflection_x0 = 0, reflection_x1 = 0, reflection_amplitude = 120;
  double blur_sigma_px = 0.7;
  double noise_sigma = 2;
  unsigned seed = 1;
};

// The reflection of the calibration tests and figure: the laser's plane (0.05, cos a, -sin a,
// 0.08) turned to a = 19 deg, bright (200), lit over the left half of the board.
inline void AddReflection(Scene* s) {
  const double a = 19 * M_PI / 180;
  s->reflection = Eigen::Vector4d(0.05, std::cos(a), -std::sin(a), 0.08);
  s->reflection_x0 = 0;
  s->reflection_x1 = 0.5 * s->board.Extent()[1];
  s->reflection_amplitude = 200;
}

// The pattern's reflectance at board point (x, y): 1 white, 0 black; nullopt off the board. The
// edges are anti-aliased over a sample's footprint `w` (metres on the board): the reflectance
// ramps linearly over +-w/2 across an edge (a box filter's coverage of a straight edge), so an
// edge is where it is, not quantised to the sub-pixel grid.
inline std::optional<double> PatternAt(const Scene& s, double x, double y, double w) {
  const BoardSpec& b = s.board;
  const double sp = b.spacing_m;
  const Eigen::Vector4d e = b.Extent();
  const double m = s.board_border * sp;
  if (x < e[0] - m || x > e[1] + m || y < e[2] - m || y > e[3] + m) return std::nullopt;
  const double h = 0.5 * w;
  if (b.type == BoardSpec::Type::kChessboard) {
    if (x < -sp - h || x > b.cols * sp + h || y < -sp - h || y > b.rows * sp + h)
      return 1.0;  // white border
    // Smooth parity of the square along each axis: (-1)^k clamp(distance past edge k / h).
    auto smooth = [&](double c) {
      const double a = c / sp, k = std::round(a);
      const double sign = (static_cast<long>(k) % 2 == 0) ? 1.0 : -1.0;
      return sign * std::clamp((a - k) * sp / h, -1.0, 1.0);
    };
    return 0.5 - 0.5 * smooth(x) * smooth(y);  // white where (i + j) is odd
  }
  const double radius = (b.type == BoardSpec::Type::kCircles ? 0.3 : 0.35) * sp;
  // The nearest centres: rows i around y / s, columns j around x / s (x / 2s, shifted, for the
  // asymmetric grid).
  const long i0 = std::lround(y / sp);
  double r = 1;
  for (long i = i0 - 1; i <= i0 + 1; ++i) {
    if (i < 0 || i >= b.rows) continue;
    const bool asym = b.type == BoardSpec::Type::kAsymmetricCircles;
    const double shift = asym ? (i % 2) * sp : 0, step = asym ? 2 * sp : sp;
    const long j = std::lround((x - shift) / step);
    if (j < 0 || j >= b.cols) continue;
    const double dist = std::hypot(x - shift - j * step, y - i * sp);
    r = std::min(r, 0.5 + 0.5 * std::clamp((dist - radius) / h, -1.0, 1.0));
  }
  return r;
}

// The grey image of the scene (2 x 2 sub-pixel samples, blurred), with seeded Gaussian noise,
// rounded and clipped.
inline IntensityImage RenderScene(const RayMap& rays, const Scene& s) {
  IntensityImage im;
  im.width = rays.width();
  im.height = rays.height();
  im.data.assign(static_cast<size_t>(im.width) * im.height, 0);
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> noise(0, 1);
  auto plane_distance = [](const Eigen::Vector4d& p, const Eigen::Vector3d& X) {
    return (p.head<3>().dot(X) + p[3]) / p.head<3>().norm();
  };
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0;
  if (s.pose) {
    n = s.pose->R.col(2);
    d = -n.dot(s.pose->t);
  }
  const double k = 1.0 / (RayMap::kSub * RayMap::kSub);
  std::vector<double> clean(im.data.size());
  for (int v = 0; v < im.height; ++v)
    for (int u = 0; u < im.width; ++u) {
      double sum = 0;
      for (int j = 0; j < RayMap::kSub; ++j)
        for (int i = 0; i < RayMap::kSub; ++i) {
          const Eigen::Vector3d& q = rays.ray(u, v, i, j);
          if (!q.allFinite()) continue;
          double value = s.wall, reflectance = s.wall / s.white;
          Eigen::Vector3d X = (s.wall_z_m / q.z()) * q;
          bool on_board = false;
          double bx = 0;
          if (s.pose) {
            const double t = -d / n.dot(q);
            if (t > 0 && t * q.z() < s.wall_z_m) {
              const Eigen::Vector3d Xb = t * q;
              const Eigen::Vector3d b = s.pose->R.transpose() * (Xb - s.pose->t);
              // A sub-sample's footprint on the board, about Z / (kSub f).
              const double w = Xb.z() / (RayMap::kSub * rays.focal());
              if (const auto r = PatternAt(s, b.x(), b.y(), w)) {
                X = Xb;
                on_board = true;
                bx = b.x();
                reflectance = s.black / s.white + (1 - s.black / s.white) * *r;
                value = s.white * reflectance;
              }
            }
          }
          if (s.laser) {
            const double e = plane_distance(*s.laser, X) / s.stripe_sigma_m;
            if (std::abs(e) < 8) value += reflectance * s.stripe_amplitude * std::exp(-0.5 * e * e);
          }
          if (s.reflection && on_board && bx >= s.reflection_x0 && bx <= s.reflection_x1) {
            const double e = plane_distance(*s.reflection, X) / s.stripe_sigma_m;
            if (std::abs(e) < 8)
              value += reflectance * s.reflection_amplitude * std::exp(-0.5 * e * e);
          }
          sum += value;
        }
      clean[static_cast<size_t>(v) * im.width + u] = sum * k;
    }
  // The lens's blur: a separable Gaussian of blur_sigma_px (the edges stay anti-aliased).
  if (s.blur_sigma_px > 0) {
    const int r = static_cast<int>(std::ceil(3 * s.blur_sigma_px));
    std::vector<double> g(2 * r + 1);
    double gs = 0;
    for (int i = -r; i <= r; ++i)
      gs += g[i + r] = std::exp(-0.5 * i * i / (s.blur_sigma_px * s.blur_sigma_px));
    for (double& x : g) x /= gs;
    std::vector<double> tmp(clean.size());
    const int W = im.width, H = im.height;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        double a = 0;
        for (int i = -r; i <= r; ++i)
          a += g[i + r] * clean[static_cast<size_t>(v) * W + std::clamp(u + i, 0, W - 1)];
        tmp[static_cast<size_t>(v) * W + u] = a;
      }
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        double a = 0;
        for (int i = -r; i <= r; ++i)
          a += g[i + r] * tmp[static_cast<size_t>(std::clamp(v + i, 0, H - 1)) * W + u];
        clean[static_cast<size_t>(v) * W + u] = a;
      }
  }
  for (size_t i = 0; i < clean.size(); ++i)
    im.data[i] = static_cast<uint8_t>(
        std::clamp(std::lround(clean[i] + s.noise_sigma * noise(rng)), 0L, 255L));
  return im;
}

// One laser-calibration pose: the board image (laser off, noise seed `seed`) and the stripe
// image (laser on, seed + 1; with the reflection of AddReflection when asked).
struct LaserPair {
  IntensityImage board, stripe;
};
inline LaserPair RenderLaserPair(const RayMap& rays, const BoardSpec& b, const BoardPose& pose,
                                 const Eigen::Vector4d& laser, unsigned seed, bool reflection) {
  Scene s;
  s.board = b;
  s.pose = pose;
  s.seed = seed;
  LaserPair out;
  out.board = RenderScene(rays, s);
  s.laser = laser;
  if (reflection) AddReflection(&s);
  s.seed = seed + 1;
  out.stripe = RenderScene(rays, s);
  return out;
}

inline ImageView View(const IntensityImage& im) {
  ImageView v;
  v.width = im.width;
  v.height = im.height;
  v.stride = im.width;
  v.format = ImageView::Format::kGray8;
  v.data = im.data.data();
  return v;
}

}  // namespace civnav::structured_light::testing
